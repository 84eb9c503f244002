#pragma once
// The 2D path's neighbour filter (issue 17): of the grasps left by the tilt and failure filter, a grasp on a part
// lying on or under another is refused (OVERLAPPING_PARTS), one on a part lying against an unexplained object
// too (UNKNOWN_OBJECT), and a grasp whose gripper footprint (engine/pick/belt_gripper_footprint.h) covers
// foreground that is not the grasped part (a touching neighbour, an object beside it) is refused
// (FOOTPRINT_COLLISION): against the other parts found, by the distance of the footprint to their posed outlines
// (kNeighbourClearanceM; their thresholded pixels lose the blurred rim, and a neighbour's pixels next to the
// grasped part hide in its margin), against the rest of the foreground by its pixels (kFootprintHitPx). Without a
// gripper model the footprint is unknown: grasps on a part touching another are refused, parts alone in their blob keep
// theirs (as before). Free function; thread-safe; deterministic.

#include <string>
#include <vector>

#include "engine/grasp/grasp_candidates.h"
#include "engine/pick/pick_result.h"
#include "engine/recognition2d/planar_part_detector.h"

namespace binpick {

// Foreground pixels under a footprint (outside the grasped part) that make it a collision.
inline constexpr int kFootprintHitPx = 4;
// The least distance between a footprint and another part found (its posed outline), metres: the poses' error
// (<= 0.4 mm on the belt) and a pixel of the image (about 1 mm), so that a finger that truly touches a neighbour
// is never offered.
inline constexpr double kNeighbourClearanceM = 0.0015;

struct BeltNeighbourFilterResult {
  std::vector<GraspCandidate> kept;       // in the candidates' order
  std::vector<PickRejection> rejections;  // in the candidates' order
};

// Filters `candidates` (instances index found.detections) as described above. footprint_T: the gripper's
// footprint (empty: no gripper model). outline_O: the part's outline (PlanarPartDetector::outline_O).
BeltNeighbourFilterResult FilterBeltNeighbours(const std::vector<GraspCandidate>& candidates,
                                               const std::vector<GraspPointModel>& grasp_points,
                                               const PlanarDetectionResult& found,
                                               const std::vector<cv::Point2d>& outline_O,
                                               const std::vector<cv::Point2d>& footprint_T, const cv::Matx33d& H_WI);

// True when detection d shares its blob with another detection (they touch or overlap).
bool SharesBlob(const PlanarDetectionResult& found, int d);

}  // namespace binpick
