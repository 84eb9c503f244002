// binpick-cell's configuration: every bad value is refused with its key named, paths are resolved against the
// file's folder, and the sensor and robot objects come out as the options of their kind.

#include "clients/cell/cell_config.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/e2e/binpickd_process.h"

namespace binpick::cell {
namespace {

using binpick::testing::TempDir;
using Json = nlohmann::json;

// The smallest valid configuration: a synthetic belt and the simulated robot.
Json Minimal() {
  return Json::parse(R"({"cell": "cells/c", "place_X_WT": {"position_m": [0.1, 0.2, 0.3]},
                         "sensor": {"kind": "synthetic_belt"}, "robot": {"kind": "simulated"}})");
}

// The error message of parsing `json` ("" when it parses).
std::string ErrorOf(const Json& json, const std::string& base_dir = "") {
  absl::StatusOr<CellConfig> config = ParseCellConfig(json, base_dir);
  if (config.ok()) return "";
  EXPECT_EQ(config.status().code(), absl::StatusCode::kInvalidArgument) << config.status();
  return std::string(config.status().message());
}

TEST(CellConfig, MinimalConfigGivesTheDefaultsAndAsksTheServerForTheGripperKind) {
  absl::StatusOr<CellConfig> config = ParseCellConfig(Minimal(), "");
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->loop.cell, "cells/c");
  EXPECT_TRUE(config->loop.gripper_kind_from_server);
  EXPECT_FALSE(config->loop.suction);
  EXPECT_EQ(config->loop.max_cycles, 1000);
  EXPECT_EQ(config->loop.rpc_timeout, std::chrono::milliseconds(10000));
  EXPECT_EQ(config->server.timeout, std::chrono::milliseconds(10000));
  EXPECT_TRUE(config->loop.X_W_place.translation().isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  EXPECT_TRUE(config->loop.X_W_place.linear().isIdentity());
  ASSERT_TRUE(std::holds_alternative<SyntheticBeltOptions>(config->sensor));
  ASSERT_TRUE(std::holds_alternative<SimulatedRobotOptions>(config->robot));
}

TEST(CellConfig, EachLoopLimitOutOfRangeIsRefusedWithItsOwnKey) {
  const std::pair<const char*, Json> cases[] = {
      {"config: pre_grasp_offset_m: must be >= 0", -0.01},   {"config: retreat_height_m: must be >= 0", -1},
      {"config: max_cycles: must be >= 0 (0 = no limit)", -1}, {"config: max_empty_scans: must be >= 1", 0},
      {"config: max_failed_grasps_in_a_row: must be >= 1", 0}, {"config: picks_per_scan: must be >= 1", 0},
      {"config: max_shakes: must be >= 0", -2},               {"config: rpc_timeout_s: must be > 0", 0}};
  for (const auto& [expected, value] : cases) {
    const std::string key = std::string(expected).substr(8, std::string(expected).find(':', 8) - 8);
    Json json = Minimal();
    json[key] = value;
    EXPECT_EQ(ErrorOf(json).rfind(expected, 0), 0u) << key << ": " << ErrorOf(json);
  }
}

TEST(CellConfig, AValueOfTheWrongTypeIsRefusedNotConverted) {
  Json json = Minimal();
  json["max_cycles"] = 1.5;
  EXPECT_EQ(ErrorOf(json), "config: max_cycles: must be an integer");
  json = Minimal();
  json["report_outcomes"] = "yes";
  EXPECT_EQ(ErrorOf(json), "config: report_outcomes: must be true or false");
  json = Minimal();
  json["picks_per_scan"] = true;
  EXPECT_EQ(ErrorOf(json), "config: picks_per_scan: must be an integer");
  json = Minimal();
  json["sensor"]["seed"] = "7";
  EXPECT_EQ(ErrorOf(json), "config: sensor.seed: must be an integer");
  json = Minimal();
  json["robot"]["fail_grasps"] = {1, 2.5};
  EXPECT_EQ(ErrorOf(json), "config: robot.fail_grasps: must be a list of integers");
  json = Minimal();
  json["contact_speed"] = {{"linear_m_per_s", "fast"}};
  EXPECT_EQ(ErrorOf(json), "config: contact_speed.linear_m_per_s: must be a number");
}

TEST(CellConfig, PoseAndSpeedErrorsNameTheNestedKey) {
  Json json = Minimal();
  json["place_X_WT"] = {{"position_m", {0, 0, 0}}, {"quaternion_wxyz", {2, 0, 0, 0}}};
  EXPECT_EQ(ErrorOf(json), "config: place_X_WT.quaternion_wxyz: must have norm 1");
  json["place_X_WT"] = {{"position_m", {0, 0}}};
  EXPECT_EQ(ErrorOf(json), "config: place_X_WT.position_m: needs 3 numbers");
  json = Minimal();
  json["approach_speed"] = {{"joint_rad_per_s", 0}};
  EXPECT_EQ(ErrorOf(json), "config: approach_speed.joint_rad_per_s: must be > 0");
  json = Minimal();
  json.erase("place_X_WT");
  EXPECT_EQ(ErrorOf(json).rfind("config: place_X_WT: is required", 0), 0u);
}

TEST(CellConfig, SensorAndRobotErrorsNameTheirKeys) {
  const std::pair<Json, const char*> sensors[] = {
      {{{"kind", "lidar"}}, "config: sensor.kind: folder, depth_folder, cloud_folder, synthetic_belt or synthetic_bin"},
      {{{"kind", 3}}, "config: sensor.kind: must be a string"},
      {{{"kind", "synthetic_belt"}, {"lamps", 5}}, "config: sensor.lamps: must be 1 to 4"},
      {{{"kind", "synthetic_belt"}, {"time", "dusk"}}, "config: sensor.time: day, noon or night"},
      {{{"kind", "synthetic_bin"}}, "config: sensor.mesh: is required (the part mesh the bin is filled with)"},
      {{{"kind", "synthetic_bin"}, {"mesh", "m.obj"}, {"bin_inner_size_m", {0.4, 0.3}}},
       "config: sensor.bin_inner_size_m: needs 3 numbers > 0 (x, y, wall height in metres)"},
      {{{"kind", "synthetic_bin"}, {"mesh", "m.obj"}, {"parts", -1}}, "config: sensor.parts: must be >= 0"},
      {{{"kind", "folder"}}, "config: sensor: give exactly one of path (a folder) or files (a list)"}};
  for (const auto& [sensor, expected] : sensors) {
    Json json = Minimal();
    json["sensor"] = sensor;
    EXPECT_EQ(ErrorOf(json), expected) << sensor.dump();
  }
  const std::pair<Json, const char*> robots[] = {
      {{{"kind", "kuka"}}, "config: robot.kind: simulated, ur or tcp_line"},
      {{{"kind", "ur"}, {"completion", "polled"}}, "config: robot.completion: callback or timed"},
      {{{"kind", "ur"}, {"port", 70000}}, "config: robot.port: must be a TCP port, 1 to 65535"},
      {{{"kind", "ur"}, {"timed_margin_s", -1}}, "config: robot.timed_margin_s: must be >= 0"},
      {{{"kind", "tcp_line"}, {"ack_timeout_s", 0}}, "config: robot.ack_timeout_s: must be > 0"},
      {{{"kind", "tcp_line"}, {"max_speed_mm_s", 0}}, "config: robot.max_speed_mm_s: must be > 0"}};
  for (const auto& [robot, expected] : robots) {
    Json json = Minimal();
    json["robot"] = robot;
    EXPECT_EQ(ErrorOf(json), expected) << robot.dump();
  }
}

TEST(CellConfig, RelativePathsAreResolvedAgainstTheConfigFolder) {
  Json json = Minimal();
  json["sensor"] = {{"kind", "synthetic_bin"}, {"mesh", "parts/l.obj"}, {"record_dir", "/abs/scans"}, {"units", "m"}};
  absl::StatusOr<CellConfig> bin = ParseCellConfig(json, "/cfg");
  ASSERT_TRUE(bin.ok()) << bin.status();
  const SyntheticBinOptions& options = std::get<SyntheticBinOptions>(bin->sensor);
  EXPECT_EQ(options.mesh_path, "/cfg/parts/l.obj");
  EXPECT_EQ(options.record_dir, "/abs/scans");
  EXPECT_EQ(options.metres_per_unit, 1.0);
  json["sensor"] = {{"kind", "depth_folder"}, {"files", {"a.png", "/b.png"}}, {"intrinsics", "k.json"}};
  absl::StatusOr<CellConfig> replay = ParseCellConfig(json, "/cfg");
  ASSERT_TRUE(replay.ok()) << replay.status();
  const FolderReplayConfig& folder = std::get<FolderReplayConfig>(replay->sensor);
  EXPECT_TRUE(folder.depth);
  EXPECT_EQ(folder.files, (std::vector<std::string>{"/cfg/a.png", "/b.png"}));
  EXPECT_EQ(folder.intrinsics, "/cfg/k.json");
}

TEST(CellConfig, SyntheticBinGripperSelectsThePhysicalGraspRule) {
  Json json = Minimal();
  json["sensor"] = {{"kind", "synthetic_bin"}, {"mesh", "l.obj"}};
  absl::StatusOr<CellConfig> plain = ParseCellConfig(json, "/cfg");
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_FALSE(std::get<SyntheticBinOptions>(plain->sensor).gripper.has_value());
  json["sensor"]["gripper"] = {{"kind", "vacuum"}, {"cup_diameter_m", 0.02}};
  absl::StatusOr<CellConfig> cup = ParseCellConfig(json, "/cfg");
  ASSERT_TRUE(cup.ok()) << cup.status();
  const std::optional<SimulatedGripper>& g = std::get<SyntheticBinOptions>(cup->sensor).gripper;
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(g->kind, SimulatedGripper::Kind::kVacuum);
  EXPECT_EQ(g->cup_diameter_m, 0.02);
  json["sensor"]["gripper"] = {{"kind", "magnet"}};
  EXPECT_EQ(ErrorOf(json), "config: sensor.gripper.kind: parallel or vacuum");
  json["sensor"]["gripper"] = {{"kind", "parallel"}, {"half_opening_m", 0}};
  EXPECT_EQ(ErrorOf(json), "config: sensor.gripper: needs sizes > 0 and finger_z_max_m > finger_z_min_m");
}

TEST(CellConfig, TokenFileGivesItsFirstWordAndAnUnreadableOneIsRefused) {
  TempDir dir;
  std::ofstream(dir.file("token")) << "  s3cret-token\n";
  Json json = Minimal();
  json["token_file"] = "token";
  absl::StatusOr<CellConfig> config = ParseCellConfig(json, dir.path());
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->server.token, "s3cret-token");
  json["token_file"] = "missing";
  EXPECT_EQ(ErrorOf(json, dir.path()), "config: token_file: cannot read " + dir.file("missing"));
}

