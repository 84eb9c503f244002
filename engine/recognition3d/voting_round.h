#pragma once
// VotingRound: one expansion step of the detector's best-first search. The next references_per_round reference
// points that no accepted instance has claimed (ReferenceSelection) each vote (PpfVoting: 6D Hough voting); of each
// one's accumulator peaks the best-ranked few are kept (HypothesisRanking), and with a search box the hypotheses far
// outside it are dropped (RoiContainment: a flat face matched to the floor puts the part under it), so they take
// no refinement slot.
// Ownership: keeps references to the voting, the containment and the params (all must outlive it); owns the
// reference cursor and the ranking. Thread-safety: not thread-safe (one search).

#include <vector>

#include "absl/functional/function_ref.h"
#include "engine/recognition3d/hypothesis_ranking.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/recognition3d/reference_selection.h"
#include "engine/recognition3d/roi_containment.h"

namespace binpick {

class VotingRound {
 public:
  VotingRound(const PartModel& model, const PpfVoting& voting, const SceneRangeImage& range,
              const RoiContainment& roi, const SameInstancePose& same, const DetectionParams& params);

  // Votes for the next references_per_round unclaimed references (claimed(scene point) tells) and appends their
  // kept hypotheses to *pool. Counts references_voted, votes_cast, hypotheses (kept by the ranking) and
  // rejected_by_roi into *result. Returns true when the references are exhausted: this was the last round.
  bool Run(absl::FunctionRef<bool(int32_t)> claimed, std::vector<PoseHypothesis>* pool, DetectionResult* result);

 private:
  const PpfVoting& voting_;
  const RoiContainment& roi_;
  const DetectionParams& params_;
  ReferenceSelection references_;
  HypothesisRanking ranking_;
  VotingScratch scratch_;
};

}  // namespace binpick
