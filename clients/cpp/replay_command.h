#pragma once
// `binpick replay DIR`: sends every PlanPicks request binpickd --record wrote under DIR again and reports what
// changed (replay_diff.h), one block per request and a summary line; exit code 0 when nothing changed, 1 when
// something did, 2 when DIR holds no readable record (docs/replay.md).

#include <ostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "absl/status/statusor.h"
#include "binpick/v1/recording.pb.h"
#include "clients/cpp/binpick_client.h"
#include "clients/cpp/replay_diff.h"

namespace binpick::client {

// Adds the subcommand; connection settings are read from *options when it runs, its exit code goes to *exit_code.
void AddReplayCommand(CLI::App& app, const ClientOptions* options, int* exit_code);

// The record files (12 digits + .binpb) in `dir` and in its subfolders (one per cell), by folder, then sequence.
// NotFound when `dir` is not a folder, InvalidArgument when it holds no record.
absl::StatusOr<std::vector<std::string>> FindRecordFiles(const std::string& dir);

// One record; InvalidArgument when it is larger than max_bytes or not a RecordedPlanPicks.
absl::StatusOr<binpick::v1::RecordedPlanPicks> ReadRecordFile(const std::string& path, int64_t max_bytes);

// Replays `files` through `client`, writing the report to `out`; returns the exit code (0 same, 1 changed, 2 a
// record could not be read).
int ReplayRecords(const std::vector<std::string>& files, Client& client, const ReplayTolerance& tolerance,
                  int64_t max_record_bytes, std::ostream& out);

}  // namespace binpick::client
