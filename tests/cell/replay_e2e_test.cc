// Recording and replay end to end (issue #15 part 5): binpick-cell runs a few scans of the simulated bin cell
// against binpickd --record; `binpick replay` sends the recorded requests to binpickd again: against the same build
// and database it reports no change (exit 0); after the part's grasp point is moved by 5 mm it reports the moved
// grasps (exit 1). The records hold no token. (The 20-scan run is in docs/replay.md, by hand.)

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>

#include "clients/cpp/replay_command.h"
#include "engine/common/file_contents.h"
#include "tests/cell/bin_cell_fixture.h"
#include "tests/e2e/binpickd_process.h"

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;
using binpick::testing::BinpickdProcess;
using binpick::testing::DemoFile;
using binpick::testing::RunCommand;
using binpick::testing::TempDir;

// The run's size: 3 scans of 3 parts (seed 5) in ctest; BINPICK_REPLAY_SCANS=20 (by hand, docs/replay.md) makes it
// 20 scans of a 20-part bin (seed 7, as the demo), BINPICK_REPLAY_REPORT_OUTCOMES=1 reports the outcomes.
struct RunSize {
  int scans = 3, parts = 3, seed = 5;
  bool report_outcomes = false;
};
RunSize SizeFromEnvironment() {
  RunSize size;
  if (const char* scans = std::getenv("BINPICK_REPLAY_SCANS"); scans != nullptr && std::atoi(scans) > 3) {
    size.scans = size.parts = std::atoi(scans);
    size.seed = 7;
  }
  const char* report = std::getenv("BINPICK_REPLAY_REPORT_OUTCOMES");
  size.report_outcomes = report != nullptr && std::string(report) == "1";
  return size;
}

// A binpick-cell configuration of the simulated bin; without outcome reports the server's failed-grasp memory stays
// out of the answers.
std::string WriteCellConfig(const std::string& path, const std::string& server, const std::string& token,
                            const RunSize& size) {
  std::ofstream out(path);
  out << "{\"server\":\"" << server << "\",\"token\":\"" << token << "\",\"cell\":\"cells/bin\","
      << "\"rpc_timeout_s\":30,\"report_outcomes\":" << (size.report_outcomes ? "true" : "false") << ","
      << "\"place_X_WT\":{\"position_m\":[0.5,0.3,0.1],\"quaternion_wxyz\":[0,1,0,0]},\"max_shakes\":5,"
      << "\"sensor\":{\"kind\":\"synthetic_bin\",\"mesh\":\"" << DemoFile("l_pipe_joint.obj")
      << "\",\"units\":\"mm\",\"parts\":" << size.parts << ",\"seed\":" << size.seed
      << "},\"robot\":{\"kind\":\"simulated\"},\"max_cycles\":" << size.scans << "}";
  return path;
}

// Moves every grasp point of parts/l-joint by `shift_G` (metres, in each grasp frame G; a new part revision).
void MoveGraspPoints(client::Client& admin, const Eigen::Vector3d& shift_G) {
  v1::GetPartRequest get;
  get.set_name("parts/l-joint");
  v1::Part part;
  ASSERT_TRUE(admin.parts().GetPart(admin.NewContext().get(), get, &part).ok());
  for (v1::GraspPoint& grasp_point : *part.mutable_grasp_points()) {
    v1::Pose* X_OG = grasp_point.mutable_x_og();
    const Eigen::Quaterniond q_OG(X_OG->quaternion_wxyz(0), X_OG->quaternion_wxyz(1), X_OG->quaternion_wxyz(2),
                                  X_OG->quaternion_wxyz(3));
    const Eigen::Vector3d shift_O = q_OG * shift_G;
    for (int i = 0; i < 3; ++i) X_OG->set_position_m(i, X_OG->position_m(i) + shift_O(i));
  }
  v1::UpdatePartRequest update;
  *update.mutable_part() = part;
  update.mutable_update_mask()->add_paths("grasp_points");
  v1::Part updated;
  const grpc::Status s = admin.parts().UpdatePart(admin.NewContext().get(), update, &updated);
  ASSERT_TRUE(s.ok()) << s.error_message();
}

