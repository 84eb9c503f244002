#include "engine/recognition3d/local_competition.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

using testing_parts::ClusterAt;

// One elbow in a bin and an accepted pose 4 mm off it toward the sensor: with the ranking check's 5 % tolerance it
// looks as good as the truth, at the test's 2 % it does not.
class LocalCompetitionTest : public testing_parts::OneElbowTest {
 protected:
  void SetUp() override {
    OneElbowTest::SetUp();
    const Eigen::Vector3d toward_sensor = -(X_SO * scene.model->centre_O().cast<double>()).normalized();
    X_SO_off = Eigen::Translation3d(0.004 * toward_sensor) * X_SO;
    best.cluster_X_SO = best.icp.X_SO = X_SO_off;
    best.verification.inlier_fraction = 0.9;
    best.score = 0.3;
    stages.emplace(scene);
    clusters = {ClusterAt(X_SO_off, 200.0), ClusterAt(X_SO, 100.0)};
  }
  // The competition of `best`, which came from clusters[0].
  InstanceCandidate Compete(StageClock::time_point deadline) {
    const LocalCompetition competition(*scene.model, *scene.range, scene.params);
    return competition.Run(best, clusters[0], clusters, stages->tried, deadline, &stages->evaluation, &result);
  }
  bool BestKept(const InstanceCandidate& winner) const { return winner.icp.X_SO.matrix() == X_SO_off.matrix(); }

  Eigen::Isometry3d X_SO_off = Eigen::Isometry3d::Identity();
  InstanceCandidate best;
  std::optional<testing_parts::EvaluationStages> stages;
  std::vector<PoseCluster> clusters;
  const StageClock::time_point no_deadline = StageClock::now() + std::chrono::hours(1);
};

TEST_F(LocalCompetitionTest, RivalExplainingMorePointsAtTheirOwnPixelWins) {
  const InstanceCandidate winner = Compete(no_deadline);
  EXPECT_EQ(result.rivals_tested, 1);
  EXPECT_EQ(winner.votes, 100.0);
  const double winner_adds = testing_parts::AddS(*scene.model, winner.icp.X_SO, X_SO);
  EXPECT_LT(winner_adds, 0.02 * scene.model->diameter_m());
  EXPECT_LT(winner_adds, 0.5 * testing_parts::AddS(*scene.model, X_SO_off, X_SO));
}

TEST_F(LocalCompetitionTest, PoseExplainingEveryPointHasNoRivals) {
  best.verification.inlier_fraction = 1.0;
  EXPECT_TRUE(BestKept(Compete(no_deadline)));
  EXPECT_EQ(result.rivals_tested, 0);
}

TEST_F(LocalCompetitionTest, ClustersFarAwayOrTriedAlreadyAreNoRivals) {
  clusters.push_back(ClusterAt(Eigen::Translation3d(scene.model->diameter_m(), 0.0, 0.0) * X_SO, 100.0));
  stages->tried.Add(X_SO, 100.0);
  EXPECT_TRUE(BestKept(Compete(no_deadline)));
  EXPECT_EQ(result.rivals_tested, 0);
}

TEST_F(LocalCompetitionTest, NoRivalIsTestedPastTheDeadline) {
  EXPECT_TRUE(BestKept(Compete(StageClock::now())));
  EXPECT_EQ(result.rivals_tested, 0);
}

}  // namespace
}  // namespace binpick
