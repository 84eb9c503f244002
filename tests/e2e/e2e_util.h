#pragma once
// Shared bits of the end-to-end tests: demo files, a fingerprint of a database's contents.

#include <sqlite3.h>

#include <sys/wait.h>

#include <cstdio>
#include <string>

#include "absl/status/statusor.h"
#include "binpick/v1/grippers.pb.h"
#include "binpick/v1/parts.pb.h"
#include "clients/cpp/resource_files.h"

namespace binpick::testing {

inline std::string DemoFile(const std::string& name) { return std::string(BINPICK_SOURCE_DIR) + "/data/demo/" + name; }

// The demo L-joint part with its grasp points, ready for CreatePart.
inline binpick::v1::Part DemoPart() {
  binpick::v1::Part part;
  part.set_display_name("L pipe joint");
  *part.mutable_mesh() = *client::LoadMeshFile(DemoFile("l_pipe_joint.obj"), "mm");
  (void)client::LoadGraspPointsFile(DemoFile("l_pipe_joint.grasps.json"), &part);
  return part;
}

inline binpick::v1::Gripper DemoGripper() {
  binpick::v1::Gripper gripper;
  gripper.set_kind(binpick::v1::GRIPPER_KIND_PARALLEL);
  *gripper.mutable_mesh() = *client::LoadMeshFile(DemoFile("parallel_gripper.obj"), "mm");
  return gripper;
}

struct CommandResult {
  int exit_code;
  std::string out;  // stdout and stderr
};

// Runs a shell command and collects its output and exit code.
inline CommandResult RunCommand(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  std::string out;
  char buffer[4096];
  while (size_t n = fread(buffer, 1, sizeof(buffer), pipe)) out.append(buffer, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// Every row of every table (but schema_migrations), as text: equal fingerprints = unchanged database.
inline std::string DatabaseFingerprint(const std::string& path) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  std::string out;
  for (const char* sql : {"SELECT name || revision || hex(body) FROM resources ORDER BY name",
                          "SELECT name || revision || hex(body) FROM resource_history ORDER BY name, revision",
                          "SELECT sha256 FROM meshes ORDER BY sha256",
                          "SELECT from_name || to_name FROM resource_refs ORDER BY 1",
                          "SELECT cell || token_sha256 FROM cell_tokens ORDER BY cell"}) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr) != SQLITE_OK) {
      out += "<error>";
      continue;
    }
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      const auto* text = sqlite3_column_text(stmt, 0);
      out += text != nullptr ? reinterpret_cast<const char*>(text) : "";
      out += "\n";
    }
    sqlite3_finalize(stmt);
    out += "--\n";
  }
  sqlite3_close(db);
  return out;
}

}  // namespace binpick::testing
