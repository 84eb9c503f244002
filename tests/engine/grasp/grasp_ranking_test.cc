#include "engine/grasp/grasp_ranking.h"

#include <gtest/gtest.h>

#include "tests/engine/grasp/grasp_test_scene.h"

namespace binpick {
namespace {

TEST(GraspRanking, ScoreAddsTheWeightedTerms) {
  const GraspPlannerParams params;
  PlannedGrasp g;
  g.height_m = 0.15;                          // middle of [0.1, 0.2]
  g.tilt_rad = 0.5 * params.max_tilt_rad;     // half the limit
  g.clearance_m = 2.0 * params.clearance_cap_m;  // capped: 1
  g.wrist_yaw_rad = -0.5;
  const double expected = params.confidence_weight * 0.8 + params.height_weight * 0.5 + params.tilt_weight * 0.5 +
                          params.clearance_weight * 1.0 + params.ranking.priority_weight * 2 -
                          params.ranking.wrist_weight_per_rad * 0.5;
  EXPECT_NEAR(GraspScore(g, 0.8, 2, 0.1, 0.2, params), expected, 1e-12);
}

TEST(GraspRanking, AnEmptyHeightRangeScoresTheMiddleHeight) {
  GraspPlannerParams params;
  params.confidence_weight = params.tilt_weight = params.clearance_weight = 0.0;
  params.ranking.priority_weight = params.ranking.wrist_weight_per_rad = 0.0;
  PlannedGrasp g;
  g.height_m = 0.3;
  EXPECT_DOUBLE_EQ(GraspScore(g, 1.0, 0, 0.3, 0.3, params), 0.5 * params.height_weight);
}

TEST(GraspRanking, WristYawIsTheTurnAboutTheApproachFromTheReference) {
  const GraspRankingParams ranking;
  Eigen::Isometry3d X_WT = grasp_test::TopDownTcp({0.1, 0.2, 0.3});
  EXPECT_NEAR(WristYaw(ranking.R_W_reference, X_WT), 0.0, 1e-12);
  X_WT.linear() = X_WT.linear() * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(WristYaw(ranking.R_W_reference, X_WT), 0.3, 1e-12);
}

PlannedGrasp Grasp(int instance, int grasp_point, int variant, double score) {
  PlannedGrasp g;
  g.key = {instance, grasp_point, variant};
  g.score = score;
  return g;
}

TEST(GraspRanking, KeepsTheBestVariantPerSlotAndRanksTiesByInstanceThenGraspPoint) {
  BestGraspPerSlot best(2, 2);
  best.Offer(Grasp(1, 1, 0, 0.5));
  best.Offer(Grasp(1, 1, 1, 0.7));
  best.Offer(Grasp(1, 1, 2, 0.7 + 1e-13));  // not better by more than 1e-12: the first stays
  best.Offer(Grasp(0, 1, 0, 0.7));
  best.Offer(Grasp(1, 0, 0, 0.9));
  const std::vector<PlannedGrasp> ranked = best.Ranked();
  ASSERT_EQ(ranked.size(), 3u);
  EXPECT_EQ(ranked[0].key.instance, 1);
  EXPECT_EQ(ranked[0].key.grasp_point, 0);
  EXPECT_EQ(ranked[1].key.instance, 0);  // tie at 0.7: lower instance first
  EXPECT_EQ(ranked[2].key.instance, 1);
  EXPECT_EQ(ranked[2].key.variant, 1);
}

}  // namespace
}  // namespace binpick
