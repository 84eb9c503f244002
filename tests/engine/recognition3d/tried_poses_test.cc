#include "engine/recognition3d/tried_poses.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

class TriedPosesTest : public testing_parts::ElbowModelTest {
 protected:
  void SetUp() override {
    ElbowModelTest::SetUp();
    X_SO.translation() = Eigen::Vector3d(0.01, 0.02, 0.9);
  }
  PoseCluster ClusterAt(const Eigen::Isometry3d& X, double votes) const {
    PoseCluster c;
    c.X_SO = X;
    c.votes = votes;
    return c;
  }
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
};

TEST_F(TriedPosesTest, ClusterAtATriedPoseIsRetriedOnlyWithClearlyMoreVotes) {
  TriedPoses tried(SameInstancePose(*model, ClusteringParams{}));
  EXPECT_FALSE(tried.Covers(ClusterAt(X_SO, 10.0)));
  tried.Add(X_SO, 100.0);
  const Eigen::Isometry3d nearby = Eigen::Translation3d(0.001, 0.0, 0.0) * X_SO;
  EXPECT_TRUE(tried.Covers(ClusterAt(nearby, 100.0)));
  EXPECT_TRUE(tried.Covers(ClusterAt(nearby, TriedPoses::kRetryVoteRatio * 100.0 - 1.0)));
  EXPECT_FALSE(tried.Covers(ClusterAt(nearby, TriedPoses::kRetryVoteRatio * 100.0)));
  // Another instance: one diameter away.
  const Eigen::Isometry3d away = Eigen::Translation3d(model->diameter_m(), 0.0, 0.0) * X_SO;
  EXPECT_FALSE(tried.Covers(ClusterAt(away, 1.0)));
}

TEST_F(TriedPosesTest, SettledPoseIsNeverRetried) {
  TriedPoses tried(SameInstancePose(*model, ClusteringParams{}));
  tried.Settle(X_SO);
  EXPECT_TRUE(tried.Covers(ClusterAt(X_SO, 1e12)));
  const Eigen::Isometry3d away = Eigen::Translation3d(0.0, model->diameter_m(), 0.0) * X_SO;
  EXPECT_FALSE(tried.Covers(ClusterAt(away, 1.0)));
}

}  // namespace
}  // namespace binpick
