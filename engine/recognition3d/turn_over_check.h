#pragma once
// TurnOverCheck: an accepted pose may be the part turned over (an L elbow turned 180 deg about a principal axis puts
// most of its surface where the true part's is, its short arm on the wrong side, and passes the acceptance test
// with an inlier fraction a little below the true pose's). Every accepted pose X_SO is refined again from X_SO times
// each of the part's turn-overs X_OO' (PartModel::turn_overs_O: the half and quarter turns about its principal axes
// that are not symmetries), and by the same turns about the principal axes of the part's surface the scene explains at
// X_SO (the look-alikes of a part seen in part), those whose unrefined evidence is far below the pose's left out; each
// is scored on the same evidence as the pose: its predicted-visible points at their own pixel (FitAtOwnPixels at the
// acceptance test's inlier tolerance), explained ones for it, contradicted ones (the sensor saw through where it puts
// surface) against it. The pose with the most evidence (explained - contradicted) wins and must pass the acceptance
// test and the overlap check. Every other pose that comes within turn_over_margin of it (a share of the winner's
// explained + contradicted points) is one the view cannot tell from it by evidence. Such a pose is harmless when the
// turn is invisible from here, ambiguous by nature: the view shows the same surface at both poses (SameSurfaceSeen: a
// bracket seen only on its upright face, the turn mapping that face onto itself and swinging hidden surface
// elsewhere); the winner is kept and the look-alikes are handed on (turn_alternatives_X_SO), so that grasp selection
// can keep only grasps that are the same at every one of them. When a turn would show other surface (an L joint's
// short arm on the other side, hidden here or not), the pose is refused: no grasp is offered on a part that may lie
// turned over.
// Ownership: keeps references to the model, the range image, the params and the stages (all must outlive it).
// Thread-safety: immutable; Run mutates only its arguments.

#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "engine/recognition3d/instance_candidate.h"
#include "engine/recognition3d/instance_claims.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/recognition3d/pose_acceptance.h"
#include "engine/recognition3d/pose_refinement.h"
#include "engine/recognition3d/same_instance_pose.h"

namespace binpick {

class TurnOverCheck {
 public:
  TurnOverCheck(const PartModel& model, const SceneRangeImage& range, const DetectionParams& params,
                const PoseRefinement& refinement, const PoseAcceptance& acceptance, const InstanceClaims& claims,
                const SameInstancePose& same);

  // `best` (an accepted, admitted candidate) or the turn-over of it that the view supports better (tested and
  // admitted, its turn_over_lead set); nullopt, counted in result->rejected_as_turned_over, when a turn-over comes
  // within the margin or the better turn-over fails the test or is a duplicate. The refined poses of the
  // turn-overs are appended to *refined_X_SO (for the caller to settle). Counts turn_overs_tested and turned_over,
  // adds its time to result->turn_over_s.
  std::optional<InstanceCandidate> Run(InstanceCandidate best, std::vector<Eigen::Isometry3d>* refined_X_SO,
                                       DetectionResult* result) const;

 private:
  struct Scored {
    IcpResult icp;  // the refined turned pose icp.X_SO
    PixelFit fit;
    std::vector<Eigen::Vector3f> in_view_S;  // its predicted-visible points in the image (S)
    int evidence() const { return fit.explained - fit.contradicted; }
  };
  // The turns X_OO' to try: the part's turn-overs, and the half and quarter turns about the principal axes of the
  // explained refine points (indices) through their centroid that are not symmetries of the part (the look-alike
  // of a part seen in part: the turn maps what the view shows onto itself and swings the rest elsewhere).
  std::vector<Eigen::Isometry3d> Turns(const std::vector<int>& explained) const;
  // X_SO (whose evidence is `evidence`) turned by each of `turns` and refined, scored. Left out: those whose
  // unrefined evidence is below turn_over_refine_share of X_SO's (not worth an ICP), those ICP or the search box
  // refuse and those that slid back onto X_SO (or onto one listed before).
  std::vector<Scored> TurnedPoses(const Eigen::Isometry3d& X_SO, int evidence,
                                  const std::vector<Eigen::Isometry3d>& turns,
                                  std::vector<Eigen::Isometry3d>* refined_X_SO, DetectionResult* result) const;
  // Whether the view shows the same surface at two poses (the turn between them is invisible from here), given the
  // points each predicts visible in the image (FitAtOwnPixels' in_view_S: what the part would show alone, occlusion
  // by other parts not counted): at most turn_invisible_share of either's lie farther than the refine step (or the
  // tolerance) from every point of the other's.
  bool SameSurfaceSeen(const std::vector<Eigen::Vector3f>& a_S, const std::vector<Eigen::Vector3f>& b_S) const;
  // The refined turned pose put to the acceptance test and the overlap check, as a candidate in place of `best`.
  std::optional<InstanceCandidate> Candidate(const InstanceCandidate& best, IcpResult turned) const;

  const PartModel& model_;
  const SceneRangeImage& range_;
  const DetectionParams& params_;
  const PoseRefinement& refinement_;
  const PoseAcceptance& acceptance_;
  const InstanceClaims& claims_;
  const SameInstancePose& same_;
  float tolerance_m_;  // the acceptance test's inlier tolerance
};

}  // namespace binpick
