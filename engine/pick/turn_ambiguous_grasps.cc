#include "engine/pick/turn_ambiguous_grasps.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace binpick {
namespace {

bool SameFrame(const Eigen::Isometry3d& X_WA, const Eigen::Isometry3d& X_WB) {
  if ((X_WA.translation() - X_WB.translation()).norm() > kTurnSameGraspM) return false;
  return Eigen::AngleAxisd(X_WA.linear().transpose() * X_WB.linear()).angle() <= kTurnSameGraspRad;
}

// Whether grasp frame X_WG is one of the part's grasp frames at pose X_WO.
bool IsAGraspFrameAt(const Eigen::Isometry3d& X_WG, const Eigen::Isometry3d& X_WO,
                     const std::vector<GraspPointModel>& grasp_points) {
  for (const GraspPointModel& g : grasp_points) {
    for (const Eigen::Isometry3d& X_OG : SymmetricGraspFrames(g)) {
      if (SameFrame(X_WG, X_WO * X_OG)) return true;
    }
  }
  return false;
}

}  // namespace

void KeepGraspsTheSameUnderTurns(const std::vector<std::vector<Eigen::Isometry3d>>& alternatives_X_WO,
                                 const std::vector<GraspPointModel>& grasp_points, const Eigen::Isometry3d& X_GT,
                                 GraspPlan* plan) {
  std::vector<PlannedGrasp> kept;
  for (PlannedGrasp& g : plan->grasps) {
    const size_t i = static_cast<size_t>(g.key.instance);
    const Eigen::Isometry3d X_WG = g.X_WT * X_GT.inverse();
    int differs = 0;
    if (i < alternatives_X_WO.size()) {
      for (const Eigen::Isometry3d& X_WO_alt : alternatives_X_WO[i])
        differs += !IsAGraspFrameAt(X_WG, X_WO_alt, grasp_points);
    }
    if (differs == 0) {
      kept.push_back(std::move(g));
      continue;
    }
    RejectedGrasp r;
    r.key = g.key;
    r.X_WT = g.X_WT;
    r.reason = GraspRejection::kLowConfidence;
    r.detail = absl::StrCat("the view shows this part the same turned over (", alternatives_X_WO[i].size(),
                            " turned pose(s) fit as well; the hidden side is unknown) and at ", differs,
                            " of them this grasp lands elsewhere on the part");
    plan->rejections.push_back(std::move(r));
    ++plan->stats.rejected;
    const size_t reason = static_cast<size_t>(GraspRejection::kLowConfidence);
    if (reason < plan->stats.rejected_by_reason.size()) ++plan->stats.rejected_by_reason[reason];
  }
  plan->grasps = std::move(kept);
  plan->stats.accepted = static_cast<int>(plan->grasps.size());
  if (plan->grasps.empty() && plan->verdict == PickVerdict::kGraspsFound) plan->verdict = PickVerdict::kNoPickablePart;
}

}  // namespace binpick
