// The `binpick` command against a real binpickd: the user's path through the README.

#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>

#include "engine/calibration/homography.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/synthetic_conveyor_image.h"
#include "engine/sim/teach_scan_render.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"
#include "tests/engine/recognition3d/test_parts.h"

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

// A teach scan as the user's file: ASCII PLY, millimetres, the finite points of a rendered scan.
void WriteScanPly(const PointCloud& cloud_S, const std::string& path) {
  std::vector<Eigen::Vector3f> points;
  for (const Eigen::Vector3f& p : cloud_S.points) {
    if (p.allFinite()) points.push_back(p * 1e3f);
  }
  std::ofstream f(path);
  f << "ply\nformat ascii 1.0\nelement vertex " << points.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (const Eigen::Vector3f& p : points) f << p.x() << " " << p.y() << " " << p.z() << "\n";
}

// The elbow on the table turned by yaw_deg, seen from 50 deg elevation (as a turntable scan), into `path`.
void WriteElbowScan(const std::vector<double>& x_offsets_m, double yaw_deg, uint32_t seed, const std::string& path) {
  const TriangleMesh elbow = testing_parts::Elbow();
  std::vector<Eigen::Isometry3d> X_WO;
  for (const double dx : x_offsets_m) {
    X_WO.push_back(RestOnTable(elbow, Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix()));
    X_WO.back().translation().x() += dx;
  }
  const absl::StatusOr<PointCloud> cloud =
      RenderTeachScan(elbow, X_WO, LookAtOrigin(0.5, 50.0 * M_PI / 180.0, 30.0 * M_PI / 180.0), PinholeCamera{}, {}, seed);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  WriteScanPly(*cloud, path);
}

// Bad teach input through the CLI against a real binpickd: each is refused with exit 2 and a message that says
// what was wrong, and nothing reaches the catalog; two good scans of the same part are taught and stored.
TEST_F(CliE2E, TeachRefusesTwoObjectsAnEmptyScanAndScansThatDoNotOverlapAndStoresNothing) {
  const std::string two = dir_.file("two.ply"), empty = dir_.file("empty.ply"), a = dir_.file("a.ply"),
                    b = dir_.file("b.ply"), plate = dir_.file("plate.ply");
  WriteElbowScan({-0.06, 0.06}, 0.0, 1, two);
  WriteScanPly(PointCloud{}, empty);
  WriteElbowScan({0.0}, 0.0, 2, a);
  WriteElbowScan({0.0}, 90.0, 3, b);
  const TriangleMesh box = MakeBoxMesh(Eigen::Vector3d(0.12, 0.08, 0.005));
  const absl::StatusOr<PointCloud> plate_S = RenderTeachScan(box, {RestOnTable(box, Eigen::Matrix3d::Identity())},
                                                             LookAtOrigin(0.5, 1.0, 0.2), PinholeCamera{}, {}, 4);
  ASSERT_TRUE(plate_S.ok());
  WriteScanPly(*plate_S, plate);
  const struct {
    std::string args, message;
  } cases[] = {
      {"--scan " + two, "shows two objects"},
      {"--scan " + empty, "empty"},
      {"--scan " + a + " --scan " + plate, "does not overlap the scans before it"},
  };
  for (const auto& c : cases) {
    const CliResult r = Run("parts teach --id bad --units mm " + c.args);
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find(c.message), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("nothing stored"), std::string::npos) << r.out;
    EXPECT_EQ(Run("parts get bad").exit_code, 5);  // NOT_FOUND: nothing stored
  }
  const CliResult listed = Run("parts list --json");
  ASSERT_EQ(listed.exit_code, 0) << listed.out;
  EXPECT_EQ(nlohmann::json::parse(listed.out).value("parts", nlohmann::json::array()).size(), 0u) << listed.out;
  // The same check sees a part that teaching did store.
  const CliResult taught = Run("parts teach --id elbow --units mm --scan " + a + " --scan " + b);
  ASSERT_EQ(taught.exit_code, 0) << taught.out;
  const CliResult got = Run("parts get elbow --json");
  ASSERT_EQ(got.exit_code, 0) << got.out;
  EXPECT_EQ(nlohmann::json::parse(got.out)["source"], "scan") << got.out;
}

// A 4x4 pose in millimetres for a --sensor-poses file.
nlohmann::json MatrixMm(const Eigen::Isometry3d& X) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(X.matrix()(r, c) * (c == 3 && r < 3 ? 1e3 : 1.0));
    rows.push_back(row);
  }
  return rows;
}

