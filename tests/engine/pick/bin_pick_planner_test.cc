// The 3D pick's policy (engine/pick/bin_pick_planner.h) on synthetic bins of the demo part: answers in W through
// the cell's calibration or in S without a cell, NO_PARTS for an empty bin, NOT_PICKABLE + UNRECOGNIZED_SURFACE for
// a bin holding something that is not the part, NO_GRIPPER, the widening from 4 to 12 parts, the detection budget.
#include "engine/pick/bin_pick_planner.h"

#include <algorithm>
#include <limits>

#include <gtest/gtest.h>

#include "engine/pick/bin_emptiness.h"
#include "engine/pick/independent_detections.h"
#include "engine/pick/plan_picks.h"
#include "engine/sim/bin_depth_render.h"
#include "tests/engine/pick/pick_test_scenes.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

using pick_test::BinCellOf;
using pick_test::BinRequest;
using pick_test::DemoBinOf8;

bool HasStage(const PickStageClock& clock, const std::string& stage) {
  return std::any_of(clock.timings().begin(), clock.timings().end(),
                     [&](const PickStageTiming& t) { return t.stage == stage; });
}

int CountReason(const PickResult& result, PickRejectionReason reason) {
  return static_cast<int>(std::count_if(result.rejections.begin(), result.rejections.end(),
                                        [&](const PickRejection& r) { return r.reason == reason; }));
}

// Distance (metres) from the centre of the part at X_AO to the nearest ground-truth part's centre (A = W, or S).
double NearestTruthM(const SyntheticBinScene& scene, const Eigen::Isometry3d& X_AO, bool in_S) {
  const Eigen::Vector3d c_O = pick_test::Demo().mesh_O.Bounds().center();
  double best = std::numeric_limits<double>::infinity();
  for (const SyntheticInstance& truth : scene.instances) {
    best = std::min(best, (X_AO * c_O - (in_S ? truth.X_SO : truth.X_WO) * c_O).norm());
  }
  return best;
}

// The demo bin in its cell, with or without the demo gripper.
absl::StatusOr<PickResult> PlanDemoBin(bool with_gripper, PickStageClock* clock) {
  return PlanPicks(BinRequest(DemoBinOf8().cloud_S, BinCellOf(DemoBinOf8().scene), with_gripper), clock);
}

TEST(BinPickPlanner, FindsFourPartsOfTheDemoBinInWorldWithIndependentGrasps) {
  const pick_test::DemoBin& bin = DemoBinOf8();
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> result = PlanDemoBin(true, &clock);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->status, PickStatus::kGraspsFound);
  EXPECT_EQ(result->frame, PickFrame::kWorld);
  ASSERT_EQ(result->detections.size(), static_cast<size_t>(kDefaultBinDetections));
  for (const PickDetection& d : result->detections) {
    EXPECT_LT(NearestTruthM(bin.scene, d.X_WO, false), 0.005);
  }
  ASSERT_FALSE(result->grasps.empty());
  std::vector<InstancePose> instances;
  for (const PickDetection& d : result->detections) instances.push_back({d.X_WO, d.inlier_fraction});
  for (const PickGrasp& g : result->grasps) {
    EXPECT_EQ(g.independent_of_detections,
              IndependentDetectionsInBin(instances, g.detection_id, pick_test::Demo().mesh_O.Bounds().center(),
                                         pick_test::Demo().model->diameter_m()));
  }
  EXPECT_TRUE(result->unexplained_points.has_value());
  EXPECT_FALSE(HasStage(clock, "widen"));
  EXPECT_TRUE(HasStage(clock, "total"));
}

// Without a cell nothing tells the bin from the parts, so the bin's own pixels are left out of this cloud.
TEST(BinPickPlanner, AnswersInTheSensorFrameWithoutACell) {
  const pick_test::DemoBin& bin = DemoBinOf8();
  PointCloud parts_only_S = bin.cloud_S;
  for (int v = 0; v < bin.scene.instance_id.rows; ++v) {
    for (int u = 0; u < bin.scene.instance_id.cols; ++u) {
      if (bin.scene.instance_id.at<int32_t>(v, u) < 0) {
        parts_only_S.points[v * bin.scene.instance_id.cols + u] = Eigen::Vector3f::Constant(NAN);
      }
    }
  }
  PickRequest request = BinRequest(parts_only_S, std::nullopt, true);
  request.options.max_detections = 1;
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->frame, PickFrame::kSensor);
  ASSERT_EQ(result->detections.size(), 1u);
  EXPECT_LT(NearestTruthM(bin.scene, result->detections[0].X_WO, true), 0.005);  // X_WO is X_SO here
  EXPECT_GT(NearestTruthM(bin.scene, result->detections[0].X_WO, false), 0.5);   // not in W (sensor 1 m up)
}

