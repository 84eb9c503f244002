#pragma once
// The 2D path's gripper footprint (issue 17): where the gripper comes down to the height of the parts on the belt,
// as a polygon in the TCP frame's XY plane, and the check that, at a grasp X_WT, it covers no foreground of the
// image but the grasped part itself (a touching neighbour, an unknown object). Frames: T TCP (+Z_T the approach,
// down), W world with the belt plane, I image px. Free functions; thread-safe; deterministic.

#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "engine/mesh/triangle_mesh.h"

namespace binpick {

// How far above the TCP the gripper's geometry counts for the footprint (metres): what lies higher passes over
// flat parts lying on the belt.
inline constexpr double kBeltFootprintSlabM = 0.03;

// The convex hull in T's XY plane (metres) of the collision mesh (in T) cut to z_T >= -slab_m: its vertices there
// and the points where its edges cross z_T = -slab_m. Empty when no geometry lies in the slab.
std::vector<cv::Point2d> BeltGripperFootprintT(const TriangleMesh& collision_mesh_T, double slab_m);

// What the footprint covers at X_WT.
struct FootprintHit {
  int foreground_px = 0;   // foreground pixels under the footprint outside the grasped part (and its margin)
  cv::Point2d centre_I;    // the footprint's centre, px
};

// The foreground pixels under footprint_T posed at X_WT (its XY projected on the belt plane, mapped into the image
// through H_WI^-1, grown by grow_px) that do not belong to the grasped part: its outline own_outline_W (W,
// metres) filled and grown by margin_px. foreground_roi: CV_8UC1 in the px of `roi` (the detector's mask).
// others_outline_W: outlines (W) of other parts found, whose pixels (grown by margin_px) are not counted either:
// the caller checks those parts by FootprintGapM, which the threshold's rim and the pixel grid do not blur.
FootprintHit FootprintForeground(const std::vector<cv::Point2d>& footprint_T, const Eigen::Isometry3d& X_WT,
                                 const std::vector<cv::Point2d>& own_outline_W, const cv::Mat& foreground_roi,
                                 const cv::Rect& roi, const cv::Matx33d& H_WI, int margin_px, int grow_px,
                                 const std::vector<std::vector<cv::Point2d>>& others_outline_W = {});

// footprint_T posed at X_WT, its XY on the belt plane (W, metres).
std::vector<cv::Point2d> FootprintW(const std::vector<cv::Point2d>& footprint_T, const Eigen::Isometry3d& X_WT);

// The distance (metres) between a footprint and a part's outline (two simple polygons in W), 0 when their edges
// cross or one contains the other.
double FootprintGapM(const std::vector<cv::Point2d>& footprint_W, const std::vector<cv::Point2d>& outline_W);

}  // namespace binpick
