#include "engine/recognition3d/search_scene.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

TEST(PrepareSearchScene, LeavesOutTheBinsSurfacesAndKeepsTheBox) {
  const testing_parts::StageScene scene = testing_parts::MakeStageScene(3, 11);
  const DetectionParams& params = scene.params;
  const double clearance = params.bin_plane_clearance_rel * scene.model->diameter_m();
  ASSERT_GT(scene.scene_S.size(), 100u);
  EXPECT_GT(scene.bin_points, 1000);  // the floor
  EXPECT_EQ(scene.scene_S.normals.size(), scene.scene_S.size());
  for (size_t i = 0; i < scene.scene_S.size(); ++i) {
    const Eigen::Vector3d p_S = scene.scene_S.points[i].cast<double>();
    EXPECT_TRUE(params.roi_S->contains(p_S));
    for (const auto& plane : params.bin_planes_S) EXPECT_GT(plane.signedDistance(p_S), clearance - 1e-6);
    EXPECT_NEAR(scene.scene_S.normals[i].norm(), 1.0f, 1e-4f);
    EXPECT_LE(scene.scene_S.normals[i].dot(scene.scene_S.points[i]), 0.0f);  // toward the sensor at the origin
  }
  // Without bin planes the floor inside the box stays in.
  DetectionParams no_planes = params;
  no_planes.bin_planes_S.clear();
  int64_t bin_points = -1;
  absl::StatusOr<PointCloud> with_floor = PrepareSearchScene(*scene.model, scene.cloud_S, no_planes, &bin_points);
  ASSERT_TRUE(with_floor.ok()) << with_floor.status();
  EXPECT_EQ(bin_points, 0);
  EXPECT_EQ(static_cast<int64_t>(with_floor->size()), static_cast<int64_t>(scene.scene_S.size()) + scene.bin_points);
}

TEST(PrepareSearchScene, SubsamplesAtTheModelsStepUnlessTold) {
  const testing_parts::StageScene scene = testing_parts::MakeStageScene(3, 11);
  DetectionParams coarse = scene.params;
  coarse.sampling_step_rel = 2.0 * scene.model->sampling_step_m() / scene.model->diameter_m();
  int64_t bin_points = 0;
  absl::StatusOr<PointCloud> fewer = PrepareSearchScene(*scene.model, scene.cloud_S, coarse, &bin_points);
  ASSERT_TRUE(fewer.ok()) << fewer.status();
  EXPECT_LT(fewer->size(), 0.5 * scene.scene_S.size());
}

}  // namespace
}  // namespace binpick
