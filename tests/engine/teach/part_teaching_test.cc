// Teaching a part from synthetic scans of its CAD (the CAD hidden from the teach step), and the bad inputs.
#include "engine/teach/part_teaching.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "engine/cloud/cloud_io.h"
#include "engine/cloud/support_planes.h"
#include "engine/mesh/mesh_import.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/teach_scan_render.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::vector<TeachScan> ScansOf(const SyntheticTeachScans& rendered, bool with_poses) {
  std::vector<TeachScan> scans;
  for (size_t k = 0; k < rendered.clouds_S.size(); ++k) {
    TeachScan s;
    s.cloud_S = rendered.clouds_S[k];
    if (with_poses) s.X_WS = rendered.X_WS[k];
    s.name = "s" + std::to_string(k + 1);
    scans.push_back(std::move(s));
  }
  return scans;
}

// The scans with their true sensor poses given in the frame the part had in the first scan (the world of a user
// who moves the part between scans and knows each move: X_WS = X_WO0 * X_OkW * X_WSk).
std::vector<TeachScan> ScansWithPosesInTheFirstPartsFrame(const SyntheticTeachScans& rendered) {
  std::vector<TeachScan> scans = ScansOf(rendered, false);
  for (size_t k = 0; k < scans.size(); ++k) {
    scans[k].X_WS = rendered.X_WO[0] * rendered.X_WO[k].inverse() * rendered.X_WS[k];
  }
  return scans;
}

