#include "engine/recognition3d/best_first_search.h"

#include <algorithm>
#include <utility>

namespace binpick {
namespace {

// Coplanar cells vote only with the bin's surfaces left out: otherwise a floor or table in view matches every flat
// face of the part at full strength (flush poses that crowd out the true ones when the budget is short).
VotingParams SearchVotingParams(const DetectionParams& params) {
  VotingParams voting = params.voting;
  if (params.bin_planes_S.empty()) voting.common_pair_stride = 0;
  return voting;
}

}  // namespace

BestFirstSearch::BestFirstSearch(const PartModel& model, const PointCloud& scene_S, const SceneRangeImage& range,
                                 const DetectionParams& params)
    : model_(model), params_(params),
      voting_(model, scene_S, Eigen::Vector3f::Zero(), SearchVotingParams(params)),  // the sensor: S origin
      same_(model, params.clustering), roi_(model, params.roi_S, params.roi_containment_rel), tried_(same_),
      claims_(model, range, scene_S, params), voting_round_(model, voting_, range, roi_, same_, params),
      refinement_(model, scene_S, params.icp, roi_), acceptance_(model, range, params),
      evaluation_(refinement_, acceptance_, claims_, &tried_), competition_(model, range, params),
      turn_over_(model, range, params, refinement_, acceptance_, claims_, same_) {}

void BestFirstSearch::Run(StageClock::time_point t0, StageClock::time_point deadline, DetectionResult* result) {
  const auto claimed = [&](int32_t scene_point) { return claims_.Claimed(scene_point); };
  while (claims_.active() < params_.max_instances) {
    if (StageClock::now() >= deadline) {
      result->budget_exhausted = true;
      result->budget_exhausted_stage = "detect.search";
      break;
    }
    StageClock::time_point t = StageClock::now();
    const bool last_round = voting_round_.Run(claimed, &pool_, result);
    result->voting_s += SecondsSince(t);

    t = StageClock::now();
    pool_.erase(std::remove_if(pool_.begin(), pool_.end(),
                               [&](const PoseHypothesis& h) { return claims_.Claimed(h.reference); }),
                pool_.end());
    const std::vector<PoseCluster> clusters = ClusterPoses(pool_, model_, params_.clustering);
    result->clustering_s += SecondsSince(t);

    const int tried = TryClusters(clusters, t0, deadline, result);
    if (last_round && tried == 0) break;
  }
  result->detections = claims_.Detections();
  result->replaced = claims_.replaced();
  result->unexplained_points = claims_.UnclaimedPoints();
}

int BestFirstSearch::TryClusters(const std::vector<PoseCluster>& clusters, StageClock::time_point t0,
                                 StageClock::time_point deadline, DetectionResult* result) {
  int tried = 0;
  for (const PoseCluster& cluster : clusters) {
    if (tried >= params_.verifications_per_round || claims_.active() >= params_.max_instances ||
        StageClock::now() >= deadline) {
      break;
    }
    if (cluster.distinct_references < params_.min_cluster_references || tried_.Covers(cluster)) continue;
    ++tried;
    std::optional<InstanceCandidate> candidate = evaluation_.Evaluate(cluster, result);
    if (!candidate) continue;
    InstanceCandidate winner =
        competition_.Run(std::move(*candidate), cluster, clusters, tried_, deadline, &evaluation_, result);
    std::vector<Eigen::Isometry3d> turned_X_SO;
    tried_.Settle(winner.icp.X_SO);
    tried_.Settle(winner.cluster_X_SO);
    std::optional<InstanceCandidate> checked = turn_over_.Run(std::move(winner), &turned_X_SO, result);
    for (const Eigen::Isometry3d& X_SO : turned_X_SO) tried_.Settle(X_SO);
    if (!checked) continue;
    const double found_after_s = SecondsSince(t0);
    if (result->first_detection_s < 0.0) result->first_detection_s = found_after_s;
    claims_.Accept(std::move(*checked), found_after_s);
  }
  return tried;
}

}  // namespace binpick
