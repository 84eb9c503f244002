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

}  // namespace binpick