double YawOfQuaternion(const nlohmann::json& q) {
  const Eigen::Quaterniond r(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
  const Eigen::Vector3d x = r * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

// Issue 21 item 3: a part taught from scans with sensor poses gets a 2D template (its taught silhouette above the
// table), and `binpick pick` finds it in a conveyor image of the real part (rendered from its CAD outline), at the
// CAD part's pose within 1.5 mm / 1.5 deg once the taught frame O is related to the CAD's (X_OC, from the render).
TEST_F(CliE2E, APartTaughtWithSensorPosesIsPickedIn2dByItsTaughtSilhouette) {
  const PlanarShape shape = MakeLPipeJointShape();
  std::vector<TeachScanView> views(3);
  for (int k = 0; k < 3; ++k) {
    views[k].R_WO = Eigen::AngleAxisd(k * 120.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    views[k].elevation_rad = 50.0 * M_PI / 180.0;
    views[k].azimuth_rad = 30.0 * M_PI / 180.0;
  }
  const absl::StatusOr<SyntheticTeachScans> rendered = RenderTeachScans(shape.mesh_O, views, PinholeCamera{}, {}, 5);
  ASSERT_TRUE(rendered.ok()) << rendered.status();
  nlohmann::json poses = {{"units", "mm"}, {"scans", nlohmann::json::array()}};
  std::string scan_args;
  for (int k = 0; k < 3; ++k) {
    const std::string file = dir_.file("l" + std::to_string(k + 1) + ".ply");
    WriteScanPly(rendered->clouds_S[k], file);
    scan_args += " --scan " + file;
    // The sensor in scan 1's world, as a turntable that knows its turns reports it.
    const Eigen::Isometry3d X_WS = rendered->X_WO[0] * rendered->X_WO[k].inverse() * rendered->X_WS[k];
    poses["scans"].push_back({{"file", file}, {"X_WS", MatrixMm(X_WS)}});
  }
  std::ofstream(dir_.file("poses.json")) << poses.dump();
  const CliResult taught = Run("parts teach --id taught-l --units mm --sensor-poses " + dir_.file("poses.json") + scan_args);
  ASSERT_EQ(taught.exit_code, 0) << taught.out;
  EXPECT_NE(taught.out.find("2D template"), std::string::npos) << taught.out;
  const CliResult cell = Run("cells create --id belt --default-part taught-l --spec " + DemoFile("belt_cell.json"));
  ASSERT_EQ(cell.exit_code, 0) << cell.out;
  const CliResult calibrated =
      Run("calibrate homography --cell belt --id seed --pairs " + DemoFile("seed_table3_pairs.csv"));
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.out;
  SyntheticConveyorParams params;
  params.num_parts = 2;
  const absl::StatusOr<SyntheticConveyorImage> image = RenderSyntheticConveyorImage(shape, params, 21);
  ASSERT_TRUE(image.ok()) << image.status();
  ASSERT_TRUE(cv::imwrite(dir_.file("belt.png"), image->gray));
  const CliResult picked = Run("pick --cell belt --image " + dir_.file("belt.png") + " --json");
  ASSERT_EQ(picked.exit_code, 0) << picked.out;
  const nlohmann::json reply = nlohmann::json::parse(picked.out);
  ASSERT_EQ(reply["detections"].size(), 2u) << picked.out;
  // O of the taught part = scan 1's world W1; the CAD frame C sat at X_W1C = X_WO[0] there (a turn about Z and a
  // shift on the table): the CAD pose of a detection is X_WO * X_OC in the belt's plane.
  const Eigen::Isometry3d& X_OC = rendered->X_WO[0];
  const double yaw_OC = std::atan2(X_OC.linear()(1, 0), X_OC.linear()(0, 0));
  for (const SyntheticPartTruth& truth : image->parts) {
    double best_mm = 1e9, yaw_err_deg = 1e9;
    for (const nlohmann::json& d : reply["detections"]) {
      const double yaw = YawOfQuaternion(d["X_WO"]["quaternion_wxyz"]);
      const Eigen::Vector2d t_WO(d["X_WO"]["position_m"][0].get<double>(), d["X_WO"]["position_m"][1].get<double>());
      const Eigen::Vector2d t_WC = t_WO + Eigen::Rotation2Dd(yaw) * X_OC.translation().head<2>();
      const double mm = 1e3 * (t_WC - Eigen::Vector2d(truth.pose_W.x_m, truth.pose_W.y_m)).norm();
      if (mm < best_mm) {
        best_mm = mm;
        yaw_err_deg = std::abs(WrapAngle(yaw + yaw_OC - truth.pose_W.yaw_rad)) * 180.0 / M_PI;
      }
    }
    std::printf("taught 2D pick: %.3f mm, %.3f deg from the CAD pose\n", best_mm, yaw_err_deg);
    EXPECT_LT(best_mm, 1.0);  // the issue's bar; measured 0.05 mm / 0.08-0.14 deg
    EXPECT_LT(yaw_err_deg, 1.0);
  }
  // Taught without the poses: no template, and a 2D pick refuses the part instead of matching a tilted view.
  const CliResult unposed = Run("parts teach --id taught-l-np --units mm" + scan_args);
  ASSERT_EQ(unposed.exit_code, 0) << unposed.out;
  EXPECT_NE(unposed.out.find("no 2D template"), std::string::npos) << unposed.out;
  const CliResult refused = Run("pick --cell belt --part taught-l-np --image " + dir_.file("belt.png"));
  EXPECT_EQ(refused.exit_code, 9) << refused.out;  // FAILED_PRECONDITION
  EXPECT_NE(refused.out.find("--sensor-poses"), std::string::npos) << refused.out;
}

}  // namespace
}  // namespace binpick::testing
