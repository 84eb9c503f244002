#include "engine/grasp/grasp_candidate_set.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

GraspPointModel TwoFoldGraspAt(double z_m) {
  GraspPointModel g;
  g.X_OG.translation() = Eigen::Vector3d(0.0, 0.0, z_m);
  g.symmetry.kind = GraspSymmetry::Kind::kDiscrete;
  g.symmetry.order = 2;
  return g;
}

InstancePose InstanceAt(double z_m, double score) {
  return {Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, z_m)), score};
}

TEST(GraspCandidateSet, OrdersInstancesBestScoreFirstThenGraspPointThenVariant) {
  const GraspCandidateSet set = EnumerateGraspCandidates({InstanceAt(0.0, 0.5), InstanceAt(0.1, 0.9)},
                                                         {TwoFoldGraspAt(0.01), TwoFoldGraspAt(0.02)},
                                                         Eigen::Isometry3d::Identity(), Eigen::Vector3d::UnitZ(), 0);
  ASSERT_EQ(set.candidates.size(), 8u);
  EXPECT_EQ(set.planned, 2);
  const int expected[8][4] = {{1, 0, 0, 0}, {1, 0, 1, 0}, {1, 1, 0, 0}, {1, 1, 1, 0},
                              {0, 0, 0, 1}, {0, 0, 1, 1}, {0, 1, 0, 1}, {0, 1, 1, 1}};
  for (int k = 0; k < 8; ++k) {
    const GraspPoseCandidate& c = set.candidates[k];
    EXPECT_EQ(c.key.instance, expected[k][0]) << k;
    EXPECT_EQ(c.key.grasp_point, expected[k][1]) << k;
    EXPECT_EQ(c.key.variant, expected[k][2]) << k;
    EXPECT_EQ(c.rank, expected[k][3]) << k;
  }
}

TEST(GraspCandidateSet, ComposesXWOTimesXOGTimesXGTForEverySymmetricVariant) {
  const Eigen::Isometry3d X_GT(Eigen::Translation3d(0.0, 0.0, 0.005));
  const GraspCandidateSet set = EnumerateGraspCandidates({InstanceAt(0.1, 1.0)}, {TwoFoldGraspAt(0.02)}, X_GT,
                                                         Eigen::Vector3d::UnitZ(), 0);
  ASSERT_EQ(set.candidates.size(), 2u);
  const std::vector<Eigen::Isometry3d> frames_OG = SymmetricGraspFrames(TwoFoldGraspAt(0.02));
  for (int v = 0; v < 2; ++v) {
    const Eigen::Isometry3d X_WT = InstanceAt(0.1, 1.0).X_WO * frames_OG[v] * X_GT;
    EXPECT_TRUE(set.candidates[v].X_WT.isApprox(X_WT, 1e-12)) << v;
    EXPECT_NEAR(set.candidates[v].height_m, 0.12, 1e-12);  // G, not the TCP
  }
}

TEST(GraspCandidateSet, PlansTheBestMaxInstancesAndTakesTheHeightRangeOverThemOnly) {
  const GraspCandidateSet set = EnumerateGraspCandidates(
      {InstanceAt(0.0, 0.5), InstanceAt(0.1, 0.9), InstanceAt(0.3, 0.7)}, {TwoFoldGraspAt(0.0)},
      Eigen::Isometry3d::Identity(), Eigen::Vector3d::UnitZ(), 2);
  EXPECT_EQ(set.planned, 2);
  EXPECT_EQ(set.candidates.size(), 6u);  // all are listed, the unplanned ones last
  EXPECT_EQ(set.candidates.back().key.instance, 0);
  EXPECT_DOUBLE_EQ(set.height_min_m, 0.1);
  EXPECT_DOUBLE_EQ(set.height_max_m, 0.3);
}

}  // namespace
}  // namespace binpick
