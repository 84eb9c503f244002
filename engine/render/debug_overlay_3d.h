#pragma once
// Debug picture of a 3D pick: the scene's depth colour-mapped (TURBO, near = red, far = blue, no
// return = black), every detected instance outlined by the silhouette of its posed part mesh, the top grasps with
// their rank, the approach (projected arrow from the pre-grasp pose to the grasp; a crossed circle where the
// approach points straight into the picture) and the gripper's footprint (silhouette of the posed gripper mesh),
// and the rejected candidates as faint crosses (their reasons are in the reply, and on the cell page, not on the
// picture). Labels are placed where they overlap neither each other nor the caption and legend, with a leader line
// when they had to move away from what they name. Everything is drawn in the sensor frame S. Free functions;
// thread-safe.
//
// The view: a depth image's own pinhole (organized cloud of the camera's size); for another organized cloud the
// pinhole fitted to its points (least squares of u = fx x/z + cx, v = fy y/z + cy over the grid); otherwise (an
// unorganized cloud, or a fit worse than 2 px RMS) an orthographic top view along S +Z. ZoomDebugView3d then
// crops either view to a region (the cell's bin), so the picture is spent on the bin, not the floor around it.

#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/cloud/pinhole_camera.h"
#include "engine/cloud/point_cloud.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/render/label_layout.h"

namespace binpick {

// How the picture maps points of S to pixels.
struct DebugView3d {
  enum class Kind { kPinhole, kOrthographicTop };
  Kind kind = Kind::kPinhole;
  PinholeCamera camera;                 // kPinhole (its size is the picture's)
  double x0_m = 0, y0_m = 0;            // kOrthographicTop: S (x, y) at the top-left pixel corner
  double metres_per_px = 1e-3;          // kOrthographicTop
  int width_px = 0, height_px = 0;      // picture size (both kinds)
  bool fitted = false;                  // kPinhole fitted to an organized cloud (no intrinsics were given)
  // kPinhole over an organized cloud of grid_width_px x grid_height_px (the sensor's own pixels): picture pixel
  // (u, v) shows grid pixel (grid_u0_px + u / grid_zoom, grid_v0_px + v / grid_zoom). 0 x 0: no such grid.
  double grid_u0_px = 0, grid_v0_px = 0, grid_zoom = 1;
  int grid_width_px = 0, grid_height_px = 0;

  // False for points behind or too close to the pinhole.
  bool Visible(const Eigen::Vector3d& p_S) const { return kind == Kind::kOrthographicTop || p_S.z() > 1e-3; }
  Eigen::Vector2d Project(const Eigen::Vector3d& p_S) const;
};

// Chooses the view for cloud_S (see the header comment). `camera` may be null (no intrinsics known).
// InvalidArgument for a cloud without a finite point.
absl::StatusOr<DebugView3d> ChooseDebugView3d(const PointCloud& cloud_S, const PinholeCamera* camera);

// `view` zoomed, at the same picture size and aspect, onto the region spanned by the points `region_S` (e.g. the
// corners of the cell's bin) plus `margin_px` on each side; the zoom is at most `max_zoom` and never below 1 (a
// region larger than the picture leaves the view as it is, as do points behind the pinhole).
DebugView3d ZoomDebugView3d(const DebugView3d& view, const std::vector<Eigen::Vector3d>& region_S,
                            int margin_px = 10, double max_zoom = 4.0);

struct DebugOverlay3d {
  struct Instance {
    int id = 0;
    Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
    double score = 0.0;
  };
  struct Grasp {
    int rank = 0;
    int detection_id = 0;
    Eigen::Isometry3d X_ST = Eigen::Isometry3d::Identity();  // TCP at the grasp; +Z_T is the approach
    std::string label;                                         // grasp point name
  };
  struct Rejected {
    int detection_id = -1;
    Eigen::Isometry3d X_ST = Eigen::Isometry3d::Identity();
    std::string reason;  // short: "tilt", "cloud", "bin", ...
  };
  const TriangleMesh* part_mesh_O = nullptr;     // outlines (required to draw them)
  const TriangleMesh* gripper_mesh_T = nullptr;  // footprints (optional), in T
  double approach_distance_m = 0.05;             // pre-grasp = X_ST * translation(0, 0, -approach_distance_m)
  int max_grasps = 5;                            // grasps drawn (best first)
  std::vector<Instance> instances;
  std::vector<Grasp> grasps;                     // rank order
  std::vector<Rejected> rejected;
  std::string caption;                           // first line, top left
};

// Outline colour of the instances (BGR): magenta does not occur in the TURBO colour map.
inline const cv::Scalar kDebugOverlay3dOutlineBgr(255, 0, 255);

// The annotated picture (CV_8UC3, view.height_px x view.width_px). `layout` (may be null) receives the layout.
absl::StatusOr<cv::Mat> RenderDebugOverlay3d(const PointCloud& cloud_S, const DebugView3d& view,
                                            const DebugOverlay3d& overlay, DebugLabelLayout* layout = nullptr);
// The same as PNG bytes.
absl::StatusOr<std::string> RenderDebugOverlay3dPng(const PointCloud& cloud_S, const DebugView3d& view,
                                                   const DebugOverlay3d& overlay);

}  // namespace binpick