TEST(BinPickPlanner, EmptyBinIsNoParts) {
  const SyntheticBinScene scene = pick_test::MakeBin(0, 14);
  absl::StatusOr<PointCloud> cloud_S = SyntheticSceneCloud_S(scene);
  ASSERT_TRUE(cloud_S.ok());
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> result = PlanPicks(BinRequest(*cloud_S, BinCellOf(scene), true), &clock);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->status, PickStatus::kNoParts);
  EXPECT_TRUE(result->detections.empty());
  EXPECT_TRUE(result->rejections.empty());
}

// Cylinders (a foreign object for the L joint) in the bin: nothing recognized, but the bin is not empty.
TEST(BinPickPlanner, ForeignObjectsInTheBinAreUnrecognizedSurfaceNotNoParts) {
  const TriangleMesh cylinder_O = testing_parts::Cylinder(0.03, 0.0, 0.05);
  const SyntheticBinScene scene = pick_test::MakeBin(3, 5, &cylinder_O);
  absl::StatusOr<PointCloud> cloud_S = SyntheticSceneCloud_S(scene);
  ASSERT_TRUE(cloud_S.ok());
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> in_cell = PlanPicks(BinRequest(*cloud_S, BinCellOf(scene), true), &clock);
  ASSERT_TRUE(in_cell.ok()) << in_cell.status();
  ASSERT_TRUE(in_cell->detections.empty()) << "a cylinder taken for the L joint";
  EXPECT_EQ(in_cell->status, PickStatus::kNotPickable);
  EXPECT_EQ(CountReason(*in_cell, PickRejectionReason::kUnrecognizedSurface), 1);
  EXPECT_GE(*in_cell->unexplained_points, MinUnrecognizedPoints(*pick_test::Demo().model));
}

// No gripper: nothing can be collision-checked, so the first four parts are not pickable and the pick looks at up
// to twelve before it says so. A request that names the number gets that number.
TEST(BinPickPlanner, WidensToTwelvePartsWhenTheFirstFourAreNotPickable) {
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> widened = PlanDemoBin(false, &clock);
  ASSERT_TRUE(widened.ok()) << widened.status();
  EXPECT_EQ(widened->status, PickStatus::kNotPickable);
  EXPECT_EQ(CountReason(*widened, PickRejectionReason::kNoGripper), 1);
  EXPECT_TRUE(HasStage(clock, "widen"));
  EXPECT_GT(widened->detections.size(), static_cast<size_t>(kDefaultBinDetections));
  EXPECT_LE(widened->detections.size(), static_cast<size_t>(kWidenedBinDetections));

  PickRequest named = BinRequest(DemoBinOf8().cloud_S, BinCellOf(DemoBinOf8().scene), false);
  named.options.max_detections = kDefaultBinDetections;
  PickStageClock clock_named = pick_test::MinuteClock();
  absl::StatusOr<PickResult> as_asked = PlanPicks(named, &clock_named);
  ASSERT_TRUE(as_asked.ok()) << as_asked.status();
  EXPECT_EQ(as_asked->detections.size(), static_cast<size_t>(kDefaultBinDetections));
  EXPECT_FALSE(HasStage(clock_named, "widen"));
}

// The seconds of every "detect" stage on the clock (one per look).
std::vector<double> DetectSeconds(const PickStageClock& clock) {
  std::vector<double> seconds;
  for (const PickStageTiming& t : clock.timings()) {
    if (t.stage == "detect") seconds.push_back(t.seconds);
  }
  return seconds;
}

