#pragma once
// `binpick parts teach`: teaches a part from 1-4 scans of the real thing (issue 21, docs/teach.md). The teach step
// runs here, in the client (engine/teach), and the result is uploaded as an ordinary part: its mesh the
// reconstructed surface (binary PLY, metres), source PART_SOURCE_SCAN, the merged cloud and the teach figures in
// Part.teach. Nothing is sent when teaching fails (exit code 2 with the reason).

#include <CLI/CLI.hpp>

#include "clients/cpp/binpick_client.h"

namespace binpick::client {

// Adds `teach` under the `parts` command group. Connection settings are read from *options when it runs; JSON
// output when *json; the exit code (0, a gRPC code, or 2 for local input errors) goes to *exit_code.
void AddTeachCommand(CLI::App* parts, const ClientOptions* options, const bool* json, int* exit_code);

}  // namespace binpick::client
