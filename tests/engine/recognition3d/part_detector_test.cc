#include "engine/recognition3d/part_detector.h"

#include <cstdio>
#include <fstream>
#include <optional>
#include <random>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "engine/cloud/cloud_io.h"
#include "engine/mesh/bin_mesh.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/bin_depth_render.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

using testing_parts::AddS;

const char kOpencvData[] = "/usr/share/doc/opencv-doc/examples/surface_matching/data/";

struct BinCase {
  SyntheticBinScene scene;
  PointCloud cloud_S;
};

BinCase MakeBin(const TriangleMesh& mesh, uint32_t seed, int instances) {
  SyntheticBinParams p;
  p.seed = seed;
  p.num_instances = instances;
  auto scene = MakeSyntheticBinScene(mesh, p);
  EXPECT_TRUE(scene.ok()) << scene.status();
  auto cloud = SyntheticSceneCloud_S(*scene);
  EXPECT_TRUE(cloud.ok()) << cloud.status();
  return {*scene, *cloud};
}

std::shared_ptr<const PartModel> BuildModel(const TriangleMesh& mesh, const PartSymmetry& symmetry = {}) {
  PartModelParams p;
  p.symmetry = symmetry;
  auto model = PartModel::Build(mesh, p);
  EXPECT_TRUE(model.ok()) << model.status();
  return *model;
}

// Index of the instance nearest by ADD-S, and that ADD-S.
std::pair<int, double> BestMatch(const PartModel& model, const Eigen::Isometry3d& X_SO,
                                 const std::vector<SyntheticInstance>& instances) {
  std::pair<int, double> best{-1, std::numeric_limits<double>::infinity()};
  for (size_t i = 0; i < instances.size(); ++i) {
    const double a = AddS(model, X_SO, instances[i].X_SO);
    if (a < best.second) best = {static_cast<int>(i), a};
  }
  return best;
}

TEST(PartDetector, FindsMostVisibleElbowsInSyntheticBinsWithAddSBelowTenPercent) {
  const TriangleMesh mesh = testing_parts::Elbow();
  const auto model = BuildModel(mesh);
  int visible = 0, found = 0, returned = 0, correct = 0;
  for (uint32_t seed : {11u, 12u}) {
    const BinCase bin = MakeBin(mesh, seed, 6);
    DetectionParams params;
    params.max_instances = 6;
    params.time_budget_s = 10.0;
    auto result = DetectParts(*model, bin.cloud_S, params);
    ASSERT_TRUE(result.ok()) << result.status();
    std::vector<uint8_t> matched(bin.scene.instances.size(), 0);
    for (const Detection& d : result->detections) {
      ++returned;
      const auto [i, adds] = BestMatch(*model, d.X_SO, bin.scene.instances);
      if (adds < 0.1 * model->diameter_m()) {
        ++correct;
        matched[i] = 1;
      }
      EXPECT_LT(d.p_value, 0.01);
      EXPECT_GE(d.inlier_fraction, 0.0);
      EXPECT_LE(d.inlier_fraction, 1.0);
    }
    for (size_t i = 0; i < matched.size(); ++i) {
      if (bin.scene.instances[i].visible_fraction >= 0.6) ++visible, found += matched[i];
    }
    for (size_t k = 1; k < result->detections.size(); ++k) {
      EXPECT_GE(result->detections[k - 1].score, result->detections[k].score);  // best first
    }
  }
  ASSERT_GT(visible, 4);
  EXPECT_GE(found, 0.7 * visible) << found << " of " << visible;
  EXPECT_GE(correct, 0.8 * returned) << correct << " of " << returned;
}