// The two looks of a widened pick share one detection budget: the second gets what the first left. With a budget
// of its own each (before), a pick that widened took the first look's time more than the budget (issue 16: a
// 300k-point scan answered NOT_PICKABLE after 3.8 s). The scene: a laser scanner's unorganized cloud of 20 parts,
// no gripper (so the first four are not pickable and the pick widens). A look ends after the stage that overran
// its budget, hence the slack.
TEST(BinPickPlanner, AWidenedPickSpendsOneDetectionBudgetNotTwo) {
  constexpr double kBudgetS = 0.6, kSlackS = 0.15;
  SyntheticBinParams params;
  params.num_instances = 20;
  params.seed = 2001;
  params.X_WS = DefaultBinSensorPose(params.X_WB, 0.58);
  absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(pick_test::Demo().mesh_O, params);
  ASSERT_TRUE(scene.ok()) << scene.status();
  absl::StatusOr<PointCloud> organized_S = SyntheticSceneCloud_S(*scene);
  ASSERT_TRUE(organized_S.ok()) << organized_S.status();
  PointCloud scan_S;
  for (const Eigen::Vector3f& p : organized_S->points) {
    if (p.allFinite()) scan_S.points.push_back(p);
  }
  PickRequest request = BinRequest(scan_S, BinCellOf(*scene), false);
  request.options.detection_budget_s = kBudgetS;
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
  ASSERT_TRUE(result.ok()) << result.status();
  const std::vector<double> looks = DetectSeconds(clock);
  ASSERT_FALSE(looks.empty());
  double spent = 0.0;
  for (const double s : looks) spent += s;
  std::printf("[ figures ] %zu look(s), detect %.3f s of a %.1f s budget (first %.3f s)\n", looks.size(), spent,
              kBudgetS, looks[0]);
  EXPECT_LE(spent, kBudgetS + kSlackS) << looks.size() << " looks";
  if (HasStage(clock, "widen") && looks[0] < 0.5 * kBudgetS) EXPECT_EQ(looks.size(), 2u);
}

TEST(BinPickPlanner, WidensOnlyWhenTheNumberIsOpenAndFourPartsSeenNonePickable) {
  PickResult four_unpickable;
  four_unpickable.status = PickStatus::kNotPickable;
  four_unpickable.detections.resize(kDefaultBinDetections);
  EXPECT_TRUE(ShouldWidenBinSearch(PickOptions{}, four_unpickable));
  PickOptions named;
  named.max_detections = 4;
  EXPECT_FALSE(ShouldWidenBinSearch(named, four_unpickable));
  PickResult three = four_unpickable;
  three.detections.resize(3);  // the bin holds no more: a wider look finds nothing new
  EXPECT_FALSE(ShouldWidenBinSearch(PickOptions{}, three));
  PickResult pickable = four_unpickable;
  pickable.status = PickStatus::kGraspsFound;
  EXPECT_FALSE(ShouldWidenBinSearch(PickOptions{}, pickable));
}

TEST(BinPickPlanner, DetectionBudgetIsEightyPercentOfTheTimeLeftWithinLimits) {
  EXPECT_DOUBLE_EQ(BinDetectionBudgetS(1.0), 0.8);
  EXPECT_DOUBLE_EQ(BinDetectionBudgetS(30.0), 2.0);
  EXPECT_DOUBLE_EQ(BinDetectionBudgetS(0.01), 0.05);
  EXPECT_DOUBLE_EQ(BinDetectionBudgetS(-1.0), 0.05);  // passed: the stage check reports it
}

