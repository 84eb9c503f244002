#include "engine/pick/failure_memory.h"

namespace binpick {

const RecentFailure* FindRecentFailure(const std::vector<RecentFailure>& failures, const std::string& part,
                                       const std::string& grasp_point, const Eigen::Vector3d& p_WT) {
  for (const RecentFailure& f : failures) {
    if (f.part == part && f.grasp_point == grasp_point && (p_WT - f.p_WT).norm() < kFailureRadiusM) return &f;
  }
  return nullptr;
}

}  // namespace binpick