// Plates lying flat on the bin floor, seen from above, show one flat face: only the distances between coplanar
// points (the model's common feature cells) carry its outline, and point-to-plane ICP leaves the in-plane shift
// free. With the bin floor and walls given as bin planes, common cells voting (strided) and the point-to-point
// term, nearly all are found, and none falsely: an elbow posed on edge across two flat ones passes the test
// (inliers 0.99) and must give way to the flat one whose score is far higher (replace_score_ratio). Only the
// defaults are asserted: how a switched-off rule does differs between CPUs (Embree's instruction set).
TEST(PartDetector, FindsElbowsLyingFlatOnTheFloor) {
  const TriangleMesh mesh = testing_parts::Elbow();
  const auto model = BuildModel(mesh);
  SyntheticBinParams bp;
  bp.seed = 21;
  bp.num_instances = 10;
  bp.settle_tilt_max_rad = 0.05;
  bp.bin_inner_size_m = Eigen::Vector3d(0.60, 0.45, 0.25);
  auto scene = MakeSyntheticBinScene(mesh, bp);
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto cloud = SyntheticSceneCloud_S(*scene);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  DetectionParams params;
  params.max_instances = static_cast<int>(scene->instances.size());
  params.time_budget_s = 20.0;
  params.roi_S = testing_parts::BinInteriorRoi_S(scene->X_WS, scene->X_WB, bp.bin_inner_size_m, 0.005, -0.005);
  params.bin_planes_S = BinPlanes_S(scene->X_WS.inverse() * scene->X_WB, bp.bin_inner_size_m);
  auto result = DetectParts(*model, *cloud, params);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_GT(result->bin_points, result->prepared_points);  // most of the view is the bin
  int found = 0, visible = 0, false_detections = 0;
  std::vector<uint8_t> matched(scene->instances.size(), 0);
  for (const Detection& d : result->detections) {
    const auto [i, adds] = BestMatch(*model, d.X_SO, scene->instances);
    if (i >= 0 && adds < 0.1 * model->diameter_m()) {
      matched[i] = 1;
    } else {
      ++false_detections;
    }
  }
  for (size_t i = 0; i < matched.size(); ++i) {
    if (scene->instances[i].visible_fraction >= 0.6) ++visible, found += matched[i];
  }
  ASSERT_GE(visible, 8);
  EXPECT_GE(found, visible - 1) << found << " of " << visible;
  EXPECT_EQ(false_detections, 0);
}

// Brackets standing on the end of their base with the upright's outer face up: the view is one 40 x 50 mm plate
// with a hole, which matches every flat region of the part at many rotations with near-equal votes (the scene
// has no points where a wrong pose puts surface, and votes never count those). The true pose is one peak among
// hundreds; ranking many peaks of a reference by the free-space check (QuickInlierFraction) finds it, taking the
// five strongest by votes (peaks_per_reference = hypotheses_per_reference) loses most of them. Turned over about
// the face, the bracket shows the same outline with the hole 10 mm away: local competition keeps the true one. With
// the turn-over check on: a half turn about the face's normal shows the same face with the base (hidden) elsewhere,
// so the check must keep the pose as turn-ambiguous (the turn is invisible from here), not refuse it.
TEST(PartDetector, FindsBracketsShowingOnlyTheirUprightFace) {
  const TriangleMesh mesh = testing_parts::BracketWithHoles();
  const auto model = BuildModel(mesh);
  const Eigen::Vector3d inner(0.40, 0.30, 0.20);
  const TriangleMesh bin_W = MakeBinMesh(inner, 0.01);  // B = W
  const Eigen::Isometry3d X_WS = DefaultBinSensorPose(Eigen::Isometry3d::Identity());
  std::vector<Eigen::Isometry3d> X_WO;
  int k = 0;
  for (const double x : {-0.12, 0.0, 0.12}) {
    for (const double y : {-0.07, 0.07}) {
      // O +X straight down (the upright's outer face, at x_O = -45 mm, faces the sensor), turned about the vertical.
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = (Eigen::AngleAxisd(0.9 * k++, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitY())).toRotationMatrix();
      double z_min = std::numeric_limits<double>::infinity();
      for (const auto& v : mesh.vertices) z_min = std::min(z_min, (X * v.cast<double>()).z());
      X.translation() = Eigen::Vector3d(x, y, 0.0005 - z_min);
      X_WO.push_back(X);
    }
  }
  SyntheticBinScene scene;
  scene.X_WS = X_WS;
  scene.X_WB = Eigen::Isometry3d::Identity();
  ASSERT_TRUE(RenderBinDepth(mesh, bin_W, X_WO, scene.camera, X_WS, SyntheticBinParams{}, 5, &scene.depth_m,
                             &scene.instance_id).ok());
  auto cloud = SyntheticSceneCloud_S(scene);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  const auto found_with = [&](int peaks_per_reference) {
    DetectionParams params;
    params.max_instances = static_cast<int>(X_WO.size());
    params.time_budget_s = 20.0;
    params.roi_S = testing_parts::BinInteriorRoi_S(X_WS, scene.X_WB, inner, 0.005, -0.005);
    params.bin_planes_S = BinPlanes_S(X_WS.inverse(), inner);
    params.voting.peaks_per_reference = peaks_per_reference;
    params.check_turn_overs = true;
    auto result = DetectParts(*model, *cloud, params);
    EXPECT_TRUE(result.ok()) << result.status();
    int found = 0;
    for (const Eigen::Isometry3d& X : X_WO) {
      for (const Detection& d : result->detections) {
        if (AddS(*model, d.X_SO, X_WS.inverse() * X) < 0.1 * model->diameter_m()) {
          ++found;
          break;
        }
      }
    }
    return found;
  };
  const int found = found_with(VotingParams{}.peaks_per_reference);
  EXPECT_GE(found, 5) << found << " of " << X_WO.size();
}

