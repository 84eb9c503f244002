#include "engine/recognition3d/voting_round.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

class VotingRoundTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene = testing_parts::MakeStageScene(4, 7);
    scene.params.references_per_round = 3;
    voting.emplace(*scene.model, scene.scene_S, Eigen::Vector3f::Zero(), scene.params.voting);
    same.emplace(*scene.model, scene.params.clustering);
  }
  testing_parts::StageScene scene;
  std::optional<PpfVoting> voting;
  std::optional<SameInstancePose> same;
  std::vector<PoseHypothesis> pool;
  DetectionResult result;
};

TEST_F(VotingRoundTest, VotesForTheNextReferencesAndKeepsAFewHypothesesOfEach) {
  const RoiContainment roi(*scene.model, scene.params.roi_S, scene.params.roi_containment_rel);
  VotingRound round(*scene.model, *voting, *scene.range, roi, *same, scene.params);
  const auto none = [](int32_t) { return false; };
  EXPECT_FALSE(round.Run(none, &pool, &result));
  EXPECT_EQ(result.references_voted, 3);
  EXPECT_GT(result.votes_cast, 0);
  EXPECT_LE(result.hypotheses, 3 * scene.params.hypotheses_per_reference);
  EXPECT_EQ(static_cast<int>(pool.size()), result.hypotheses - result.rejected_by_roi);
  const std::vector<int32_t>& order = voting->reference_order();
  for (const PoseHypothesis& h : pool) {
    EXPECT_NE(std::find(order.begin(), order.begin() + 3, h.reference), order.begin() + 3);
  }
  // The next round continues with the next references and appends.
  const size_t first = pool.size();
  round.Run(none, &pool, &result);
  EXPECT_EQ(result.references_voted, 6);
  for (size_t k = first; k < pool.size(); ++k) {
    EXPECT_NE(std::find(order.begin() + 3, order.begin() + 6, pool[k].reference), order.begin() + 6);
  }
}

TEST_F(VotingRoundTest, ClaimedReferencesAreNotVotedAndTheLastRoundSaysSo) {
  const RoiContainment roi(*scene.model, scene.params.roi_S, scene.params.roi_containment_rel);
  VotingRound round(*scene.model, *voting, *scene.range, roi, *same, scene.params);
  EXPECT_TRUE(round.Run([](int32_t) { return true; }, &pool, &result));
  EXPECT_EQ(result.references_voted, 0);
  EXPECT_EQ(result.votes_cast, 0);
  EXPECT_TRUE(pool.empty());
}

TEST_F(VotingRoundTest, HypothesesFarOutsideTheBoxNeverEnterThePool) {
  const Eigen::AlignedBox3d elsewhere_S(Eigen::Vector3d(5.0, 5.0, 5.0), Eigen::Vector3d(5.5, 5.5, 5.5));
  const RoiContainment roi(*scene.model, elsewhere_S, scene.params.roi_containment_rel);
  VotingRound round(*scene.model, *voting, *scene.range, roi, *same, scene.params);
  round.Run([](int32_t) { return false; }, &pool, &result);
  EXPECT_GT(result.hypotheses, 0);
  EXPECT_EQ(result.rejected_by_roi, result.hypotheses);
  EXPECT_TRUE(pool.empty());
}

}  // namespace
}  // namespace binpick