// The part turned on the table by turn_deg about the vertical between scans (a turntable), seen from 50 deg
// elevation by a fixed sensor: neighbouring scans share the top and a side.
std::vector<TeachScanView> TurntableViews(int n, double turn_deg = 90.0) {
  std::vector<TeachScanView> views;
  for (int k = 0; k < n; ++k) {
    TeachScanView v;
    v.R_WO = Eigen::AngleAxisd(k * turn_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    v.elevation_rad = 50.0 * kDeg;
    v.azimuth_rad = 30.0 * kDeg;
    views.push_back(v);
  }
  return views;
}

TEST(PartTeaching, TeachesTheElbowFromTwoScansWithoutPosesAndFindsItOnATable) {
  const TriangleMesh cad_O = testing_parts::Elbow();
  absl::StatusOr<SyntheticTeachScans> rendered = RenderTeachScans(cad_O, TurntableViews(2), PinholeCamera{}, {}, 7);
  ASSERT_TRUE(rendered.ok()) << rendered.status();
  absl::StatusOr<TaughtPart> taught = TeachPartFromScans(ScansOf(*rendered, false));
  ASSERT_TRUE(taught.ok()) << taught.status();
  EXPECT_GT(taught->scans[1].overlap, 0.25);
  EXPECT_LT(taught->fidelity.median_m, 0.0005);
  EXPECT_LT(taught->fidelity.p95_m, 0.002);
  // O is the first scan's sensor frame: the CAD frame C sits at X_OC = X_S1C = X_WS1^-1 X_WC.
  const Eigen::Isometry3d X_OC = rendered->X_WS[0].inverse() * rendered->X_WO[0];
  // Scan 2's sensor, found by the PPF match + ICP, against the truth X_OS2 = X_OC X_CW X_WS2.
  const Eigen::Isometry3d X_OS2 = X_OC * rendered->X_WO[1].inverse() * rendered->X_WS[1];
  // At the part (its CAD centre seen from S2), the found and the true alignment agree within 2 mm.
  const Eigen::Vector3d p_S2 = (rendered->X_WS[1].inverse() * rendered->X_WO[1]) * cad_O.Bounds().center();
  EXPECT_LT((taught->scans[1].X_OS * p_S2 - X_OS2 * p_S2).norm(), 0.002);
  EXPECT_LT(Eigen::AngleAxisd(taught->scans[1].X_OS.linear().transpose() * X_OS2.linear()).angle(), 1.0 * kDeg);
  // Without poses O's Z is the first sensor's viewing axis: no 2D template, and the reply says why.
  EXPECT_FALSE(taught->template_2d.has_value());
  bool told = false;
  for (const std::string& w : taught->warnings) told = told || w.find("no 2D template") != std::string::npos;
  EXPECT_TRUE(told);

  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(taught->mesh_O);
  ASSERT_TRUE(model.ok()) << model.status();
  absl::StatusOr<std::shared_ptr<const PartModel>> cad_model = PartModel::Build(cad_O);
  ASSERT_TRUE(cad_model.ok());
  // Three elbows lying as taught (top up: the scans never saw the bottom), turned about the vertical, on the table.
  std::vector<Eigen::Isometry3d> X_WC;
  for (int k = 0; k < 3; ++k) {
    Eigen::Isometry3d X = RestOnTable(cad_O, Eigen::AngleAxisd((20.0 + 110.0 * k) * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix());
    X.translation().x() += 0.11 * (k - 1);
    X_WC.push_back(X);
  }
  const Eigen::Isometry3d X_WS = LookAtOrigin(0.6, 70 * kDeg, 10 * kDeg);
  absl::StatusOr<PointCloud> scene_S = RenderTeachScan(cad_O, X_WC, X_WS, PinholeCamera{}, {}, 21);
  ASSERT_TRUE(scene_S.ok());
  DetectionParams dp;
  dp.max_instances = 3;
  dp.time_budget_s = 10.0;
  dp.bin_planes_S = EstimateSupportPlanes_S(*scene_S);
  absl::StatusOr<DetectionResult> found = DetectParts(**model, *scene_S, dp);
  ASSERT_TRUE(found.ok()) << found.status();
  // Strictly right (CAD centre within 3 mm, rotation within 3 deg of an instance; ADD-S would forgive the elbow's
  // near-symmetric flips): at least one, as the best-scored detection.
  int correct = 0;
  for (const Detection& detection : found->detections) {
    const Eigen::Isometry3d X_SC = detection.X_SO * X_OC;
    for (const Eigen::Isometry3d& X : X_WC) {
      const Eigen::Isometry3d X_SC_true = X_WS.inverse() * X;
      const bool right = (X_SC * cad_O.Bounds().center() - X_SC_true * cad_O.Bounds().center()).norm() < 0.003 &&
                         Eigen::AngleAxisd(X_SC.linear().transpose() * X_SC_true.linear()).angle() < 3.0 * kDeg;
      correct += right ? 1 : 0;
    }
  }
  EXPECT_GE(correct, 1) << found->detections.size() << " detections";
}

TEST(PartTeaching, SaysWhichSidesWereNeverSeenFromOneScan) {
  const TriangleMesh cad_O = testing_parts::Elbow();
  absl::StatusOr<SyntheticTeachScans> rendered = RenderTeachScans(cad_O, TurntableViews(1), PinholeCamera{}, {}, 7);
  ASSERT_TRUE(rendered.ok());
  absl::StatusOr<TaughtPart> taught = TeachPartFromScans(ScansOf(*rendered, true));
  ASSERT_TRUE(taught.ok()) << taught.status();
  // O = W: the table's side (-Z) was never seen, and the warning says the acceptance test is not meaningful.
  bool bottom_unseen = false;
  for (const std::string& side : taught->coverage.unseen_sides) bottom_unseen = bottom_unseen || side.rfind("-Z", 0) == 0;
  EXPECT_TRUE(bottom_unseen);
  EXPECT_LT(taught->coverage.seen_share, 0.8);
  bool warned = false;
  for (const std::string& w : taught->warnings) warned = warned || w.find("acceptance test") != std::string::npos;
  EXPECT_TRUE(warned);
}

// Three turntable scans 120 deg apart and a fourth of the part turned over (180 deg about the table's X), that
// one seen from `azimuth_deg`: the turned-over scan shares only two sides with the others, and the box-like elbow
// offers wrong poses that overlap more than the true one (on main one placed the scan 752 mm / 180 deg off at
// azimuth 30, another 90 deg off at azimuth 0, both unnoticed).
std::vector<TeachScanView> TurnedOverLastViews(double azimuth_deg) {
  std::vector<TeachScanView> views = TurntableViews(3, 120.0);
  TeachScanView v;
  v.R_WO = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  v.elevation_rad = 50.0 * kDeg;
  v.azimuth_rad = azimuth_deg * kDeg;
  views.push_back(v);
  return views;
}

TEST(PartTeaching, RefusesOrAlignsCorrectlyAScanOfThePartTurnedOver) {
  const TriangleMesh cad_O = testing_parts::Elbow();
  for (const double azimuth_deg : {30.0, 0.0}) {
    SCOPED_TRACE(azimuth_deg);
    absl::StatusOr<SyntheticTeachScans> rendered =
        RenderTeachScans(cad_O, TurnedOverLastViews(azimuth_deg), PinholeCamera{}, {}, 11);
    ASSERT_TRUE(rendered.ok()) << rendered.status();
    absl::StatusOr<TaughtPart> taught = TeachPartFromScans(ScansOf(*rendered, false));
    if (!taught.ok()) {
      // Refused: the message names the scan, and no part comes back.
      EXPECT_EQ(taught.status().code(), absl::StatusCode::kFailedPrecondition);
      EXPECT_NE(taught.status().message().find("scan 4 (s4)"), std::string::npos) << taught.status();
      continue;
    }
    // Accepted: then scan 4's sensor must be where it was (X_OS4 = X_OC X_CW X_WS4), at the part within 3 mm.
    const Eigen::Isometry3d X_OC = rendered->X_WS[0].inverse() * rendered->X_WO[0];
    const Eigen::Isometry3d X_OS4 = X_OC * rendered->X_WO[3].inverse() * rendered->X_WS[3];
    const Eigen::Vector3d p_S4 = (rendered->X_WS[3].inverse() * rendered->X_WO[3]) * cad_O.Bounds().center();
    EXPECT_LT((taught->scans[3].X_OS * p_S4 - X_OS4 * p_S4).norm(), 0.003);
    EXPECT_LT(Eigen::AngleAxisd(taught->scans[3].X_OS.linear().transpose() * X_OS4.linear()).angle(), 2.0 * kDeg);
  }
}

// The scans' placement at the part (the CAD centre as scan k saw it) against the truth, in O = S1.
struct PlacementError {
  double at_part_m = 0.0, rotation_rad = 0.0;
};
PlacementError ScanPlacementError(const SyntheticTeachScans& rendered, const TaughtPart& taught, size_t k,
                                  const TriangleMesh& cad_O) {
  const Eigen::Isometry3d X_OC = rendered.X_WS[0].inverse() * rendered.X_WO[0];
  const Eigen::Isometry3d X_OS = X_OC * rendered.X_WO[k].inverse() * rendered.X_WS[k];
  const Eigen::Vector3d p_S = (rendered.X_WS[k].inverse() * rendered.X_WO[k]) * cad_O.Bounds().center();
  return {(taught.scans[k].X_OS * p_S - X_OS * p_S).norm(),
          Eigen::AngleAxisd(taught.scans[k].X_OS.linear().transpose() * X_OS.linear()).angle()};
}

// Without sensor poses the turned-over scan shares only sides with the others, and ICP tilted and lifted it along
// them to more overlap (2.7 mm / 1.9 deg at the part before session 11); the support contact (its table is the
// plane of the top face the upright scans saw) and the joint pass hold every scan within 1.5 mm / 1 deg.
TEST(PartTeaching, PutsTheTurnedOverScanOntoItsSupportContactWithoutPoses) {
  const TriangleMesh cad_O = testing_parts::Elbow();
  absl::StatusOr<SyntheticTeachScans> rendered =
      RenderTeachScans(cad_O, TurnedOverLastViews(30.0), PinholeCamera{}, {}, 11);
  ASSERT_TRUE(rendered.ok()) << rendered.status();
  absl::StatusOr<TaughtPart> taught = TeachPartFromScans(ScansOf(*rendered, false));
  ASSERT_TRUE(taught.ok()) << taught.status();
  EXPECT_TRUE(taught->scans[3].support_contact);
  for (size_t k = 1; k < 4; ++k) {
    SCOPED_TRACE(k);
    const PlacementError e = ScanPlacementError(*rendered, *taught, k, cad_O);
    EXPECT_LT(e.at_part_m, 0.0015);
    EXPECT_LT(e.rotation_rad, 1.0 * kDeg);
  }
}

// A round tube turned over shares only its flanks with the upright scans: the pipe elbow's turned-over scan truly
// overlaps them by 18 % of its points (24 % where ICP puts it), under the 40 % of all points the aligner asked
// before session 12, which refused it. Measured where the upright scans could have seen it too (predicted
// co-visibility: 4-6 % of its points), it agrees with them at 100 %, and it is aligned (1.5 mm at the part).
TEST(PartTeaching, AlignsTheTurnedOverPipeElbowWithoutPosesWhereTheUprightScansCouldSeeIt) {
  const TriangleMesh cad_O = testing_parts::PipeElbow();
  absl::StatusOr<SyntheticTeachScans> rendered =
      RenderTeachScans(cad_O, TurnedOverLastViews(30.0), PinholeCamera{}, {}, 11);
  ASSERT_TRUE(rendered.ok()) << rendered.status();
  absl::StatusOr<TaughtPart> taught = TeachPartFromScans(ScansOf(*rendered, false));
  ASSERT_TRUE(taught.ok()) << taught.status();
  EXPECT_LT(taught->scans[3].overlap, 0.4);
  EXPECT_GT(taught->scans[3].covisible_overlap, 0.9);
  for (size_t k = 1; k < 4; ++k) {
    SCOPED_TRACE(k);
    const PlacementError e = ScanPlacementError(*rendered, *taught, k, cad_O);
    EXPECT_LT(e.at_part_m, 0.003);
    EXPECT_LT(e.rotation_rad, 5.0 * kDeg);
  }
}

// Scans of two different parts (the elbow, then the pipe elbow) are not one part: refused, naming the scan.
TEST(PartTeaching, RefusesAScanOfAnotherPart) {
  const TriangleMesh elbow = testing_parts::Elbow(), pipe = testing_parts::PipeElbow();
  absl::StatusOr<SyntheticTeachScans> a = RenderTeachScans(elbow, TurntableViews(1), PinholeCamera{}, {}, 11);
  absl::StatusOr<SyntheticTeachScans> b = RenderTeachScans(pipe, TurntableViews(2), PinholeCamera{}, {}, 12);
  ASSERT_TRUE(a.ok() && b.ok());
  std::vector<TeachScan> scans = ScansOf(*a, false);
  scans.push_back(ScansOf(*b, false)[1]);
  scans[1].name = "pipe.ply";
  absl::StatusOr<TaughtPart> r = TeachPartFromScans(scans);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition)
      << (r.ok() ? r->scans[1].covisible_overlap : -1.0) << " " << (r.ok() ? r->scans[1].covisible_share : -1.0);
  EXPECT_NE(r.status().message().find("scan 2 (pipe.ply) does not overlap"), std::string::npos) << r.status();
}

// With sensor poses the scans stay where the poses put them: ICP moved the true pose of the turned-over scan 14 mm
// / 2.2 deg (at the sensor) for more overlap before session 11.
TEST(PartTeaching, KeepsTrueSensorPosesOfAScanOfThePartTurnedOver) {
  const TriangleMesh cad_O = testing_parts::Elbow();
  absl::StatusOr<SyntheticTeachScans> rendered =
      RenderTeachScans(cad_O, TurnedOverLastViews(30.0), PinholeCamera{}, {}, 11);
  ASSERT_TRUE(rendered.ok()) << rendered.status();
  const std::vector<TeachScan> scans = ScansWithPosesInTheFirstPartsFrame(*rendered);
  absl::StatusOr<TaughtPart> taught = TeachPartFromScans(scans);
  ASSERT_TRUE(taught.ok()) << taught.status();
  for (size_t k = 1; k < 4; ++k) {
    SCOPED_TRACE(k);
    EXPECT_LT((taught->scans[k].X_OS.translation() - scans[k].X_WS->translation()).norm(), 0.0005);
    EXPECT_LT(Eigen::AngleAxisd(taught->scans[k].X_OS.linear().transpose() * scans[k].X_WS->linear()).angle(),
              0.1 * kDeg);
  }
}

// The L elbow's +Y faces (the long leg's inner face beside the cube, the cube's end) are seen only at grazing angles
// and sparsely; the statistical outlier removal at 2.5 sigma took them for outliers (+Y 69 % seen), and the taught
// model missed elbows lying +Y up in piles (4 of 11 settled). At 5 sigma: 91 %, none missed.
TEST(PartTeaching, KeepsTheSparsePointsOfTheElbowsFacesSeenAtGrazingAngles) {
  const TriangleMesh cad_O = testing_parts::Elbow();
  absl::StatusOr<SyntheticTeachScans> rendered =
      RenderTeachScans(cad_O, TurnedOverLastViews(30.0), PinholeCamera{}, {}, 11);
  ASSERT_TRUE(rendered.ok()) << rendered.status();
  absl::StatusOr<TaughtPart> taught = TeachPartFromScans(ScansWithPosesInTheFirstPartsFrame(*rendered));
  ASSERT_TRUE(taught.ok()) << taught.status();
  EXPECT_GT(taught->coverage.side_seen_share[2], 0.85);  // +Y of O = +Y of the CAD (RestOnTable without a turn)
  EXPECT_GT(taught->coverage.seen_share, 0.97);
}

// With sensor poses (O = W, Z the table's normal) the taught part gets a 2D template: its silhouette above the
// table, as the CAD's silhouette within 3.5 % of the area and 1.5 mm of the outline's rectangle. Before session 12
// it was 4.0 % and 2.25 mm larger on the 70 mm side: Poisson's surface reached 4 mm past the last points of the short
// arm's end, which a triangle within 1.5 mm of a point kept; capped by the points (and 3 mm above the table, past
// Poisson's skirt) +2.9 % and 1.25 mm.
TEST(PartTeaching, TaughtWithSensorPosesItGetsThe2dTemplateOfItsSilhouetteAboveTheTable) {
  const PlanarShape shape = MakeLPipeJointShape();
  absl::StatusOr<SyntheticTeachScans> rendered =
      RenderTeachScans(shape.mesh_O, TurntableViews(3, 120.0), PinholeCamera{}, {}, 5);
  ASSERT_TRUE(rendered.ok()) << rendered.status();
  const std::vector<TeachScan> scans = ScansWithPosesInTheFirstPartsFrame(*rendered);
  absl::StatusOr<TaughtPart> taught = TeachPartFromScans(scans);
  ASSERT_TRUE(taught.ok()) << taught.status();
  ASSERT_TRUE(taught->template_2d.has_value());
  absl::StatusOr<PartTemplate2d> cad = PartTemplate2d::FromMesh(shape.mesh_O, taught->template_2d->m_per_px());
  ASSERT_TRUE(cad.ok());
  EXPECT_NEAR(taught->template_2d->area_m2(), cad->area_m2(), 0.035 * cad->area_m2());
  const auto sides = [](const cv::RotatedRect& r) {
    return std::make_pair(std::min(r.size.width, r.size.height), std::max(r.size.width, r.size.height));
  };
  EXPECT_NEAR(sides(taught->template_2d->min_area_rect_O()).first, sides(cad->min_area_rect_O()).first, 0.0015);
  EXPECT_NEAR(sides(taught->template_2d->min_area_rect_O()).second, sides(cad->min_area_rect_O()).second, 0.0015);
}

// opencv-doc's parasaurolophus model file (points with outward normals all around, mm) taught as one scan, then
// looked for in both real scenes beside the model of the file's own mesh. On main the normals were all turned
// toward the file's origin (as for a scan from one view), the surface ballooned (22 % seen) and the taught model
// found the part in neither scene.
TEST(PartTeaching, TaughtFromTheOpencvModelFileItIsFoundAgainInBothRealScans) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/surface_matching/data/";
  std::ifstream f(dir + "parasaurolophus_6700.ply", std::ios::binary);
  if (!f) GTEST_SKIP() << "opencv-doc is not installed";
  std::stringstream bytes;
  bytes << f.rdbuf();
  absl::StatusOr<TriangleMesh> mesh = ImportMesh(bytes.str(), MeshFileFormat::kPly, 1e-3);
  absl::StatusOr<LoadedCloud> as_scan = LoadCloudFile(dir + "parasaurolophus_6700.ply", 1e-3);
  ASSERT_TRUE(mesh.ok() && as_scan.ok());
  absl::StatusOr<TaughtPart> taught = TeachPartFromScans({{as_scan->cloud, std::nullopt, "parasaurolophus_6700.ply"}});
  ASSERT_TRUE(taught.ok()) << taught.status();
  // The file's sparse points split into pieces (one of 16 % of them): all of the part is kept, not the largest
  // piece alone.
  EXPECT_GT(static_cast<double>(taught->scans[0].part_points), 0.95 * static_cast<double>(taught->scans[0].prepared_points));
  EXPECT_GT(taught->coverage.seen_share, 0.6);
  EXPECT_LT(taught->fidelity.p95_m, 0.003);
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(taught->mesh_O);
  absl::StatusOr<std::shared_ptr<const PartModel>> file_model = PartModel::Build(*mesh);
  ASSERT_TRUE(model.ok() && file_model.ok());
  DetectionParams dp;
  dp.max_instances = 1;
  dp.time_budget_s = 10.0;
  for (const char* file : {"rs1_normals.ply", "rs22_proc2.ply"}) {
    SCOPED_TRACE(file);
    absl::StatusOr<LoadedCloud> scene = LoadCloudFile(dir + file, 1e-3);
    ASSERT_TRUE(scene.ok());
    absl::StatusOr<DetectionResult> found = DetectParts(**model, scene->cloud, dp);
    absl::StatusOr<DetectionResult> reference = DetectParts(**file_model, scene->cloud, dp);
    ASSERT_TRUE(found.ok() && reference.ok());
    ASSERT_EQ(found->detections.size(), 1u);
    ASSERT_EQ(reference->detections.size(), 1u);
    // O of the taught part is the file's frame, as is the mesh's: the two poses compare directly.
    const PoseDistance d =
        SymmetricPoseDistance(found->detections[0].X_SO, reference->detections[0].X_SO, PartSymmetry{});
    EXPECT_LT(d.translation_m, 0.01);
    EXPECT_LT(d.rotation_rad, 2.0 * kDeg);
  }
}

