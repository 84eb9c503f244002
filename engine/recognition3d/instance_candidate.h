#pragma once
// InstanceCandidate: a cluster the detector's search has refined (PoseRefinement), that passed the acceptance test
// (PoseAcceptance) and the overlap check against the instances accepted so far (InstanceClaims::Admit): what the
// stages hand each other between a cluster and an accepted instance. A plain value type.

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "engine/recognition3d/icp_refine.h"
#include "engine/recognition3d/pose_verification.h"

namespace binpick {

struct InstanceCandidate {
  Eigen::Isometry3d cluster_X_SO = Eigen::Isometry3d::Identity();  // the cluster's pose (O in S) before refinement
  double votes = 0.0;                                              // Hough votes of the cluster
  IcpResult icp;                                                   // the refined pose icp.X_SO
  VerificationResult verification;                                 // of the refined pose
  double score = 0.0;  // inlier_fraction * explained / model refine points (PoseAcceptance::Score)
  double turn_over_lead = 1.0;  // evidence lead over its best turn-over (TurnOverCheck), 1 when none
  // Turned poses the view cannot tell from icp.X_SO because they show the same surface (TurnOverCheck).
  std::vector<Eigen::Isometry3d> turn_alternatives_X_SO;
  std::vector<int32_t> replaces;  // accepted instances (InstanceClaims indices) it displaces when accepted
};

}  // namespace binpick
