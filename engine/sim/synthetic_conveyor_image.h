#pragma once
// Synthetic 640 x 480 gray camera images of flat parts on a conveyor belt, for tests, benchmarks and demos of the
// 2D pick path (seed 001's experiment: 4, 3, 2 or 1 fluorescent lamps during the day, at noon or at night).
// Parts are placed in the robot plane W and projected into the image through the inverse of the image -> plane
// homography H_WI, so the image shows the same perspective as the calibrated camera. Free function; thread-safe;
// deterministic for a given seed.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/calibration/homography.h"
#include "engine/sim/conveyor_debris.h"
#include "engine/sim/conveyor_part_placement.h"
#include "engine/sim/planar_part_shapes.h"

namespace binpick {

// The daylight of seed 001's experiment (none at night).
enum class TimeOfDay { kDay = 0, kNoon = 1, kNight = 2 };
// "day", "noon" or "night".
const char* TimeOfDayName(TimeOfDay time);

// What one conveyor image shows and under which light.
struct SyntheticConveyorParams {
  cv::Size size_px{640, 480};
  cv::Matx33d H_WI = cv::Matx33d::eye();   // image px -> robot plane metres; identity = use SeedConveyorHomography()
  int lamps = 4;                           // fluorescent lamps on, 1..4
  TimeOfDay time_of_day = TimeOfDay::kDay;
  int num_parts = 1;                       // parts placed without overlap
  bool allow_mirrored = false;             // parts may lie on their other face (chiral shapes only)
  cv::Rect belt_px{0, 40, 640, 400};       // the belt; outside it are the bright side rails
  int belt_highlights = 3;                 // specular reflections of the lamps on the belt (kept off the parts)
  // Issue 17's belt conditions, placed after the num_parts parts with a generator of their own (seeded from the
  // image seed), so an image without conditions is the seed experiment's image bit for bit, and one with them
  // shows the same lighting and the same parts apart plus the conditions.
  ConveyorConditions conditions;           // touching / overlapping pairs, parts cut by the border
  ConveyorDebrisParams debris;             // specks, threads, dirt
};

// A rendered conveyor image with its ground truth.
struct SyntheticConveyorImage {
  cv::Mat gray;                            // CV_8UC1, size_px
  std::vector<SyntheticPartTruth> parts;   // ground truth, one per part (the num_parts apart first, then the
                                           // conditions' parts: pairs next to each other, then cut parts)
  std::vector<DebrisPiece> debris;         // the debris drawn
  cv::Rect belt_roi_px;                    // the ROI a cell would configure (the belt), px
};

// The seed's calibration as H_WI (px -> metres): cv::getPerspectiveTransform of Table III with the upper-left
// robot Y read as -188.2 mm (Table III prints -118.2, inconsistent with eq. (3); see homography_test.cc).
cv::Matx33d SeedConveyorHomography();

// Renders one image. InvalidArgument for lamps outside 1..4, a size below 64 x 64, a belt outside the image, a
// singular H_WI, or when the parts cannot be placed on the belt (too many / too large at this scale).
absl::StatusOr<SyntheticConveyorImage> RenderSyntheticConveyorImage(const PlanarShape& shape,
                                                                    const SyntheticConveyorParams& params,
                                                                    uint32_t seed);

}  // namespace binpick
