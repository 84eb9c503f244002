#pragma once
// ClusterEvaluation: what the detector's search does with one pose cluster it chose to try: marks it tried
// (TriedPoses), refines it (PoseRefinement: ICP, then the search box), puts it to the acceptance test
// (PoseAcceptance) and checks it against the instances accepted so far (InstanceClaims::Admit). A duplicate is
// settled in TriedPoses, so no later cluster at its refined pose is tried again.
// Ownership: keeps references to the stages and the tried poses (all must outlive it). Thread-safety: not
// thread-safe (one search).

#include <optional>

#include "engine/recognition3d/pose_acceptance.h"
#include "engine/recognition3d/instance_candidate.h"
#include "engine/recognition3d/instance_claims.h"
#include "engine/recognition3d/pose_refinement.h"
#include "engine/recognition3d/tried_poses.h"

namespace binpick {

class ClusterEvaluation {
 public:
  ClusterEvaluation(const PoseRefinement& refinement, const PoseAcceptance& acceptance, const InstanceClaims& claims,
                    TriedPoses* tried)
      : refinement_(refinement), acceptance_(acceptance), claims_(claims), tried_(tried) {}

  // The candidate of `cluster` when its refined pose lies in the box, passes the test and is no duplicate (then
  // listing the instances it would replace); nullopt otherwise. Counts clusters_tested and the rejections into
  // *result.
  std::optional<InstanceCandidate> Evaluate(const PoseCluster& cluster, DetectionResult* result);

 private:
  const PoseRefinement& refinement_;
  const PoseAcceptance& acceptance_;
  const InstanceClaims& claims_;
  TriedPoses* tried_;
};

}  // namespace binpick