// A real robot needs the workspace box; a malformed one names its key; the place pose must lie in it; the driver
// gets the same limits as the loop.
TEST(CellConfig, WorkspaceIsRequiredForARealRobotCheckedAndGivenToTheDriver) {
  Json json = Minimal();
  json["place_X_WT"] = {{"position_m", {0.1, 0.2, 0.3}}, {"quaternion_wxyz", {0, 1, 0, 0}}};  // TCP pointing down
  json["robot"] = {{"kind", "tcp_line"}};
  EXPECT_EQ(ErrorOf(json).rfind("config: workspace: is required for a real robot", 0), 0u) << ErrorOf(json);
  json["robot"] = {{"kind", "ur"}};
  EXPECT_EQ(ErrorOf(json).rfind("config: workspace: is required for a real robot", 0), 0u) << ErrorOf(json);
  const Json good = {{"min_m", {-0.5, -0.5, 0.0}}, {"max_m", {0.8, 0.6, 0.6}}, {"max_tilt_deg", 45}};
  json["workspace"] = good;
  absl::StatusOr<CellConfig> config = ParseCellConfig(json, "");
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_TRUE(config->loop.workspace.max_m.isApprox(Eigen::Vector3d(0.8, 0.6, 0.6)));
  EXPECT_EQ(config->loop.workspace.max_tilt_deg, 45);
  const UrScriptDriverOptions& ur = std::get<UrScriptDriverOptions>(config->robot);
  EXPECT_TRUE(ur.workspace.min_m.isApprox(Eigen::Vector3d(-0.5, -0.5, 0.0)));
  EXPECT_EQ(ur.workspace.max_tilt_deg, 45);
  const std::pair<Json, const char*> bad[] = {
      {{{"min_m", {0, 0}}, {"max_m", {1, 1, 1}}, {"max_tilt_deg", 45}},
       "config: workspace.min_m: needs 3 numbers (x, y, z in metres)"},
      {{{"min_m", {0, 0, 0}}, {"max_m", {1, 1, 1}}}, "config: workspace.max_tilt_deg: is required (degrees, 0 = down)"},
      {{{"min_m", {0, 0, 0}}, {"max_m", {1, -1, 1}}, {"max_tilt_deg", 45}},
       "config: workspace: min_m must be below max_m on x, y and z (finite metres)"},
      {{{"min_m", {0, 0, 0}}, {"max_m", {1, 1, 1}}, {"max_tilt_deg", 200}},
       "config: workspace: max_tilt_deg must be in (0, 180]"},
      {{{"min_m", {0, 0, 0}}, {"max_m", {1, 1, 1}}, {"max_tilt_deg", "45"}},
       "config: workspace.max_tilt_deg: must be a number"},
      {Json("box"), "config: workspace: must be an object {min_m, max_m, max_tilt_deg}"}};
  for (const auto& [workspace, expected] : bad) {
    json["workspace"] = workspace;
    EXPECT_EQ(ErrorOf(json), expected) << workspace.dump();
  }
  json["workspace"] = good;
  json["place_X_WT"] = {{"position_m", {0.1, 0.2, 0.55}}, {"quaternion_wxyz", {0, 1, 0, 0}}};  // above: 0.65 m
  EXPECT_EQ(ErrorOf(json).rfind("config: place_X_WT: move refused: above place", 0), 0u) << ErrorOf(json);
  json["place_X_WT"] = {{"position_m", {0.1, 0.2, 0.3}}};  // identity rotation: the TCP points up (180 deg)
  EXPECT_NE(ErrorOf(json).find("over the tilt limit"), std::string::npos) << ErrorOf(json);
  // The simulated robot keeps the documented default when the key is absent.
  absl::StatusOr<CellConfig> simulated = ParseCellConfig(Minimal(), "");
  ASSERT_TRUE(simulated.ok()) << simulated.status();
  EXPECT_TRUE(simulated->loop.workspace.min_m.isApprox(MoveLimits().min_m));
}

