#include "engine/recognition3d/voting_round.h"

#include <algorithm>

namespace binpick {

VotingRound::VotingRound(const PartModel& model, const PpfVoting& voting, const SceneRangeImage& range,
                         const RoiContainment& roi, const SameInstancePose& same, const DetectionParams& params)
    : voting_(voting), roi_(roi), params_(params), references_(voting.reference_order(), params.max_references),
      ranking_(model, range, params, same) {}

bool VotingRound::Run(absl::FunctionRef<bool(int32_t)> claimed, std::vector<PoseHypothesis>* pool,
                      DetectionResult* result) {
  for (int voted = 0; voted < params_.references_per_round; ++voted) {
    const int32_t r = references_.Next(claimed);
    if (r < 0) break;
    const size_t before = pool->size();
    result->votes_cast += voting_.Vote(r, &scratch_, pool);
    ranking_.KeepBest(before, pool);
    result->hypotheses += static_cast<int>(pool->size() - before);
    if (roi_.active()) {
      // The exact containment test follows refinement.
      const size_t kept = std::remove_if(pool->begin() + before, pool->end(), [&](const PoseHypothesis& h) {
                            return !roi_.ContainsHypothesis(h.X_SO);
                          }) - pool->begin();
      result->rejected_by_roi += static_cast<int>(pool->size() - kept);
      pool->resize(kept);
    }
  }
  result->references_voted = references_.handed_out();
  return references_.exhausted();
}

}  // namespace binpick