TEST(TestParts, MeshesAreClosedWithOutwardNormals) {
  // Signed volume by the divergence theorem: positive and equal to the solid's volume only for a closed surface
  // with outward (counter-clockwise) triangles.
  const auto volume = [](const TriangleMesh& m) {
    double v = 0.0;
    for (const auto& t : m.triangles) {
      v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
    }
    return v;
  };
  const double hole = 8.0 * std::sin(2.0 * M_PI / 16.0) * 0.004 * 0.004 * 0.006;  // 16-gon holes
  EXPECT_NEAR(volume(testing_parts::PlateWithHoles(9, 5, 0.010, 0.006, 0.004, {{2, 1}, {2, 3}, {7, 1}})),
              0.09 * 0.05 * 0.006 - 3 * hole, 1e-3 * hole);
  const double tube = M_PI * (0.014 * 0.014 - 0.010 * 0.010);
  const double path = 0.035 + 0.020 + 0.5 * M_PI * 0.040;
  EXPECT_NEAR(volume(testing_parts::PipeElbow()), tube * path, 0.03 * tube * path);
  EXPECT_GT(volume(testing_parts::BracketWithHoles()), 0.0);
}

TEST(PartDetector, FindsBracketsWithHolesAndPipeElbowsInABin) {
  // The three kinds of part: the bracket with holes and the pipe elbow here (the shaft below), each in a
  // bin with the bin ROI a cell gives: most visible instances found, none wrong.
  for (const TriangleMesh& mesh : {testing_parts::BracketWithHoles(), testing_parts::PipeElbow()}) {
    const auto model = BuildModel(mesh);
    const BinCase bin = MakeBin(mesh, 61, 8);
    DetectionParams params;
    params.max_instances = 8;
    params.time_budget_s = 30.0;
    params.roi_S = testing_parts::BinInteriorRoi_S(bin.scene.X_WS, bin.scene.X_WB, {0.40, 0.30, 0.20}, 0.005, -0.005);
    auto result = DetectParts(*model, bin.cloud_S, params);
    ASSERT_TRUE(result.ok()) << result.status();
    int visible = 0, found = 0;
    std::vector<uint8_t> matched(bin.scene.instances.size(), 0);
    for (const Detection& d : result->detections) {
      const auto [i, adds] = BestMatch(*model, d.X_SO, bin.scene.instances);
      EXPECT_LT(adds, 0.1 * model->diameter_m()) << "wrong detection, inliers " << d.inlier_fraction;
      if (adds < 0.1 * model->diameter_m()) matched[i] = 1;
    }
    for (size_t i = 0; i < matched.size(); ++i) {
      if (bin.scene.instances[i].visible_fraction >= 0.6) ++visible, found += matched[i];
    }
    ASSERT_GT(visible, 3);
    EXPECT_GE(found, 0.75 * visible) << found << " of " << visible << " (diameter " << model->diameter_m() << " m)";
  }
}

TEST(PartDetector, ShortBudgetEndsTheCallAfterAtMostOneStage) {
  const TriangleMesh mesh = testing_parts::Elbow();
  const auto model = BuildModel(mesh);
  const BinCase bin = MakeBin(mesh, 71, 12);
  DetectionParams params;
  params.max_instances = 30;  // more than there are: without a budget the search runs to its reference limit
  params.time_budget_s = 0.010;
  auto result = DetectParts(*model, bin.cloud_S, params);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(result->budget_exhausted);
  // A contract, not a speed measurement: the uncut search takes seconds; the cut one ends after the stage that
  // was running at 10 ms (scene preparation of 640 x 480 points takes about 10 ms).
  EXPECT_LT(result->total_s, 0.5);
}

