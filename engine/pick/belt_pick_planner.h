#pragma once
// The 2D pick (seed 001): flat parts on a belt in a gray image. The planar detector finds the parts (pose in the
// image and, through the cell's homography H_WI, on the belt plane), each becomes X_WO on the plane
// (PlanarPose), every grasp point of every part gives a ranked candidate X_WT = X_WO * X_OG * X_GT, and the belt
// filter refuses tilted and recently failed grasps (engine/pick/belt_grasp_filter.h). Every grasp is independent of
// the other parts (they lie apart). Status: GRASPS_FOUND with a grasp; NOT_PICKABLE with parts but no grasp, or
// with part-like foreground that is not a pickable part (a part cut by the border, touching or overlapping parts,
// a part-sized unknown object: each such blob is a rejection with its reason); POOR_IMAGE when the image is too
// dark or flat to tell; else NO_PARTS (nothing part-like: glare and small debris only).
// Stages marked on the clock: detect (with detect.normalise/threshold/contours/match), grasps, debug_png.
// Free functions; thread-safe (the detector is shared read-only); deterministic.

#include "absl/status/statusor.h"
#include "engine/pick/pick_request.h"
#include "engine/pick/pick_result.h"
#include "engine/pick/pick_stage_clock.h"
#include "engine/recognition2d/planar_part_detector.h"

namespace binpick {

// Parts reported at most when the request leaves the number open.
inline constexpr int kDefaultBeltDetections = 8;

// The detector parameters a 2D pick needs for the cell's ROI (empty = whole image), a part that may lie on either
// face (two_sided) and PickOptions::max_detections (0 = kDefaultBeltDetections). The caller builds (and caches)
// the PlanarPartDetector with them and passes it in PickPart::detector.
PlanarDetectionParams PlanarDetectionParamsForPick(const cv::Rect& roi_px, bool two_sided, int max_detections);

// The verdict of a 2D pick (see the file comment).
PickStatus BeltPickStatus(bool has_grasps, bool has_parts, ImageVerdict verdict);

// The 2D pick of `request` (scene.gray, part.detector and a cell required: InvalidArgument otherwise). Errors of the
// detector as it reports them; DeadlineExceeded when the clock's deadline passes between stages.
absl::StatusOr<PickResult> PlanBeltPicks(const PickRequest& request, PickStageClock* clock);

}  // namespace binpick
