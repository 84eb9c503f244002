// The `binpick` command against a real binpickd: the user's path through the README.



#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

using CliResult = CommandResult;

class CliE2E : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(server_.ok()) << server_.log(); }
  CliResult Run(const std::string& args, const std::string& token = kAdminToken) {
    const std::string command =
        std::string(BINPICK_CLI_PATH) + " --server " + server_.address() + " --token '" + token + "' " + args;
    return RunCommand(command);
  }
  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
};

TEST_F(CliE2E, CreatesAPartFromFilesAndPrintsItAsJson) {
  const CliResult created = Run("parts create --id bracket --mesh " + DemoFile("l_pipe_joint.obj") +
                                " --units mm --grasps " + DemoFile("l_pipe_joint.grasps.json") + " --json");
  ASSERT_EQ(created.exit_code, 0) << created.out;
  const nlohmann::json part = nlohmann::json::parse(created.out);
  EXPECT_EQ(part["name"], "parts/bracket");
  EXPECT_EQ(part["revision"], 1);
  EXPECT_EQ(part["mesh"]["unit"], "millimetre");
  ASSERT_EQ(part["grasp_points"].size(), 12u);
  const auto& g = part["grasp_points"][0];
  EXPECT_EQ(g["name"], "arm_x_end");
  EXPECT_EQ(g["symmetry"]["kind"], "discrete");
  EXPECT_DOUBLE_EQ(g["X_OG"]["position_m"][0].get<double>(), 0.022);
  EXPECT_EQ(g["X_OG"]["quaternion_wxyz"].size(), 4u);
}

TEST_F(CliE2E, ExitsWithTheGrpcCodeAndMessageOnError) {
  const CliResult missing = Run("parts get nope");
  EXPECT_EQ(missing.exit_code, 5);  // NOT_FOUND
  EXPECT_NE(missing.out.find("NOT_FOUND: parts/nope does not exist"), std::string::npos) << missing.out;
  const CliResult denied = Run("parts list", "wrong");
  EXPECT_EQ(denied.exit_code, 16);  // UNAUTHENTICATED
  const CliResult bad_file = Run("parts create --id x --mesh /no/such/file.stl --units mm");
  EXPECT_EQ(bad_file.exit_code, 2);
  EXPECT_NE(bad_file.out.find("cannot read file"), std::string::npos) << bad_file.out;
}

TEST_F(CliE2E, StatsOfACellWithoutOutcomesAreZeroAndUnknownCellsAreNotFound) {
  ASSERT_EQ(Run("cells create --id belt").exit_code, 0);
  const CliResult stats = Run("stats --cell belt --json");
  ASSERT_EQ(stats.exit_code, 0) << stats.out;
  const nlohmann::json json = nlohmann::json::parse(stats.out);
  EXPECT_EQ(json["cell"], "cells/belt");
  EXPECT_EQ(json.value("attempts", 0), 0);
  const CliResult missing = Run("stats --cell nope");
  EXPECT_EQ(missing.exit_code, 5);
  EXPECT_NE(missing.out.find("NOT_FOUND"), std::string::npos) << missing.out;
}

TEST_F(CliE2E, UpdatesCellsFromASpecFileAndListsAllPages) {
  const std::string spec = dir_.file("cell.json");
  std::ofstream(spec) << R"({"X_WS":{"position_m":[0.4,0,1.1],"quaternion_wxyz":[0,1,0,0]},
    "bin":{"X_WB":{"position_m":[0.5,0,0],"quaternion_wxyz":[1,0,0,0]},"inner_size_m":[0.6,0.4,0.3]},
    "robot_brand":"universal_robots","max_tilt_deg":25})";
  for (const char* id : {"a", "b", "c"}) ASSERT_EQ(Run(std::string("cells create --id ") + id).exit_code, 0);
  const CliResult updated = Run("cells update a --spec " + spec + " --json");
  ASSERT_EQ(updated.exit_code, 0) << updated.out;
  const nlohmann::json cell = nlohmann::json::parse(updated.out);
  EXPECT_EQ(cell["revision"], 2);
  EXPECT_DOUBLE_EQ(cell["X_WS"]["position_m"][2].get<double>(), 1.1);
  EXPECT_DOUBLE_EQ(cell["bin"]["inner_size_m"][1].get<double>(), 0.4);
  EXPECT_EQ(cell["robot_brand"], "universal_robots");
  const CliResult listed = Run("cells list --page-size 2 --all --json");
  ASSERT_EQ(listed.exit_code, 0) << listed.out;
  EXPECT_EQ(nlohmann::json::parse(listed.out)["cells"].size(), 3u);
}

}  // namespace
}  // namespace binpick::testing