TEST(PartDetector, TenMillionPointCloudIsProcessedInBoundedTimeAndMemory) {
  // A bin rendered by a 3650 x 2740 sensor (10.0 million pixels, a high-resolution structured-light scanner),
  // passed as an unorganized cloud.
  const TriangleMesh mesh = testing_parts::Elbow();
  const auto model = BuildModel(mesh);
  SyntheticBinParams p;
  p.seed = 81;
  p.num_instances = 6;
  p.camera.width_px = 3650;
  p.camera.height_px = 2740;
  p.camera.fx_px = p.camera.fy_px = 525.0 * 3650.0 / 640.0;
  p.camera.cx_px = 0.5 * (3650 - 1);
  p.camera.cy_px = 0.5 * (2740 - 1);
  auto scene = MakeSyntheticBinScene(mesh, p);
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto cloud = SyntheticSceneCloud_S(*scene);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  PointCloud big = std::move(*cloud);
  big.width = big.height = 0;
  DetectionParams params;
  params.time_budget_s = 60.0;
  // The bin ROI a cell gives: without it, a dense scan of the walls' tops (nearest to the sensor) takes the
  // first references.
  params.roi_S = testing_parts::BinInteriorRoi_S(scene->X_WS, scene->X_WB, {0.40, 0.30, 0.20}, 0.005, -0.005);
  auto result = DetectParts(*model, big, params);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->input_points, 3650 * 2740);
  EXPECT_LT(result->prepared_points, 100'000);  // voxel subsampling bounds the work after preparation
  EXPECT_FALSE(result->detections.empty());
  for (const Detection& d : result->detections) {
    EXPECT_LT(BestMatch(*model, d.X_SO, scene->instances).second, 0.1 * model->diameter_m());
  }
  std::printf("[ figures ] 10M points: prepare %.2f s, range image %.2f s, total %.2f s, %zu found (%lld prepared "
              "points, %d references voted, %d clusters tested)\n",
              result->prepare_s, result->range_image_s, result->total_s, result->detections.size(),
              static_cast<long long>(result->prepared_points), result->references_voted, result->clusters_tested);
  // Beyond the configured limit: refused before any work.
  params.max_input_points = 1'000'000;
  EXPECT_EQ(DetectParts(*model, big, params).status().code(), absl::StatusCode::kResourceExhausted);
}

TEST(PartDetector, SymmetricShaftGivesOneAnswerPerInstance) {
  const TriangleMesh mesh = testing_parts::Shaft();
  const auto model = BuildModel(mesh, testing_parts::ShaftSymmetry());
  const BinCase bin = MakeBin(mesh, 21, 5);
  DetectionParams params;
  params.max_instances = 5;
  params.time_budget_s = 10.0;
  auto result = DetectParts(*model, bin.cloud_S, params);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_GE(result->detections.size(), 2u);
  std::vector<int> hits(bin.scene.instances.size(), 0);
  int correct = 0;
  for (const Detection& d : result->detections) {
    const auto [i, adds] = BestMatch(*model, d.X_SO, bin.scene.instances);
    if (adds < 0.1 * model->diameter_m()) ++correct, ++hits[i];
  }
  for (size_t i = 0; i < hits.size(); ++i) EXPECT_LE(hits[i], 1) << "instance " << i << " reported twice";
  EXPECT_GE(correct, static_cast<int>(result->detections.size()) - 1);
}

TEST(PartDetector, EmptyBinGivesNoDetectionByTheStatisticalTest) {
  // A curved part and no ROI: every candidate on the floor and walls must fail the acceptance test itself.
  const TriangleMesh mesh = testing_parts::Shaft();
  const auto model = BuildModel(mesh, testing_parts::ShaftSymmetry());
  const BinCase bin = MakeBin(mesh, 31, 0);
  DetectionParams params;
  params.time_budget_s = 10.0;
  params.max_references = 120;  // the top of the (empty) pile: where a false positive would come first
  auto result = DetectParts(*model, bin.cloud_S, params);
  ASSERT_TRUE(result.ok()) << result.status();
  for (const Detection& d : result->detections) {
    ADD_FAILURE() << "false positive at " << d.X_SO.translation().transpose() << " inliers " << d.inlier_fraction
                  << " visible " << d.visible_fraction << " explained " << d.explained_points << " p " << d.p_value;
  }
  EXPECT_GT(result->clusters_tested, 0);  // candidates were tested and rejected: not an idle search
  EXPECT_EQ(result->rejected_by_test, result->clusters_tested);
}

