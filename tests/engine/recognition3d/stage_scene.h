#pragma once
// A synthetic bin of elbows prepared the way DetectParts prepares it, for the tests of the detector's stages
// (tests/engine/recognition3d/*): the part model, the rendered scene and its cloud in S, the range image of the
// whole cloud, detection params with the bin's ROI and planes, and the search's points (PrepareSearchScene); a
// fixture with one elbow, and the chain of stages a cluster goes through. Header-only; each call renders and builds
// anew (deterministic for a seed).

#include <memory>
#include <optional>

#include <gtest/gtest.h>

#include "engine/recognition3d/cluster_evaluation.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/recognition3d/search_scene.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick::testing_parts {

struct StageScene {
  std::shared_ptr<const PartModel> model;
  SyntheticBinScene bin;
  PointCloud cloud_S;                  // the whole rendered cloud (S)
  std::optional<SceneRangeImage> range;
  DetectionParams params;              // roi_S and bin_planes_S of the bin
  PointCloud scene_S;                  // the search's points
  int64_t bin_points = 0;
};

// `instances` of mesh_O (its model built with model_params) dropped into the default bin with `seed`.
inline StageScene MakeStageSceneOf(const TriangleMesh& mesh_O, const PartModelParams& model_params, int instances,
                                   uint32_t seed) {
  StageScene s;
  auto model = PartModel::Build(mesh_O, model_params);
  EXPECT_TRUE(model.ok()) << model.status();
  s.model = *model;
  SyntheticBinParams bp;
  bp.seed = seed;
  bp.num_instances = instances;
  auto bin = MakeSyntheticBinScene(mesh_O, bp);
  EXPECT_TRUE(bin.ok()) << bin.status();
  s.bin = std::move(*bin);
  auto cloud = SyntheticSceneCloud_S(s.bin);
  EXPECT_TRUE(cloud.ok()) << cloud.status();
  s.cloud_S = std::move(*cloud);
  auto range = SceneRangeImage::Build(s.cloud_S);
  EXPECT_TRUE(range.ok()) << range.status();
  s.range = std::move(*range);
  s.params.roi_S = BinInteriorRoi_S(s.bin.X_WS, s.bin.X_WB, bp.bin_inner_size_m, 0.005, -0.005);
  s.params.bin_planes_S = BinPlanes_S(s.bin.X_WS.inverse() * s.bin.X_WB, bp.bin_inner_size_m);
  auto scene = PrepareSearchScene(*s.model, s.cloud_S, s.params, &s.bin_points);
  EXPECT_TRUE(scene.ok()) << scene.status();
  s.scene_S = std::move(*scene);
  return s;
}

// `instances` elbows dropped into the default bin with `seed`.
inline StageScene MakeStageScene(int instances, uint32_t seed) { return MakeStageSceneOf(Elbow(), {}, instances, seed); }

// The elbow's part model, for the stage tests that need no scene.
class ElbowModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto built = PartModel::Build(Elbow());
    ASSERT_TRUE(built.ok()) << built.status();
    model = *built;
  }
  std::shared_ptr<const PartModel> model;
};

// One elbow in a bin (seed 61) and its true pose X_SO, with a result for the stages' counts.
class OneElbowTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene = MakeStageScene(1, 61);
    ASSERT_EQ(scene.bin.instances.size(), 1u);
    X_SO = scene.bin.instances[0].X_SO;
  }
  StageScene scene;
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  DetectionResult result;
};

// The stages a cluster goes through in the search, over `scene` (which must outlive them), as BestFirstSearch
// wires them: containment, refinement, acceptance, claims, tried poses and the evaluation that runs them.
struct EvaluationStages {
  explicit EvaluationStages(const StageScene& scene)
      : roi(*scene.model, scene.params.roi_S, scene.params.roi_containment_rel),
        refinement(*scene.model, scene.scene_S, scene.params.icp, roi),
        acceptance(*scene.model, *scene.range, scene.params),
        claims(*scene.model, *scene.range, scene.scene_S, scene.params),
        tried(SameInstancePose(*scene.model, scene.params.clustering)),
        evaluation(refinement, acceptance, claims, &tried) {}
  RoiContainment roi;
  PoseRefinement refinement;
  PoseAcceptance acceptance;
  InstanceClaims claims;
  TriedPoses tried;
  ClusterEvaluation evaluation;
};

// A pose cluster at X_SO with `votes`, three members from three references.
inline PoseCluster ClusterAt(const Eigen::Isometry3d& X_SO, double votes) {
  PoseCluster c;
  c.X_SO = X_SO;
  c.votes = votes;
  c.members = c.distinct_references = 3;
  return c;
}

}  // namespace binpick::testing_parts
