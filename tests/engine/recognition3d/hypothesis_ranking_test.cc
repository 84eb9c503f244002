#include "engine/recognition3d/hypothesis_ranking.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

// One reference's peaks: the true pose, a 1 mm twin, the pose half-turned about the line of sight, and two
// floating ones with more votes.
class HypothesisRankingTest : public testing_parts::OneElbowTest {
 protected:
  void SetUp() override {
    OneElbowTest::SetUp();
    const Eigen::Vector3d c = X_SO * scene.model->centre_O().cast<double>();
    Eigen::Isometry3d lifted = X_SO;
    lifted.translation() *= 0.8;  // floating toward the sensor: the floor is seen through it
    const Eigen::Isometry3d turned =
        Eigen::Translation3d(c) * Eigen::AngleAxisd(M_PI, c.normalized()) * Eigen::Translation3d(-c) * X_SO;
    // One reference's peaks in vote order, after an earlier reference's hypothesis.
    pool = {Hyp(X_SO, 99, 1),
            Hyp(lifted, 50, 2),
            Hyp(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * lifted, 40, 2),
            Hyp(X_SO, 30, 2),
            Hyp(Eigen::Translation3d(0.001, 0, 0) * X_SO, 29, 2),
            Hyp(turned, 20, 2)};
  }
  static PoseHypothesis Hyp(const Eigen::Isometry3d& X_SO, float votes, int32_t reference) {
    PoseHypothesis h;
    h.X_SO = X_SO;
    h.votes = votes;
    h.reference = reference;
    return h;
  }
  std::vector<PoseHypothesis> pool;
};

TEST_F(HypothesisRankingTest, KeepsWhatTheFreeSpaceAgreesWithInVoteOrderOneOfEachPose) {
  scene.params.hypotheses_per_reference = 2;
  const SameInstancePose same(*scene.model, scene.params.clustering);
  HypothesisRanking ranking(*scene.model, *scene.range, scene.params, same);
  ranking.KeepBest(1, &pool);
  ASSERT_EQ(pool.size(), 3u);
  EXPECT_EQ(pool[0].votes, 99.0f);  // the earlier reference's is untouched
  // Of the true pose and its 1 mm twin one is kept, then the half-turned pose (distinct), not the floating ones
  // with more votes; in vote order.
  EXPECT_TRUE(pool[1].votes == 30.0f || pool[1].votes == 29.0f) << pool[1].votes;
  EXPECT_EQ(pool[2].votes, 20.0f);
}

TEST_F(HypothesisRankingTest, WithoutDistinctnessNearEqualPeaksFillTheSlots) {
  scene.params.hypotheses_per_reference = 2;
  scene.params.distinct_hypotheses = false;
  const SameInstancePose same(*scene.model, scene.params.clustering);
  HypothesisRanking ranking(*scene.model, *scene.range, scene.params, same);
  ranking.KeepBest(1, &pool);
  ASSERT_EQ(pool.size(), 3u);
  EXPECT_EQ(pool[1].votes, 30.0f);
  EXPECT_EQ(pool[2].votes, 29.0f);
}

TEST_F(HypothesisRankingTest, LeavesAsFewPeaksAsItKeepsAlone) {
  scene.params.hypotheses_per_reference = 5;
  const SameInstancePose same(*scene.model, scene.params.clustering);
  HypothesisRanking ranking(*scene.model, *scene.range, scene.params, same);
  const std::vector<PoseHypothesis> before = pool;
  ranking.KeepBest(1, &pool);
  ASSERT_EQ(pool.size(), before.size());
  for (size_t k = 0; k < pool.size(); ++k) EXPECT_EQ(pool[k].votes, before[k].votes);
}

}  // namespace
}  // namespace binpick