TEST(PartDetector, EmptyBinGivesNoDetectionForFlatFacedPartInsideBinRoi) {
  // The elbow's faces match the flat floor perfectly when "sunk" into it: the bin ROI (floor included) rejects that.
  const TriangleMesh mesh = testing_parts::Elbow();
  const auto model = BuildModel(mesh);
  const BinCase bin = MakeBin(mesh, 31, 0);
  DetectionParams params;
  params.time_budget_s = 10.0;
  params.max_references = 120;  // the top of the (empty) pile: where a false positive would come first
  params.roi_S = testing_parts::BinInteriorRoi_S(bin.scene.X_WS, bin.scene.X_WB, {0.40, 0.30, 0.20}, 0.005, -0.005);
  auto result = DetectParts(*model, bin.cloud_S, params);
  ASSERT_TRUE(result.ok()) << result.status();
  for (const Detection& d : result->detections) {
    ADD_FAILURE() << "false positive at " << d.X_SO.translation().transpose() << " inliers " << d.inlier_fraction
                  << " visible " << d.visible_fraction << " explained " << d.explained_points << " p " << d.p_value;
  }
  EXPECT_GT(result->references_voted, 0);
  EXPECT_GT(result->rejected_by_roi, 0);  // the sunk hypotheses were there, and the bin ROI rejected them
}

TEST(PartDetector, SameRequestTwiceGivesBitIdenticalPoses) {
  const TriangleMesh mesh = testing_parts::Bracket();
  const auto model = BuildModel(mesh);
  const BinCase bin = MakeBin(mesh, 41, 6);
  // Determinism holds when the search is not cut by its wall-clock budget: give it all the time it needs, so the
  // result does not depend on how loaded the machine is.
  DetectionParams params;
  params.time_budget_s = 120.0;
  auto a = DetectParts(*model, bin.cloud_S, params);
  auto b = DetectParts(*model, bin.cloud_S, params);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_FALSE(a->detections.empty());
  ASSERT_EQ(a->detections.size(), b->detections.size());
  for (size_t i = 0; i < a->detections.size(); ++i) {
    EXPECT_TRUE(a->detections[i].X_SO.matrix() == b->detections[i].X_SO.matrix());
  }
}

