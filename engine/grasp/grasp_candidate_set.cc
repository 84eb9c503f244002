#include "engine/grasp/grasp_candidate_set.h"

#include <algorithm>
#include <numeric>

namespace binpick {

GraspCandidateSet EnumerateGraspCandidates(const std::vector<InstancePose>& instances,
                                           const std::vector<GraspPointModel>& grasp_points,
                                           const Eigen::Isometry3d& X_GT, const Eigen::Vector3d& up_W,
                                           int max_instances) {
  GraspCandidateSet set;
  std::vector<int> order(instances.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return instances[a].score > instances[b].score; });
  set.planned = max_instances > 0 ? std::min<int>(max_instances, order.size()) : static_cast<int>(order.size());
  std::vector<std::vector<Eigen::Isometry3d>> frames_OG(grasp_points.size());
  for (size_t g = 0; g < grasp_points.size(); ++g) frames_OG[g] = SymmetricGraspFrames(grasp_points[g]);
  for (int rank = 0; rank < static_cast<int>(order.size()); ++rank) {
    const int i = order[rank];
    for (size_t g = 0; g < frames_OG.size(); ++g) {
      for (size_t v = 0; v < frames_OG[g].size(); ++v) {
        GraspPoseCandidate c;
        c.key = {i, static_cast<int>(g), static_cast<int>(v)};
        c.rank = rank;
        c.X_WT = instances[i].X_WO * frames_OG[g][v] * X_GT;
        c.height_m = (instances[i].X_WO * frames_OG[g][v]).translation().dot(up_W);  // G, on the part
        if (rank < set.planned) {
          set.height_min_m = std::min(set.height_min_m, c.height_m);
          set.height_max_m = std::max(set.height_max_m, c.height_m);
        }
        set.candidates.push_back(c);
      }
    }
  }
  return set;
}

}  // namespace binpick
