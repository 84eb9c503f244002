#include "engine/recognition3d/cluster_evaluation.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

// The stages ClusterEvaluation runs, over one elbow in a bin.
class ClusterEvaluationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene = testing_parts::MakeStageScene(1, 61);
    ASSERT_EQ(scene.bin.instances.size(), 1u);
    const PartModel& model = *scene.model;
    X_SO = scene.bin.instances[0].X_SO;
    roi.emplace(model, scene.params.roi_S, scene.params.roi_containment_rel);
    refinement.emplace(model, scene.scene_S, scene.params.icp, *roi);
    acceptance.emplace(model, *scene.range, scene.params);
    claims.emplace(model, *scene.range, scene.scene_S, scene.params);
    tried.emplace(SameInstancePose(model, scene.params.clustering));
    evaluation.emplace(*refinement, *acceptance, *claims, &*tried);
  }
  PoseCluster ClusterAt(const Eigen::Isometry3d& X, double votes) const {
    PoseCluster c;
    c.X_SO = X;
    c.votes = votes;
    c.members = c.distinct_references = 3;
    return c;
  }
  testing_parts::StageScene scene;
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  std::optional<RoiContainment> roi;
  std::optional<PoseRefinement> refinement;
  std::optional<PoseAcceptance> acceptance;
  std::optional<InstanceClaims> claims;
  std::optional<TriedPoses> tried;
  std::optional<ClusterEvaluation> evaluation;
  DetectionResult result;
};

TEST_F(ClusterEvaluationTest, ClusterNearAnInstanceBecomesACandidateAndCountsAsTried) {
  const PoseCluster cluster = ClusterAt(Eigen::Translation3d(0.003, 0.0, 0.0) * X_SO, 100.0);
  EXPECT_FALSE(tried->Covers(cluster));
  const std::optional<InstanceCandidate> c = evaluation->Evaluate(cluster, &result);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(result.clusters_tested, 1);
  EXPECT_LT(testing_parts::AddS(*scene.model, c->icp.X_SO, X_SO), 0.02 * scene.model->diameter_m());
  EXPECT_TRUE(c->cluster_X_SO.matrix() == cluster.X_SO.matrix());
  EXPECT_EQ(c->votes, 100.0);
  EXPECT_EQ(c->score, acceptance->Score(c->verification));
  EXPECT_TRUE(c->replaces.empty());
  EXPECT_TRUE(tried->Covers(cluster));
}

TEST_F(ClusterEvaluationTest, ClusterOnAnAcceptedInstanceIsADuplicateAndItsPoseSettled) {
  std::optional<InstanceCandidate> first = evaluation->Evaluate(ClusterAt(X_SO, 100.0), &result);
  ASSERT_TRUE(first.has_value());
  const Eigen::Isometry3d X_SO_refined = first->icp.X_SO;
  claims->Accept(std::move(*first), 0.1);
  const PoseCluster again = ClusterAt(Eigen::Translation3d(0.0, 0.003, 0.0) * X_SO, 1000.0);
  EXPECT_FALSE(evaluation->Evaluate(again, &result).has_value());
  EXPECT_EQ(result.rejected_by_overlap, 1);
  EXPECT_EQ(result.clusters_tested, 2);
  EXPECT_TRUE(tried->Covers(ClusterAt(X_SO_refined, 1e12)));  // settled: whatever the votes
}

TEST_F(ClusterEvaluationTest, FloatingClusterIsRejected) {
  Eigen::Isometry3d lifted = X_SO;
  lifted.translation() *= 0.8;
  EXPECT_FALSE(evaluation->Evaluate(ClusterAt(lifted, 100.0), &result).has_value());
  EXPECT_EQ(result.rejected_by_test, 1);
  EXPECT_EQ(result.rejected_by_overlap, 0);
}

}  // namespace
}  // namespace binpick