TEST(CellConfig, TlsFilesAreReadAndCertificatesWithoutTlsOrHalfAPairAreRefused) {
  TempDir dir;
  std::ofstream(dir.file("ca.pem")) << "-----BEGIN CERTIFICATE-----\nca\n-----END CERTIFICATE-----\n";
  std::ofstream(dir.file("client.pem")) << "-----BEGIN CERTIFICATE-----\nclient\n-----END CERTIFICATE-----\n";
  std::ofstream(dir.file("client.key")) << "-----BEGIN PRIVATE KEY-----\nkey\n-----END PRIVATE KEY-----\n";
  std::ofstream(dir.file("not.pem")) << "hello\n";
  Json json = Minimal();
  json["ca_cert"] = "ca.pem";
  EXPECT_EQ(ErrorOf(json, dir.path()), "config: ca_cert: needs \"tls\": true");
  json["tls"] = true;
  json["client_cert"] = "client.pem";
  EXPECT_EQ(ErrorOf(json, dir.path()), "config: client_key: client_cert and client_key go together (mTLS)");
  json["client_key"] = "client.key";
  absl::StatusOr<CellConfig> config = ParseCellConfig(json, dir.path());
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_TRUE(config->server.tls);
  EXPECT_NE(config->server.ca_cert_pem.find("ca"), std::string::npos);
  EXPECT_NE(config->server.client_cert_pem.find("client"), std::string::npos);
  EXPECT_NE(config->server.client_key_pem.find("PRIVATE KEY"), std::string::npos);
  json["ca_cert"] = "not.pem";
  EXPECT_EQ(ErrorOf(json, dir.path()), "config: ca_cert: " + dir.file("not.pem") + " is not a PEM file");
  json["ca_cert"] = "missing.pem";
  EXPECT_EQ(ErrorOf(json, dir.path()), "config: ca_cert: cannot read " + dir.file("missing.pem"));
}

