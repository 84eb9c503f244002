#pragma once
// Placement of flat parts on the synthetic conveyor belt: random positions and yaws in the robot plane W, outlines
// projected into the image I through the inverse of the image -> plane homography H_WI, kept on the belt and apart
// from each other. Metres and radians in W, pixels in I. Free function; thread-safe; deterministic for a given
// generator state.

#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/calibration/homography.h"
#include "engine/sim/planar_part_shapes.h"

namespace binpick {

// Ground truth of one part on the belt.
struct SyntheticPartTruth {
  PlanePose2d pose_W;   // X_WO in the robot plane (metres, radians)
  ImagePose2d pose_I;   // O and the direction of +X_O in the image (px, radians from +u towards +v)
  bool mirrored = false;
  // The belt conditions of issue 17 (all false / no neighbour for parts placed apart):
  bool cut_by_border = false;  // part of the outline lies outside the image
  bool overlapped = false;     // lies partly on another part or under one
  bool on_top = false;         // overlapped, and the upper one
  int neighbour = -1;          // the part of its touching or overlapping pair (index into the image's parts)
  double gap_to_neighbour_m = -1.0;  // outline distance to that neighbour (0 = in contact or overlapping)
  std::vector<cv::Point2d> outline_W;  // the outer ring in W (metres)
  // Whether a grasp on it may be offered: in full view and lying on nothing and under nothing. (Whether the
  // gripper's footprint is clear of a touching neighbour depends on the gripper; the evaluation checks it.)
  bool pickable() const { return !cut_by_border && !overlapped; }
};

// The belt conditions of one image besides the parts placed apart.
struct ConveyorConditions {
  int touching_pairs = 0;      // pairs lying side by side, outlines 0..max_touch_gap_m apart
  double max_touch_gap_m = 0.002;
  bool contact = false;        // touching pairs with gap 0 (in contact) instead of a random gap
  int overlapping_pairs = 0;   // pairs where one lies partly on the other
  int cut_parts = 0;           // parts cut by the image's left or right border (the belt runs along u)
};

// A part placed on the belt: its truth, its outline in the image and the disc around it that keeps others away.
struct PlacedConveyorPart {
  SyntheticPartTruth truth;
  std::vector<std::vector<cv::Point2d>> rings_I;  // the shape's rings, px
  cv::Point2d centre_I;                           // centre of the outline's bounding box, px
  double radius_px = 0.0;                         // half its diagonal
};

// Places num_parts copies of `shape` (mirrored at random when allow_mirrored and the shape is chiral) inside `belt`
// (px, a 4 px margin), each disc 4 px clear of the others, drawing from `rng` (up to 200 tries per part).
// InvalidArgument when a part cannot be placed.
absl::StatusOr<std::vector<PlacedConveyorPart>> PlaceConveyorParts(const PlanarShape& shape, int num_parts,
                                                                   bool allow_mirrored, const cv::Rect& belt,
                                                                   const cv::Matx33d& H_WI, std::mt19937& rng);

// Adds the parts of `conditions` to *placed (parts already on the belt, kept clear of): touching pairs (a random
// partner yaw and direction, moved out until the outlines are the drawn gap apart, found by bisection to within
// 0.01 mm), overlapping pairs (the partner 60..90 % of the way in to contact; the partner lies on top), parts cut
// by the left or right image border (20..80 % of the outline's width inside). Sets the truths' condition fields.
// InvalidArgument when a part cannot be placed in 200 tries.
absl::Status PlaceConveyorConditions(const PlanarShape& shape, const ConveyorConditions& conditions,
                                     bool allow_mirrored, const cv::Rect& belt, const cv::Matx33d& H_WI,
                                     std::mt19937& rng, std::vector<PlacedConveyorPart>* placed);

// The outer ring of `shape` at pose_W (mirrored about X_O when `mirrored`), in W.
std::vector<cv::Point2d> ShapeOutlineW(const PlanarShape& shape, const PlanePose2d& pose_W, bool mirrored);

}  // namespace binpick
