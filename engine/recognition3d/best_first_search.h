#pragma once
// BestFirstSearch: the detector's search loop over a prepared scene (seed 000, section IV), in rounds until
// max_instances are accepted, the references are exhausted or the deadline passes:
//   VotingRound        the next best unclaimed references vote; their ranked hypotheses near the box join the pool
//   ClusterPoses       the pool, less hypotheses of claimed references, clustered in pose space
//   ClusterEvaluation  the strongest untried clusters (verifications_per_round; min_cluster_references distinct
//                      references) are refined, tested and checked for overlap
//   LocalCompetition   an accepted pose that leaves points contradicted competes with its rivals nearby
//   TurnOverCheck      the winner against its turn-overs: the better kept, refused when the view cannot tell
//   InstanceClaims     the winner is accepted and claims its surface (replacing instances it explains better)
// Ownership: keeps references to the model, the scene, the range image and the params (all must outlive it); owns
// the stages and their state. Thread-safety: not thread-safe (one search per call).

#include <vector>

#include "engine/cloud/point_cloud.h"
#include "engine/common/stopwatch.h"
#include "engine/recognition3d/pose_acceptance.h"
#include "engine/recognition3d/cluster_evaluation.h"
#include "engine/recognition3d/instance_claims.h"
#include "engine/recognition3d/local_competition.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/recognition3d/pose_refinement.h"
#include "engine/recognition3d/roi_containment.h"
#include "engine/recognition3d/same_instance_pose.h"
#include "engine/recognition3d/tried_poses.h"
#include "engine/recognition3d/turn_over_check.h"
#include "engine/recognition3d/voting_round.h"

namespace binpick {

class BestFirstSearch {
 public:
  // scene_S: the search's prepared points (metres, S, normals toward the sensor at the S origin); range: the whole
  // scene's range image. Ranks the references and builds the search's indexes.
  BestFirstSearch(const PartModel& model, const PointCloud& scene_S, const SceneRangeImage& range,
                  const DetectionParams& params);

  // Reference points the search can expand.
  int references_available() const { return static_cast<int>(voting_.reference_order().size()); }

  // Runs the rounds (t0: the start of the call, for found_after_s) and fills result's detections (best first),
  // counts, unexplained points and the voting, clustering, refine and verify timings.
  void Run(StageClock::time_point t0, StageClock::time_point deadline, DetectionResult* result);

 private:
  // Tries the strongest untried clusters of one round; returns how many it tried.
  int TryClusters(const std::vector<PoseCluster>& clusters, StageClock::time_point t0,
                  StageClock::time_point deadline, DetectionResult* result);

  const PartModel& model_;
  const DetectionParams& params_;
  const PpfVoting voting_;
  const SameInstancePose same_;
  const RoiContainment roi_;
  TriedPoses tried_;
  InstanceClaims claims_;
  VotingRound voting_round_;
  const PoseRefinement refinement_;
  const PoseAcceptance acceptance_;
  ClusterEvaluation evaluation_;
  const LocalCompetition competition_;
  const TurnOverCheck turn_over_;
  std::vector<PoseHypothesis> pool_;  // hypotheses of all rounds so far
};

}  // namespace binpick