TEST(CellConfig, LoadRefusesAFileThatIsMissingOrNotOneJsonValue) {
  TempDir dir;
  EXPECT_EQ(LoadCellConfig(dir.file("none.json")).status().message(), "cannot read " + dir.file("none.json"));
  std::ofstream(dir.file("trailing.json")) << Minimal().dump() << " {}";
  absl::StatusOr<CellConfig> trailing = LoadCellConfig(dir.file("trailing.json"));
  EXPECT_EQ(trailing.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(trailing.status().message().find("is not valid JSON"), std::string::npos) << trailing.status();
  std::ofstream(dir.file("good.json")) << Minimal().dump();
  EXPECT_TRUE(LoadCellConfig(dir.file("good.json")).ok());
}

// Eye-in-hand: the scan stations (flange poses) and the TCP in the flange; the simulated robot gets the same X_ET,
// the synthetic bin its sensor on the flange; a station the TCP may not reach is refused before the run.
TEST(CellConfig, ScanStationsAndTheFlangeTcpAreReadAndCheckedAgainstTheWorkspace) {
  Json json = Minimal();
  json["X_ET"] = Json::parse(R"({"position_m": [0, 0, 0.2], "quaternion_wxyz": [1, 0, 0, 0]})");
  json["scan_stations"] = Json::parse(R"([{"position_m": [0.1, 0, 0.9], "quaternion_wxyz": [0, 1, 0, 0]},
                                          {"position_m": [-0.1, 0, 0.9], "quaternion_wxyz": [0, 1, 0, 0]}])");
  absl::StatusOr<CellConfig> config = ParseCellConfig(json, "");
  ASSERT_TRUE(config.ok()) << config.status();
  ASSERT_EQ(config->loop.scan_stations.size(), 2u);
  EXPECT_TRUE(config->loop.scan_stations[1].translation().isApprox(Eigen::Vector3d(-0.1, 0, 0.9)));
  EXPECT_TRUE(config->loop.X_ET.translation().isApprox(Eigen::Vector3d(0, 0, 0.2)));
  EXPECT_TRUE(std::get<SimulatedRobotOptions>(config->robot).X_ET.isApprox(config->loop.X_ET));

  Json empty = Minimal();
  empty["scan_stations"] = Json::array();
  EXPECT_NE(ErrorOf(empty).find("scan_stations: must be a non-empty list"), std::string::npos) << ErrorOf(empty);
  Json bad_pose = json;
  bad_pose["scan_stations"][1]["quaternion_wxyz"] = Json::parse("[0, 0, 0, 0]");
  EXPECT_NE(ErrorOf(bad_pose).find("scan_stations[1]"), std::string::npos) << ErrorOf(bad_pose);
  Json unreachable = json;
  unreachable["workspace"] = Json::parse(R"({"min_m": [-1, -1, 0], "max_m": [1, 1, 0.5], "max_tilt_deg": 180})");
  EXPECT_NE(ErrorOf(unreachable).find("scan_stations[0]"), std::string::npos) << ErrorOf(unreachable);

  Json wrist = Minimal();
  wrist["sensor"] = Json::parse(R"({"kind": "synthetic_bin", "mesh": "part.obj",
                                   "X_ES": {"position_m": [0.08, 0, 0.04], "quaternion_wxyz": [1, 0, 0, 0]}})");
  absl::StatusOr<CellConfig> bin = ParseCellConfig(wrist, "/data");
  ASSERT_TRUE(bin.ok()) << bin.status();
  const auto& bin_options = std::get<SyntheticBinOptions>(bin->sensor);
  ASSERT_TRUE(bin_options.X_ES.has_value());
  EXPECT_TRUE(bin_options.X_ES->translation().isApprox(Eigen::Vector3d(0.08, 0, 0.04)));
}

}  // namespace
}  // namespace binpick::cell
