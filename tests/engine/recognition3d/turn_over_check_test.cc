#include "engine/recognition3d/turn_over_check.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

// ADD without symmetries (the elbow has none): mean distance of the model's refine points under the two poses.
double Add(const PartModel& model, const Eigen::Isometry3d& X_SO_a, const Eigen::Isometry3d& X_SO_b) {
  double sum = 0.0;
  for (const Eigen::Vector3f& p_O : model.refine_points_O()) {
    sum += (X_SO_a * p_O.cast<double>() - X_SO_b * p_O.cast<double>()).norm();
  }
  return sum / static_cast<double>(model.refine_points_O().size());
}

// One elbow in a bin, fully in view, and the check wired as BestFirstSearch wires it.
class TurnOverCheckTest : public testing_parts::OneElbowTest {
 protected:
  void SetUp() override {
    OneElbowTest::SetUp();
    scene.params.check_turn_overs = true;
    PartModelParams model_params;
    model_params.find_turn_overs = true;
    absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(testing_parts::Elbow(), model_params);
    ASSERT_TRUE(model.ok()) << model.status();
    scene.model = *model;  // the same model, with its turn-overs
    stages.emplace(scene);
    same.emplace(*scene.model, scene.params.clustering);
  }
  // An accepted candidate at X (its verification as the test sees it).
  InstanceCandidate CandidateAt(const Eigen::Isometry3d& X) const {
    InstanceCandidate c;
    c.cluster_X_SO = c.icp.X_SO = X;
    c.icp.ok = true;
    c.votes = 100.0;
    c.verification = VerifyPose(*scene.model, X, *scene.range, scene.params.verification);
    c.score = stages->acceptance.Score(c.verification);
    return c;
  }
  std::optional<InstanceCandidate> Check(const InstanceCandidate& c) {
    const TurnOverCheck check(*scene.model, *scene.range, scene.params, stages->refinement, stages->acceptance,
                              stages->claims, *same);
    refined.clear();
    return check.Run(c, &refined, &result);
  }
  std::optional<testing_parts::EvaluationStages> stages;
  std::optional<SameInstancePose> same;
  std::vector<Eigen::Isometry3d> refined;
};

TEST_F(TurnOverCheckTest, TheElbowHasTurnOversFromItsMesh) {
  EXPECT_EQ(scene.model->turn_overs_O().size(), 9u);  // 180, 90 and 270 deg about each principal axis
}

// The true pose, fully in view: no turn-over comes near it, not even before refinement.
TEST_F(TurnOverCheckTest, TruePoseIsKeptWellAheadOfItsTurnOvers) {
  const std::optional<InstanceCandidate> kept = Check(CandidateAt(X_SO));
  ASSERT_TRUE(kept.has_value());
  EXPECT_TRUE(kept->icp.X_SO.matrix() == X_SO.matrix());
  EXPECT_GT(kept->turn_over_lead, scene.params.turn_over_margin);
  EXPECT_EQ(static_cast<int>(refined.size()), result.turn_overs_tested);  // each refined pose is handed back
  EXPECT_EQ(result.turned_over, 0);
  EXPECT_EQ(result.rejected_as_turned_over, 0);
}

// The elbow accepted turned over (by each of its half turns in turn): the check refines the pose turned back and
// keeps that one, which the scene explains far better.
TEST_F(TurnOverCheckTest, TurnedOverPoseGivesWayToTheTruePose) {
  int half_turns = 0;
  for (const Eigen::Isometry3d& X_OO : scene.model->turn_overs_O()) {
    if (Eigen::AngleAxisd(X_OO.linear()).angle() < 0.99 * M_PI) continue;
    ++half_turns;
    result = DetectionResult{};
    const Eigen::Isometry3d X_SO_turned = X_SO * X_OO;
    ASSERT_GT(Add(*scene.model, X_SO_turned, X_SO), 0.1 * scene.model->diameter_m());
    const std::optional<InstanceCandidate> kept = Check(CandidateAt(X_SO_turned));
    ASSERT_TRUE(kept.has_value());
    EXPECT_LT(Add(*scene.model, kept->icp.X_SO, X_SO), 0.02 * scene.model->diameter_m());
    EXPECT_EQ(result.turned_over, 1);
    EXPECT_TRUE(kept->verification.accepted);
    EXPECT_GT(kept->turn_over_lead, scene.params.turn_over_margin);
  }
  EXPECT_EQ(half_turns, 3);
}

// A lead below the margin means the view cannot tell the pose from its turn-over: no candidate (and so no grasp).
// Every turn-over is refined here (a refine share far below 0), so the lead is measured against the best of them.
TEST_F(TurnOverCheckTest, PoseWhoseTurnOverComesWithinTheMarginIsRefused) {
  scene.params.turn_over_refine_share = -100.0;
  const InstanceCandidate c = CandidateAt(X_SO);
  ASSERT_TRUE(Check(c).has_value());
  const double lead = Check(c)->turn_over_lead;
  ASSERT_GT(result.turn_overs_tested, 0);
  ASSERT_LT(lead, 1.0);
  scene.params.turn_over_margin = lead + 0.01;
  result = DetectionResult{};
  EXPECT_FALSE(Check(c).has_value());
  EXPECT_EQ(result.rejected_as_turned_over, 1);
}

}  // namespace
}  // namespace binpick