TEST(PartDetector, RejectsEmptyNanAndWrongUnitClouds) {
  const auto model = BuildModel(testing_parts::Elbow());
  EXPECT_EQ(DetectParts(*model, PointCloud{}).status().code(), absl::StatusCode::kInvalidArgument);
  PointCloud nan_cloud;
  nan_cloud.points.assign(100, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_EQ(DetectParts(*model, nan_cloud).status().code(), absl::StatusCode::kInvalidArgument);
  // A bin scanned in millimetres but passed as metres.
  const BinCase bin = MakeBin(testing_parts::Elbow(), 51, 2);
  PointCloud mm = bin.cloud_S;
  for (auto& p : mm.points) p *= 1000.0f;
  auto wrong = DetectParts(*model, mm);
  EXPECT_EQ(wrong.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(wrong.status().message()).find("millimetres"), std::string::npos) << wrong.status();
  DetectionParams bad;
  bad.significance = 0.0;
  EXPECT_EQ(DetectParts(*model, bin.cloud_S, bad).status().code(), absl::StatusCode::kInvalidArgument);
  DetectionParams bad_plane;
  Eigen::Hyperplane<double, 3> plane;
  plane.coeffs() << 0.0, 0.0, 2.0, -1.0;  // normal not unit
  bad_plane.bin_planes_S.push_back(plane);
  EXPECT_EQ(DetectParts(*model, bin.cloud_S, bad_plane).status().code(), absl::StatusCode::kInvalidArgument);
  bad_plane.bin_planes_S.back().coeffs() << 0.0, 0.0, 1.0, std::nan("");
  EXPECT_EQ(DetectParts(*model, bin.cloud_S, bad_plane).status().code(), absl::StatusCode::kInvalidArgument);
}

// One elbow in a bin, its range image and true pose.
class PoseVerification : public ::testing::Test {
 protected:
  void SetUp() override {
    model = BuildModel(testing_parts::Elbow());
    bin = MakeBin(testing_parts::Elbow(), 61, 1);
    ASSERT_EQ(bin.scene.instances.size(), 1u);
    auto r = SceneRangeImage::Build(bin.cloud_S);
    ASSERT_TRUE(r.ok()) << r.status();
    range = std::move(*r);
    X_SO = bin.scene.instances[0].X_SO;
  }
  std::shared_ptr<const PartModel> model;
  BinCase bin;
  std::optional<SceneRangeImage> range;
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
};

TEST_F(PoseVerification, AcceptsTruePoseAndRejectsPoseFloatingInFreeSpace) {
  const VerificationResult good = VerifyPose(*model, X_SO, *range);
  EXPECT_TRUE(good.accepted) << good.p_value;
  EXPECT_GT(good.inlier_fraction, 0.9);
  EXPECT_LT(good.p_value, 1e-10);
  // Lifted halfway toward the sensor: the sensor saw the floor through it.
  Eigen::Isometry3d X_SO_lifted = X_SO;
  X_SO_lifted.translation() *= 0.8;
  const VerificationResult lifted = VerifyPose(*model, X_SO_lifted, *range);
  EXPECT_FALSE(lifted.accepted);
  EXPECT_GT(lifted.contradicted, lifted.explained);
}

TEST_F(PoseVerification, QuickInlierFractionTellsTheTruePoseFromOnesInFreeSpace) {
  const float tol = static_cast<float>(0.05 * model->diameter_m());
  // Points at the silhouette looked up at their own pixel may see the floor behind: not quite 1.
  const double truth = QuickInlierFraction(*model, X_SO, *range, tol, 1);
  EXPECT_GT(truth, 0.85);
  EXPECT_NEAR(QuickInlierFraction(*model, X_SO, *range, tol, 10), truth, 0.05);  // a tenth of the points
  Eigen::Isometry3d lifted = X_SO;
  lifted.translation() *= 0.8;  // the floor is seen through it
  EXPECT_LT(QuickInlierFraction(*model, lifted, *range, tol, 1), 0.1);
  // Turned half a turn about the line of sight through its centre: partly on the part, partly over the floor.
  const Eigen::Vector3d c = X_SO * model->centre_O().cast<double>();
  const Eigen::Isometry3d turned =
      Eigen::Translation3d(c) * Eigen::AngleAxisd(M_PI, c.normalized()) * Eigen::Translation3d(-c) * X_SO;
  EXPECT_LT(QuickInlierFraction(*model, turned, *range, tol, 1), truth - 0.2);
  // No scene data at all: no evidence.
  Eigen::Isometry3d away = X_SO;
  away.translation().x() += 10.0;
  EXPECT_EQ(QuickInlierFraction(*model, away, *range, tol, 1), 0.0);
}

// Both of opencv-doc's real scans (a scanned model whose coordinates lie ~0.65 m from its own origin; clutter;
// 64-89 % of the sensor-facing surface in view). rs22 was missed before poses were compared at the part's centre.
class OpencvRealScan : public ::testing::TestWithParam<const char*> {};

TEST_P(OpencvRealScan, FindsParasaurolophus) {
  std::ifstream f(std::string(kOpencvData) + "parasaurolophus_6700.ply", std::ios::binary);
  if (!f) GTEST_SKIP() << "opencv-doc is not installed";
  std::stringstream ss;
  ss << f.rdbuf();
  auto mesh = ImportMesh(ss.str(), MeshFileFormat::kPly, 1e-3);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  auto scene = LoadCloudFile(std::string(kOpencvData) + GetParam(), 1e-3);
  ASSERT_TRUE(scene.ok()) << scene.status();
  const auto model = BuildModel(*mesh);
  DetectionParams params;
  params.max_instances = 1;
  params.time_budget_s = 10.0;
  auto result = DetectParts(*model, scene->cloud, params);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->detections.size(), 1u);
  const Detection& d = result->detections[0];
  EXPECT_GT(d.inlier_fraction, 0.9);
  EXPECT_GT(d.visible_fraction, 0.55);
  EXPECT_LT(d.p_value, 1e-12);
  EXPECT_LT(d.icp_rms_m, 0.002);
  // The same model, shifted by a fifth of its diameter, must fail the test on the same scan.
  auto range = SceneRangeImage::Build(scene->cloud);
  ASSERT_TRUE(range.ok());
  Eigen::Isometry3d X_shifted = d.X_SO;
  X_shifted.translation().x() += 0.2 * model->diameter_m();
  EXPECT_FALSE(VerifyPose(*model, X_shifted, *range).accepted);
}

INSTANTIATE_TEST_SUITE_P(PartDetector, OpencvRealScan, ::testing::Values("rs1_normals.ply", "rs22_proc2.ply"),
                         [](const auto& info) { const std::string file = info.param;
                           return file.substr(0, file.find('.')); });

}  // namespace
}  // namespace binpick
