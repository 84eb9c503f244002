#include "clients/cpp/replay_command.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <regex>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "clients/cpp/resource_files.h"

namespace binpick::client {
namespace fs = std::filesystem;
namespace v1 = binpick::v1;

namespace {

bool IsRecordFile(const fs::directory_entry& entry) {
  static const std::regex kRecord("^[0-9]{12}\\.binpb$");
  std::error_code ec;
  return entry.is_regular_file(ec) && std::regex_match(entry.path().filename().string(), kRecord);
}

// The totals over a replay.
struct ReplayTotals {
  int requests = 0, same = 0, changed = 0;
  int grasps_moved = 0, grasps_added = 0, grasps_removed = 0, detections_changed = 0, statuses = 0;
  std::vector<double> old_ms, new_ms;
  void Add(const ReplayDiff& d) {
    ++requests;
    (d.changes.empty() ? same : changed) += 1;
    grasps_moved += d.grasps_moved;
    grasps_added += d.grasps_added;
    grasps_removed += d.grasps_removed;
    detections_changed += d.detections_added + d.detections_removed + d.detections_moved;
    statuses += d.status_changed ? 1 : 0;
    if (d.old_ms > 0) old_ms.push_back(d.old_ms);
    if (d.new_ms > 0) new_ms.push_back(d.new_ms);
  }
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// One request's block: a head line and, when something changed, one line per change and note.
void PrintDiff(const std::string& path, const v1::RecordedPlanPicks& r, const v1::PlanPicksResponse& now,
               const ReplayDiff& d, std::ostream& out) {
  const fs::path p(path);
  out << p.parent_path().filename().string() << "/" << p.filename().string() << " (" << r.request().cell() << "): "
      << (d.changes.empty() ? "same" : "CHANGED")
      << absl::StrFormat(" - %d -> %d detections, %d -> %d grasps; server time %.0f -> %.0f ms\n",
                         r.response().detections_size(), now.detections_size(), r.response().grasps_size(),
                         now.grasps_size(), d.old_ms, d.new_ms);
  for (const std::string& line : d.changes) out << "  " << line << "\n";
  for (const std::string& line : d.notes) out << "  note: " << line << "\n";
}

}  // namespace

absl::StatusOr<std::vector<std::string>> FindRecordFiles(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return absl::NotFoundError("replay: " + dir + " is not a folder");
  std::vector<std::string> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    if (IsRecordFile(entry)) files.push_back(entry.path().string());
    if (!entry.is_directory(ec)) continue;
    for (const fs::directory_entry& inner : fs::directory_iterator(entry.path(), ec)) {
      if (IsRecordFile(inner)) files.push_back(inner.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    return absl::InvalidArgumentError("replay: " + dir + " holds no record (<12 digits>.binpb, as binpickd --record "
                                      "writes them in one folder per cell)");
  }
  return files;
}

absl::StatusOr<v1::RecordedPlanPicks> ReadRecordFile(const std::string& path, int64_t max_bytes) {
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) return absl::NotFoundError("cannot read record " + path);
  if (size > static_cast<uintmax_t>(max_bytes)) {
    return absl::InvalidArgumentError(absl::StrCat("record ", path, " has ", size, " bytes, more than the ",
                                                   max_bytes, " a message may have (--max-message-mib)"));
  }
  absl::StatusOr<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  v1::RecordedPlanPicks record;
  if (!record.ParseFromString(*bytes) || !record.has_request()) {
    return absl::InvalidArgumentError("record " + path + " is not a binpick.v1.RecordedPlanPicks");
  }
  return record;
}

int ReplayRecords(const std::vector<std::string>& files, Client& client, const ReplayTolerance& tolerance,
                  int64_t max_record_bytes, std::ostream& out) {
  ReplayTotals totals;
  for (const std::string& path : files) {
    absl::StatusOr<v1::RecordedPlanPicks> record = ReadRecordFile(path, max_record_bytes);
    if (!record.ok()) {
      std::cerr << "binpick: " << record.status().message() << "\n";
      return 2;
    }
    v1::PlanPicksResponse now;
    const grpc::Status status = client.picks().PlanPicks(client.NewContext().get(), record->request(), &now);
    const ReplayDiff diff =
        CompareReplay(*record, static_cast<int>(status.error_code()), status.error_message(), now, tolerance);
    PrintDiff(path, *record, now, diff, out);
    totals.Add(diff);
  }
  out << absl::StrFormat(
      "summary: %d requests replayed: %d same, %d changed (%d grasps moved, %d added, %d removed; %d detection "
      "changes; %d status changes); server time median %.0f -> %.0f ms\n",
      totals.requests, totals.same, totals.changed, totals.grasps_moved, totals.grasps_added, totals.grasps_removed,
      totals.detections_changed, totals.statuses, Median(totals.old_ms), Median(totals.new_ms));
  return totals.changed == 0 ? 0 : 1;
}

void AddReplayCommand(CLI::App& app, const ClientOptions* options, int* exit_code) {
  struct Args {
    std::string dir;
    ReplayTolerance tolerance;
  };
  auto args = std::make_shared<Args>();
  CLI::App* replay = app.add_subcommand(
      "replay", "send the PlanPicks requests binpickd --record wrote again and report what changed (exit 1)");
  replay->add_option("dir", args->dir, "the --record folder (or one cell's folder in it)")->required();
  replay->add_option("--pose-tolerance-mm", args->tolerance.position_mm, "a pose further off has moved")
      ->capture_default_str();
  replay->add_option("--rotation-tolerance-deg", args->tolerance.rotation_deg, "a pose turned more has moved")
      ->capture_default_str();
  replay->add_option("--match-distance-mm", args->tolerance.match_distance_mm,
                     "poses further apart are not the same detection or grasp (removed + added)")
      ->capture_default_str();
  replay->callback([=]() {
    absl::StatusOr<std::vector<std::string>> files = FindRecordFiles(args->dir);
    if (!files.ok()) {
      std::cerr << "binpick: " << files.status().message() << "\n";
      *exit_code = 2;
      return;
    }
    Client client(*options);
    *exit_code = ReplayRecords(*files, client, args->tolerance, int64_t{options->max_message_mib} << 20, std::cout);
  });
}

}  // namespace binpick::client
