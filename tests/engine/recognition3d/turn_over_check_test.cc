#include "engine/recognition3d/turn_over_check.h"

#include <gtest/gtest.h>

#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/pose_metrics.h"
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

// One part in a bin (its model with its turn-overs) and the check wired as BestFirstSearch wires it.
class TurnOverCheckScene : public ::testing::Test {
 protected:
  void Wire(const TriangleMesh& mesh_O, uint32_t seed) {
    PartModelParams model_params;
    model_params.find_turn_overs = true;
    scene = testing_parts::MakeStageSceneOf(mesh_O, model_params, 1, seed);
    ASSERT_EQ(scene.bin.instances.size(), 1u);
    X_SO = scene.bin.instances[0].X_SO;
    scene.params.check_turn_overs = true;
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
  testing_parts::StageScene scene;
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();  // the true pose
  DetectionResult result;
  std::optional<testing_parts::EvaluationStages> stages;
  std::optional<SameInstancePose> same;
  std::vector<Eigen::Isometry3d> refined;
};

// One elbow in a bin (seed 61), fully in view.
class TurnOverCheckTest : public TurnOverCheckScene {
 protected:
  void SetUp() override { Wire(testing_parts::Elbow(), 61); }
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

// The demo's L pipe joint (two boxes; its one symmetry the half turn about the diagonal) dropped alone, accepted
// turned over by each of its turn-overs that the strict yardstick tells from the truth (ADD over the symmetries
// >= 10 % of the diameter): the turned pose shows other surface than the true one (its short arm elsewhere), so
// the check must turn it back onto the truth or refuse it; never answer it (the eye-in-hand pick 2.05 mm off).
class LPipeJointTurnOverTest : public TurnOverCheckScene {
 protected:
  void SetUp() override { Wire(MakeLPipeJointShape().mesh_O, 7); }
};

TEST_F(LPipeJointTurnOverTest, AJointAcceptedTurnedOverIsTurnedBackOrRefused) {
  const TriangleMesh mesh_O = MakeLPipeJointShape().mesh_O;
  absl::StatusOr<PartSymmetries> symmetries = FindPartSymmetries(mesh_O);
  ASSERT_TRUE(symmetries.ok()) << symmetries.status();
  const SymmetricPoseMetric metric(mesh_O, *symmetries);
  const double diameter_m = scene.model->diameter_m();
  ASSERT_GT(scene.bin.instances[0].visible_fraction, 0.8);
  int wrong = 0, turned_back = 0;
  for (const Eigen::Isometry3d& X_OO : scene.model->turn_overs_O()) {
    const Eigen::Isometry3d X_SO_turned = X_SO * X_OO;
    if (metric.Add(X_SO_turned, X_SO) < 0.1 * diameter_m) continue;  // correct by the yardstick
    ++wrong;
    result = DetectionResult{};
    const std::optional<InstanceCandidate> kept = Check(CandidateAt(X_SO_turned));
    if (!kept.has_value()) {
      EXPECT_EQ(result.rejected_as_turned_over, 1);
      continue;
    }
    ++turned_back;
    EXPECT_LT(metric.Add(kept->icp.X_SO, X_SO), 0.02 * diameter_m)
        << "turn " << Eigen::AngleAxisd(X_OO.linear()).angle() * 180 / M_PI << " deg answered "
        << metric.Add(kept->icp.X_SO, X_SO) * 1e3 << " mm off";
  }
  EXPECT_GE(wrong, 4);
  EXPECT_GE(turned_back, 1);
}

}  // namespace
}  // namespace binpick
