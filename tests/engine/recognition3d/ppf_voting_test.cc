#include "engine/recognition3d/ppf_voting.h"

#include <gtest/gtest.h>

#include "engine/recognition3d/same_instance_pose.h"
#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

TEST(PpfVoting, ReferencesAreSpacedBestFirstAndMostVoteForThePartsPose) {
  const testing_parts::StageScene scene = testing_parts::MakeStageScene(1, 61);
  ASSERT_EQ(scene.bin.instances.size(), 1u);
  const PartModel& model = *scene.model;
  const PpfVoting voting(model, scene.scene_S, Eigen::Vector3f::Zero(), scene.params.voting);
  const std::vector<int32_t>& order = voting.reference_order();
  ASSERT_GT(order.size(), 5u);
  const double spacing = scene.params.voting.reference_spacing_rel * model.diameter_m();
  for (size_t a = 0; a < order.size(); ++a) {
    for (size_t b = a + 1; b < order.size(); ++b) {
      EXPECT_GT((scene.scene_S.points[order[a]] - scene.scene_S.points[order[b]]).norm(), spacing - 1e-6);
    }
    if (a > 0) EXPECT_GE(voting.heuristic(order[a - 1]), voting.heuristic(order[a]) - 1e-6f);
  }
  // The scene holds one elbow (off the bin's surfaces): at least half of the first 20 references vote, among their
  // peaks, for the true pose within the clustering distance (a reference on an edge may find no model pair at all).
  const Eigen::Isometry3d X_SO = scene.bin.instances[0].X_SO;
  const SameInstancePose same(model, scene.params.clustering);
  VotingScratch scratch;
  int near_truth = 0;
  for (int k = 0; k < 20; ++k) {
    std::vector<PoseHypothesis> peaks;
    const int64_t votes = voting.Vote(order[k], &scratch, &peaks);
    EXPECT_EQ(votes == 0, peaks.empty());
    EXPECT_LE(static_cast<int>(peaks.size()), scene.params.voting.peaks_per_reference);
    bool found = false;
    for (const PoseHypothesis& h : peaks) {
      EXPECT_EQ(h.reference, order[k]);
      found = found || same(h.X_SO, X_SO);
    }
    near_truth += found;
    for (size_t i = 1; i < peaks.size(); ++i) EXPECT_GE(peaks[i - 1].votes, peaks[i].votes);
  }
  EXPECT_GE(near_truth, 10);
}

TEST(PpfVoting, SameReferenceGivesBitIdenticalPeaks) {
  const testing_parts::StageScene scene = testing_parts::MakeStageScene(3, 5);
  const PpfVoting voting(*scene.model, scene.scene_S, Eigen::Vector3f::Zero(), scene.params.voting);
  ASSERT_FALSE(voting.reference_order().empty());
  const int32_t r = voting.reference_order()[0];
  VotingScratch scratch;
  std::vector<PoseHypothesis> a, b;
  const int64_t votes_a = voting.Vote(r, &scratch, &a);
  voting.Vote(voting.reference_order().back(), &scratch, &b);  // the scratch holds another reference's votes
  b.clear();
  const int64_t votes_b = voting.Vote(r, &scratch, &b);
  EXPECT_EQ(votes_a, votes_b);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].X_SO.matrix() == b[i].X_SO.matrix());
    EXPECT_EQ(a[i].votes, b[i].votes);
  }
}

}  // namespace
}  // namespace binpick
