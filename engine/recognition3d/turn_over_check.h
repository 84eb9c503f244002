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
// test and the overlap check; when the runner-up comes within turn_over_margin of it (a share of the winner's explained
// + contradicted points), the view cannot tell them apart and the pose is refused: no grasp is offered on a part that
// may lie turned over. Off by default (DetectionParams::check_turn_overs: a part showing one face is refused).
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
