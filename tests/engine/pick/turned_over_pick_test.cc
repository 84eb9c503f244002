// The first look of a 3D pick (PlanPicks, max_detections 4, as binpick-eval-3d's top-4) never answers with a part
// turned over: the turn-over check of the detector (engine/recognition3d/turn_over_check.h) on a bin where the
// search accepted an L elbow turned 180 deg about its long arm, its short arm hidden (seed 3008 of the eval's
// random drops: 24 elbows in the 600 x 450 mm bin; neither a tuning seed, 1000-1004, nor a report seed, 2000+).
#include <limits>

#include <gtest/gtest.h>

#include "engine/pick/plan_picks.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/engine/pick/pick_test_scenes.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

// ADD (the elbow has no symmetry, so no minimum over symmetries): mean distance of the model's refine points.
double Add(const PartModel& model, const Eigen::Isometry3d& X_WO_a, const Eigen::Isometry3d& X_WO_b) {
  double sum = 0.0;
  for (const Eigen::Vector3f& p_O : model.refine_points_O()) {
    sum += (X_WO_a * p_O.cast<double>() - X_WO_b * p_O.cast<double>()).norm();
  }
  return sum / static_cast<double>(model.refine_points_O().size());
}

TEST(BinPickPlanner, FirstLookNeverAnswersWithAnElbowTurnedOver) {
  const TriangleMesh mesh_O = testing_parts::Elbow();
  PartModelParams model_params;
  model_params.find_turn_overs = true;
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(mesh_O, model_params);
  ASSERT_TRUE(model.ok()) << model.status();
  SyntheticBinParams bp;
  bp.seed = 3008;
  bp.num_instances = 24;
  bp.bin_inner_size_m = Eigen::Vector3d(0.60, 0.45, 0.25);
  absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(mesh_O, bp);
  ASSERT_TRUE(scene.ok()) << scene.status();
  absl::StatusOr<PointCloud> cloud_S = SyntheticSceneCloud_S(*scene);
  ASSERT_TRUE(cloud_S.ok()) << cloud_S.status();

  PickRequest request = pick_test::ElbowRequest(*cloud_S, **model, mesh_O);
  PickCell cell;
  cell.bin.emplace(scene->X_WB, bp.bin_inner_size_m, bp.bin_wall_thickness_m);
  cell.sensor_to_world = SensorToWorldMapping(scene->X_WS);
  request.cell = cell;
  request.options.max_detections = 4;
  request.options.detection_budget_s = 30.0;  // the search as it runs uncut, on a loaded machine too
  request.options.check_turn_overs = true;
  PickStageClock clock = pick_test::MinuteClock();
  absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_FALSE(result->budget_exhausted);
  ASSERT_EQ(result->detections.size(), 4u);
  for (size_t d = 0; d < result->detections.size(); ++d) {
    double nearest = std::numeric_limits<double>::infinity(), nearest_adds = nearest;
    for (const SyntheticInstance& truth : scene->instances) {
      nearest = std::min(nearest, Add(**model, result->detections[d].X_WO, truth.X_WO));
      nearest_adds = std::min(nearest_adds, testing_parts::AddS(**model, result->detections[d].X_WO, truth.X_WO));
    }
    EXPECT_LT(nearest, 0.1 * (*model)->diameter_m()) << "detection " << d << " (ADD-S " << nearest_adds * 1e3
                                                     << " mm: " << (nearest_adds < 0.01 ? "turned over" : "off") << ")";
  }
}

}  // namespace
}  // namespace binpick