TEST(BinPickPlanner, CloudInWorldNeedsACell) {
  const pick_test::DemoBin& bin = DemoBinOf8();
  PickRequest request = BinRequest(bin.cloud_S, std::nullopt, true);
  request.scene.cloud_in_world = true;
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(BinPickPlanner, PassedDeadlineStopsAfterDetectionWithDeadlineExceeded) {
  PickStageClock clock(std::chrono::system_clock::now() - std::chrono::seconds(1));
  absl::StatusOr<PickResult> result = PlanDemoBin(true, &clock);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_NE(result.status().message().find("'detect'"), std::string::npos) << result.status();
}

// A search its time budget cuts before it has found anything has not looked at the bin: NOT_PICKABLE with
// BUDGET_EXHAUSTED (a cell retries), never NO_PARTS (a cell would stop, the bin taken for empty). Without a cell
// nothing else (no unrecognized-surface check) kept the old answer from being NO_PARTS.
TEST(BinPickPlanner, SearchCutByItsBudgetIsNotPickableNeverNoParts) {
  const pick_test::DemoBin& bin = DemoBinOf8();
  for (const bool with_cell : {false, true}) {
    std::optional<PickCell> cell;
    if (with_cell) cell = BinCellOf(bin.scene);
    PickRequest request = BinRequest(bin.cloud_S, cell, true);
    request.options.detection_budget_s = 1e-6;  // spent before the scene is prepared
    PickStageClock clock = pick_test::MinuteClock();
    absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_TRUE(result->detections.empty()) << with_cell;
    EXPECT_TRUE(result->budget_exhausted) << with_cell;
    EXPECT_EQ(result->budget_exhausted_stage, "detect.range_image") << with_cell;
    EXPECT_EQ(result->status, PickStatus::kNotPickable) << with_cell;
    ASSERT_EQ(CountReason(*result, PickRejectionReason::kBudgetExhausted), 1) << with_cell;
    EXPECT_NE(result->rejections.back().message.find("retry"), std::string::npos) << result->rejections.back().message;
  }
  // With a budget it cannot spend the same pick is not cut and says so.
  PickRequest request = BinRequest(bin.cloud_S, BinCellOf(bin.scene), true);
  request.options.detection_budget_s = 20.0;
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> full = PlanPicks(request, &clock);
  ASSERT_TRUE(full.ok()) << full.status();
  EXPECT_FALSE(full->budget_exhausted);
  EXPECT_TRUE(full->budget_exhausted_stage.empty());
  EXPECT_EQ(full->status, PickStatus::kGraspsFound);
}

// The first thing a new user tries: `binpick pick --part P --cloud scan.ply`, no cell. Parts lying flat on the floor
// show one face each, which only the coplanar pairs can match, and those vote only with the floor left out of the
// search; without a cell nobody tells where the floor is. The pick finds it (RANSAC) and says it estimated it.
TEST(BinPickPlanner, FindsPartsLyingFlatOnTheFloorWithoutACell) {
  const TriangleMesh elbow_O = testing_parts::Elbow();
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(elbow_O, PartModelParams{});
  ASSERT_TRUE(model.ok()) << model.status();
  SyntheticBinParams params;
  params.seed = 21;
  params.num_instances = 10;
  params.settle_tilt_max_rad = 0.05;
  params.bin_inner_size_m = Eigen::Vector3d(0.60, 0.45, 0.25);
  absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(elbow_O, params);
  ASSERT_TRUE(scene.ok()) << scene.status();
  // The settled parts re-rendered on a bare floor, 1.2 x 0.9 m, no bin walls: a scan of parts on a table.
  TriangleMesh floor_W = testing_parts::BoxAt({1.2, 0.9, 0.01}, {0.0, 0.0, -0.005});  // in B
  floor_W.Transform(scene->X_WB);
  std::vector<Eigen::Isometry3d> X_WO;
  for (const SyntheticInstance& truth : scene->instances) X_WO.push_back(truth.X_WO);
  ASSERT_TRUE(RenderBinDepth(elbow_O, floor_W, X_WO, scene->camera, scene->X_WS, params,
                             5, &scene->depth_m, &scene->instance_id).ok());
  absl::StatusOr<PointCloud> cloud_S = SyntheticSceneCloud_S(*scene);
  ASSERT_TRUE(cloud_S.ok()) << cloud_S.status();
  PickRequest request = pick_test::ElbowRequest(*cloud_S, **model, elbow_O);
  request.options.max_detections = params.num_instances;
  request.options.detection_budget_s = 20.0;  // as the detector's tests: a loaded machine must not cut it
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->frame, PickFrame::kSensor);
  EXPECT_FALSE(result->budget_exhausted);
  EXPECT_EQ(result->estimated_support_planes, 1);
  EXPECT_TRUE(HasStage(clock, "detect.support_planes"));
  int visible = 0, found = 0, false_detections = 0;
  std::vector<uint8_t> matched(scene->instances.size(), 0);
  for (const PickDetection& d : result->detections) {
    int best = -1;
    double best_adds = 0.1 * (*model)->diameter_m();
    for (size_t i = 0; i < scene->instances.size(); ++i) {
      const double adds = testing_parts::AddS(**model, d.X_WO, scene->instances[i].X_SO);  // X_WO is X_SO here
      if (adds < best_adds) best = static_cast<int>(i), best_adds = adds;
    }
    if (best >= 0 && !matched[best]) {
      matched[best] = 1;
    } else {
      ++false_detections;  // no instance, or one already matched
    }
  }
  for (size_t i = 0; i < matched.size(); ++i) {
    if (scene->instances[i].visible_fraction >= 0.6) ++visible, found += matched[i];
  }
  ASSERT_GE(visible, 8);
  EXPECT_GE(found, visible - 1) << found << " of " << visible;
  EXPECT_EQ(false_detections, 0);
}

}  // namespace
}  // namespace binpick