TEST(ReplayE2E, ARecordedBinRunReplaysUnchangedAndAMovedGraspPointShowsAsMovedGrasps) {
  TempDir dir;
  const std::string records = dir.file("records");
  std::string token, run_output;
  {
    BinpickdProcess recording(dir.file("binpick.db"), {"--record", records, "--record-max-mib", "64"});
    ASSERT_TRUE(recording.ok()) << recording.log();
    client::Client admin = recording.NewClient();
    absl::StatusOr<std::string> cell_token = binpick::testing::SetUpDemoBinCell(admin);
    ASSERT_TRUE(cell_token.ok()) << cell_token.status();
    token = *cell_token;
    const std::string config = WriteCellConfig(dir.file("cell.json"), recording.address(), token, SizeFromEnvironment());
    run_output = RunCommand(std::string(BINPICK_CELL_PATH) + " --config " + config).out;
    recording.Stop();  // SIGTERM: what the recorder has queued is written before binpickd exits
  }
  std::fprintf(stderr, "%s", run_output.c_str());
  std::smatch scans;  // one PlanPicks per scan
  ASSERT_TRUE(std::regex_search(run_output, scans, std::regex("summary: stopped: .*; ([0-9]+) scans,"))) << run_output;
  absl::StatusOr<std::vector<std::string>> files = client::FindRecordFiles(records);
  ASSERT_TRUE(files.ok()) << files.status();
  EXPECT_GE(files->size(), 2u) << run_output;
  uintmax_t record_bytes = 0;
  for (const std::string& f : *files) record_bytes += std::filesystem::file_size(f);
  std::fprintf(stderr, "records: %zu files, %.1f KiB in all, %.1f KiB each on average\n", files->size(),
               record_bytes / 1024.0, record_bytes / 1024.0 / static_cast<double>(files->size()));
  for (const std::string& f : *files) {
    EXPECT_EQ(std::filesystem::path(f).parent_path().filename().string(), "bin") << f;
    const std::string bytes = ReadFileContents(f).value();
    EXPECT_EQ(bytes.find(token), std::string::npos) << f << " holds the cell token";
    EXPECT_EQ(bytes.find(binpick::testing::kAdminToken), std::string::npos) << f;
  }
  EXPECT_EQ(files->size(), std::stoul(scans[1].str())) << run_output;

  // The same build and database (binpickd restarted, no recording): no change.
  BinpickdProcess server(dir.file("binpick.db"));
  ASSERT_TRUE(server.ok()) << server.log();
  const std::string replay = std::string(BINPICK_CLI_PATH) + " --server " + server.address() + " --token " + token +
                             " replay " + records;
  const binpick::testing::CommandResult same = RunCommand(replay);
  std::fprintf(stderr, "%s", same.out.c_str());
  EXPECT_EQ(same.exit_code, 0) << same.out;
  EXPECT_NE(same.out.find(" 0 changed"), std::string::npos) << same.out;

  // The part's grasp points moved by 5 mm back along their approach axis: the grasps move by 5 mm, and the replay
  // says so.
  client::Client admin = server.NewClient();
  MoveGraspPoints(admin, Eigen::Vector3d(0, 0, -0.005));
  const binpick::testing::CommandResult moved = RunCommand(replay + " --pose-tolerance-mm 1");
  std::fprintf(stderr, "%s", moved.out.c_str());
  EXPECT_EQ(moved.exit_code, 1) << moved.out;
  EXPECT_NE(moved.out.find("CHANGED"), std::string::npos) << moved.out;
  EXPECT_TRUE(std::regex_search(moved.out, std::regex("moved 5\\.0[0-9] mm"))) << moved.out;
  EXPECT_NE(moved.out.find("note: answered by parts/l-joint revision 1 then, parts/l-joint revision 2 now"),
            std::string::npos)
      << moved.out;

  // Not a record folder: exit 2 with a clear message.
  const binpick::testing::CommandResult empty = RunCommand(std::string(BINPICK_CLI_PATH) + " --server " +
                                                           server.address() + " replay " + dir.file("nowhere"));
  EXPECT_EQ(empty.exit_code, 2) << empty.out;
  EXPECT_NE(empty.out.find("is not a folder"), std::string::npos) << empty.out;
}

}  // namespace
}  // namespace binpick::cell
