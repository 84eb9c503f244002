#include "engine/recognition3d/tried_poses.h"

#include <algorithm>
#include <limits>

namespace binpick {

void TriedPoses::Add(const Eigen::Isometry3d& X_SO, double votes) { tried_.push_back({X_SO, votes}); }

void TriedPoses::Settle(const Eigen::Isometry3d& X_SO) {
  tried_.push_back({X_SO, std::numeric_limits<double>::infinity()});
}

bool TriedPoses::Covers(const PoseCluster& cluster) const {
  return std::any_of(tried_.begin(), tried_.end(), [&](const Tried& tr) {
    return same_(tr.X_SO, cluster.X_SO) && cluster.votes < kRetryVoteRatio * tr.votes;
  });
}

}  // namespace binpick