TEST(PartTeaching, RefusesAnEmptyScanAndAScanOfTheTableAlone) {
  TeachScan empty;
  empty.name = "empty.ply";
  absl::StatusOr<TaughtPart> r = TeachPartFromScans({empty});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("empty.ply) is empty"), std::string::npos) << r.status();
  absl::StatusOr<PointCloud> table =
      RenderTeachScan(TriangleMesh{}, {}, LookAtOrigin(0.5, 1.0, 0.0), PinholeCamera{}, {}, 1);
  ASSERT_TRUE(table.ok());
  TeachScan t;
  t.cloud_S = *table;
  t.name = "table.ply";
  r = TeachPartFromScans({t});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("shows no part"), std::string::npos) << r.status();
}

TEST(PartTeaching, RefusesAScanWithTwoObjects) {
  const TriangleMesh cad_O = testing_parts::Elbow();
  Eigen::Isometry3d X_WO1 = RestOnTable(cad_O, Eigen::Matrix3d::Identity()), X_WO2 = X_WO1;
  X_WO1.translation().x() -= 0.06;
  X_WO2.translation().x() += 0.06;
  absl::StatusOr<PointCloud> cloud =
      RenderTeachScan(cad_O, {X_WO1, X_WO2}, LookAtOrigin(0.5, 1.2, 0.3), PinholeCamera{}, {}, 1);
  ASSERT_TRUE(cloud.ok());
  TeachScan s;
  s.cloud_S = *cloud;
  s.name = "two.ply";
  absl::StatusOr<TaughtPart> r = TeachPartFromScans({s});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("two objects"), std::string::npos) << r.status();
}

