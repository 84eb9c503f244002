#pragma once
// TriedPoses: the poses the detector's search has refined and tested so far, so that a later round does not spend
// a refinement on the same instance again. A cluster at a tried pose (SameInstancePose) is tried again only with
// clearly more votes than it had (kRetryVoteRatio times); a pose that was accepted, or rejected as a duplicate of
// accepted instances, is settled: never tried again.
// Ownership: keeps a copy of the SameInstancePose (which refers to the model). Thread-safety: not thread-safe
// (one search).

#include <vector>

#include <Eigen/Geometry>

#include "engine/recognition3d/pose_clustering.h"
#include "engine/recognition3d/same_instance_pose.h"

namespace binpick {

class TriedPoses {
 public:
  // A cluster near a tried pose must have this many times its votes to be tried again.
  static constexpr double kRetryVoteRatio = 1.5;

  explicit TriedPoses(const SameInstancePose& same) : same_(same) {}

  // Records that a pose X_SO (part O in sensor S) with `votes` Hough votes was tried.
  void Add(const Eigen::Isometry3d& X_SO, double votes);
  // Records a settled pose: no cluster at it is tried again, whatever its votes.
  void Settle(const Eigen::Isometry3d& X_SO);
  // Whether `cluster` is at a tried pose and has fewer than kRetryVoteRatio times the votes it was tried with.
  bool Covers(const PoseCluster& cluster) const;

 private:
  struct Tried {
    Eigen::Isometry3d X_SO;
    double votes;
  };
  SameInstancePose same_;
  std::vector<Tried> tried_;
};

}  // namespace binpick
