#include "engine/recognition3d/local_competition.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

// One elbow in a bin and an accepted pose 4 mm off it toward the sensor: with the ranking check's 5 % tolerance it
// looks as good as the truth, at the test's 2 % it does not.
class LocalCompetitionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene = testing_parts::MakeStageScene(1, 61);
    ASSERT_EQ(scene.bin.instances.size(), 1u);
    const PartModel& model = *scene.model;
    X_SO = scene.bin.instances[0].X_SO;
    const Eigen::Vector3d toward_sensor = -(X_SO * model.centre_O().cast<double>()).normalized();
    X_SO_off = Eigen::Translation3d(0.004 * toward_sensor) * X_SO;
    best.cluster_X_SO = best.icp.X_SO = X_SO_off;
    best.verification.inlier_fraction = 0.9;
    best.score = 0.3;
    roi.emplace(model, scene.params.roi_S, scene.params.roi_containment_rel);
    refinement.emplace(model, scene.scene_S, scene.params.icp, *roi);
    acceptance.emplace(model, *scene.range, scene.params);
    claims.emplace(model, *scene.range, scene.scene_S, scene.params);
    tried.emplace(SameInstancePose(model, scene.params.clustering));
    evaluation.emplace(*refinement, *acceptance, *claims, &*tried);
    far_away = Eigen::Translation3d(model.diameter_m(), 0.0, 0.0) * X_SO;
  }
  static PoseCluster ClusterAt(const Eigen::Isometry3d& X, double votes) {
    PoseCluster c;
    c.X_SO = X;
    c.votes = votes;
    c.members = c.distinct_references = 3;
    return c;
  }
  double AddS(const Eigen::Isometry3d& X) const { return testing_parts::AddS(*scene.model, X, X_SO); }
  testing_parts::StageScene scene;
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity(), X_SO_off = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d far_away = Eigen::Isometry3d::Identity();
  InstanceCandidate best;
  std::optional<RoiContainment> roi;
  std::optional<PoseRefinement> refinement;
  std::optional<PoseAcceptance> acceptance;
  std::optional<InstanceClaims> claims;
  std::optional<TriedPoses> tried;
  std::optional<ClusterEvaluation> evaluation;
  DetectionResult result;
  const StageClock::time_point no_deadline = StageClock::now() + std::chrono::hours(1);
};

TEST_F(LocalCompetitionTest, RivalExplainingMorePointsAtTheirOwnPixelWins) {
  const std::vector<PoseCluster> clusters = {ClusterAt(X_SO_off, 200.0), ClusterAt(X_SO, 100.0)};
  const LocalCompetition competition(*scene.model, *scene.range, scene.params);
  const InstanceCandidate winner =
      competition.Run(best, clusters[0], clusters, *tried, no_deadline, &*evaluation, &result);
  EXPECT_EQ(result.rivals_tested, 1);
  EXPECT_EQ(winner.votes, 100.0);
  EXPECT_LT(AddS(winner.icp.X_SO), 0.02 * scene.model->diameter_m());
  EXPECT_LT(AddS(winner.icp.X_SO), 0.5 * AddS(X_SO_off));
}

TEST_F(LocalCompetitionTest, PoseExplainingEveryPointHasNoRivals) {
  best.verification.inlier_fraction = 1.0;
  const std::vector<PoseCluster> clusters = {ClusterAt(X_SO_off, 200.0), ClusterAt(X_SO, 100.0)};
  const LocalCompetition competition(*scene.model, *scene.range, scene.params);
  const InstanceCandidate winner =
      competition.Run(best, clusters[0], clusters, *tried, no_deadline, &*evaluation, &result);
  EXPECT_EQ(result.rivals_tested, 0);
  EXPECT_TRUE(winner.icp.X_SO.matrix() == X_SO_off.matrix());
}

TEST_F(LocalCompetitionTest, ClustersFarAwayOrTriedAlreadyAreNoRivals) {
  const std::vector<PoseCluster> clusters = {ClusterAt(X_SO_off, 200.0), ClusterAt(X_SO, 100.0),
                                             ClusterAt(far_away, 100.0)};
  tried->Add(X_SO, 100.0);
  const LocalCompetition competition(*scene.model, *scene.range, scene.params);
  const InstanceCandidate winner =
      competition.Run(best, clusters[0], clusters, *tried, no_deadline, &*evaluation, &result);
  EXPECT_EQ(result.rivals_tested, 0);
  EXPECT_TRUE(winner.icp.X_SO.matrix() == X_SO_off.matrix());
}

TEST_F(LocalCompetitionTest, NoRivalIsTestedPastTheDeadline) {
  const std::vector<PoseCluster> clusters = {ClusterAt(X_SO_off, 200.0), ClusterAt(X_SO, 100.0)};
  const LocalCompetition competition(*scene.model, *scene.range, scene.params);
  const InstanceCandidate winner =
      competition.Run(best, clusters[0], clusters, *tried, StageClock::now(), &*evaluation, &result);
  EXPECT_EQ(result.rivals_tested, 0);
  EXPECT_TRUE(winner.icp.X_SO.matrix() == X_SO_off.matrix());
}

}  // namespace
}  // namespace binpick
