#pragma once
// LocalCompetition: an accepted pose that leaves some of its points contradicted (inlier fraction below
// rival_below_inlier_fraction) may be the near-twin of the true one: a plate turned over about its face shows the
// same outline, only a hole or an edge differs, which the acceptance test's 3x3 pixel window forgives. The other
// untried clusters centred within rival_radius_rel (of the diameter) of it whose quick free-space check
// (QuickInlierFraction at prescore_tolerance_rel) comes within rival_quick_margin of the accepted pose's are the
// rivals; the best max_rivals of them are evaluated too (ClusterEvaluation), and of the poses that pass, the one
// explaining the most predicted-visible points at their own pixel (at the test's inlier tolerance) wins.
// Ownership: keeps references to the model, the range image and the params (all must outlive it).
// Thread-safety: immutable; Run mutates only its arguments.

#include <utility>
#include <vector>

#include "engine/common/stopwatch.h"
#include "engine/recognition3d/cluster_evaluation.h"
#include "engine/recognition3d/instance_candidate.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/recognition3d/tried_poses.h"

namespace binpick {

class LocalCompetition {
 public:
  LocalCompetition(const PartModel& model, const SceneRangeImage& range, const DetectionParams& params);

  // The winner between `best` (the candidate of `cluster`, an element of `clusters`) and its rivals among
  // `clusters` not covered by `tried`; `best` itself when it explains every point it should or no rival beats it.
  // Rivals are evaluated until `deadline`; each one counts in result->rivals_tested.
  InstanceCandidate Run(InstanceCandidate best, const PoseCluster& cluster, const std::vector<PoseCluster>& clusters,
                        const TriedPoses& tried, StageClock::time_point deadline, ClusterEvaluation* evaluation,
                        DetectionResult* result) const;

 private:
  // The rivals of `best`, best quick free-space check first, at most max_rivals.
  std::vector<std::pair<double, const PoseCluster*>> Rivals(const InstanceCandidate& best, const PoseCluster& cluster,
                                                            const std::vector<PoseCluster>& clusters,
                                                            const TriedPoses& tried) const;

  const PartModel& model_;
  const SceneRangeImage& range_;
  const DetectionParams& params_;
  float prescore_tolerance_m_;  // of the quick check that picks rivals
  float fine_tolerance_m_;      // of the check that decides between passing poses
};

}  // namespace binpick
