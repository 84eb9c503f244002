#pragma once
// Debris on the synthetic conveyor belt (issue 17): specks (discs 0.6..1.5 mm in radius) and threads (bent strips
// 0.4..1.0 mm wide, 6..25 mm long) of bright lint or shavings, half of them touching a part's outline and sticking
// out of it, the rest on the free belt; and dark dirt specks lying on the parts. Sizes are drawn in the robot
// plane W (metres) and the pieces projected into the image I through the inverse of H_WI. Free function;
// thread-safe; deterministic for a given generator state.

#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "engine/sim/conveyor_part_placement.h"

namespace binpick {

// How much debris one image shows.
struct ConveyorDebrisParams {
  int specks = 0;    // bright specks: every second one touches a part (if any), the others lie on the free belt
  int threads = 0;   // bright threads: the same
  int dirt = 0;      // dark specks on the parts (none without parts)
};

// One piece of debris: its polygons in the image (px; filled, united) and what it touches.
struct DebrisPiece {
  std::vector<std::vector<cv::Point2d>> polygons_I;
  bool dark = false;          // dirt (darker than the part) rather than lint (as bright as the part)
  int touches_part = -1;      // the part whose outline it starts on, -1 = none
};

// The debris of `params` around the placed parts on `belt` (px). Pieces that would leave the belt are dropped.
std::vector<DebrisPiece> MakeConveyorDebris(const std::vector<PlacedConveyorPart>& parts,
                                            const ConveyorDebrisParams& params, const cv::Rect& belt,
                                            const cv::Matx33d& H_WI, std::mt19937& rng);

}  // namespace binpick