TEST(PartTeaching, RefusesScansThatDoNotOverlap) {
  // Scan 1 the elbow, scan 2 a plate larger than any face of it: no pose puts enough of the plate on the elbow.
  const TriangleMesh elbow = testing_parts::Elbow(), box = MakeBoxMesh(Eigen::Vector3d(0.12, 0.08, 0.005));
  const Eigen::Isometry3d X_WS = LookAtOrigin(0.5, 1.0, 0.2);
  absl::StatusOr<PointCloud> a = RenderTeachScan(elbow, {RestOnTable(elbow, Eigen::Matrix3d::Identity())}, X_WS,
                                                 PinholeCamera{}, {}, 1);
  absl::StatusOr<PointCloud> b = RenderTeachScan(box, {RestOnTable(box, Eigen::Matrix3d::Identity())}, X_WS,
                                                 PinholeCamera{}, {}, 2);
  ASSERT_TRUE(a.ok() && b.ok());
  std::vector<TeachScan> scans(2);
  scans[0].cloud_S = *a, scans[0].name = "a.ply";
  scans[1].cloud_S = *b, scans[1].name = "b.ply";
  absl::StatusOr<TaughtPart> r = TeachPartFromScans(scans);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition) << (r.ok() ? r->scans[1].overlap : -1.0);
  EXPECT_NE(r.status().message().find("scan 2 (b.ply) does not overlap"), std::string::npos) << r.status();
}

}  // namespace
}  // namespace binpick
