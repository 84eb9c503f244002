#include "engine/recognition3d/cluster_evaluation.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

using testing_parts::ClusterAt;

class ClusterEvaluationTest : public testing_parts::OneElbowTest {
 protected:
  void SetUp() override {
    OneElbowTest::SetUp();
    stages.emplace(scene);
  }
  std::optional<testing_parts::EvaluationStages> stages;
};

TEST_F(ClusterEvaluationTest, ClusterNearAnInstanceBecomesACandidateAndCountsAsTried) {
  const PoseCluster cluster = ClusterAt(Eigen::Translation3d(0.003, 0.0, 0.0) * X_SO, 100.0);
  EXPECT_FALSE(stages->tried.Covers(cluster));
  const std::optional<InstanceCandidate> c = stages->evaluation.Evaluate(cluster, &result);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(result.clusters_tested, 1);
  EXPECT_LT(testing_parts::AddS(*scene.model, c->icp.X_SO, X_SO), 0.02 * scene.model->diameter_m());
  EXPECT_TRUE(c->cluster_X_SO.matrix() == cluster.X_SO.matrix());
  EXPECT_EQ(c->votes, 100.0);
  EXPECT_EQ(c->score, stages->acceptance.Score(c->verification));
  EXPECT_TRUE(c->replaces.empty());
  EXPECT_TRUE(stages->tried.Covers(cluster));
}

TEST_F(ClusterEvaluationTest, ClusterOnAnAcceptedInstanceIsADuplicateAndItsPoseSettled) {
  std::optional<InstanceCandidate> first = stages->evaluation.Evaluate(ClusterAt(X_SO, 100.0), &result);
  ASSERT_TRUE(first.has_value());
  const Eigen::Isometry3d X_SO_refined = first->icp.X_SO;
  stages->claims.Accept(std::move(*first), 0.1);
  const PoseCluster again = ClusterAt(Eigen::Translation3d(0.0, 0.003, 0.0) * X_SO, 1000.0);
  EXPECT_FALSE(stages->evaluation.Evaluate(again, &result).has_value());
  EXPECT_EQ(result.rejected_by_overlap, 1);
  EXPECT_EQ(result.clusters_tested, 2);
  EXPECT_TRUE(stages->tried.Covers(ClusterAt(X_SO_refined, 1e12)));  // settled: whatever the votes
}

TEST_F(ClusterEvaluationTest, FloatingClusterIsRejected) {
  Eigen::Isometry3d lifted = X_SO;
  lifted.translation() *= 0.8;
  EXPECT_FALSE(stages->evaluation.Evaluate(ClusterAt(lifted, 100.0), &result).has_value());
  EXPECT_EQ(result.rejected_by_test, 1);
  EXPECT_EQ(result.rejected_by_overlap, 0);
}

}  // namespace
}  // namespace binpick
