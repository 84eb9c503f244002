#include "engine/recognition3d/cluster_evaluation.h"

#include <utility>

namespace binpick {

std::optional<InstanceCandidate> ClusterEvaluation::Evaluate(const PoseCluster& cluster, DetectionResult* result) {
  tried_->Add(cluster.X_SO, cluster.votes);
  ++result->clusters_tested;
  std::optional<IcpResult> icp = refinement_.Refine(cluster.X_SO, result);
  if (!icp) return std::nullopt;
  std::optional<VerificationResult> v = acceptance_.Test(icp->X_SO, result);
  if (!v) return std::nullopt;
  InstanceCandidate c;
  c.cluster_X_SO = cluster.X_SO;
  c.votes = cluster.votes;
  c.icp = std::move(*icp);
  c.verification = std::move(*v);
  c.score = acceptance_.Score(c.verification);
  if (!claims_.Admit(c.verification, c.score, &c.replaces)) {
    ++result->rejected_by_overlap;
    tried_->Settle(c.icp.X_SO);
    return std::nullopt;
  }
  return c;
}

}  // namespace binpick
