#pragma once
// The collision test of seed 000, section V: from every cloud point a ray AWAY from the sensor (from the sensor
// origin through the point, continuing beyond it); a ray that hits the posed body (gripper, or a held part) means
// the body would enter the occupied or the unknown space under the observed surface.
//
// RayCloud is prepared once per planning call: the points in W, their unit viewing directions, an angular index
// (a virtual pinhole grid around the mean viewing direction) that culls the points whose rays cannot reach a box,
// and per point the set of part instances that explain it (within a tolerance of the posed model surface).
// Per candidate the rays are moved into the moving body's frame K (the body's Embree scene never moves; K = T for
// a gripper, K = O for a held part; B is the bin in DESIGN.md's table), culled against the
// bounds of each of the body's connected components, and cast; cost follows the points near the body, not the
// whole cloud.
// Organized clouds: a missing pixel (no return) whose neighbours have returns is filled, conservatively, with a
// ray along the mean of their directions starting at the nearest of their ranges (dropouts are unknown space);
// such a ray is explained by an instance when it passes through the instance's surface band (a grazing wall).
// Ownership: RayCloud owns copies of everything. Thread-safety: const methods may be called concurrently.

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/grasp/gripper_collision_model.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

struct RayCloudParams {
  // Angular cell of the index, in tangent units of the virtual pinhole (1 / focal length in pixels is one pixel).
  double cell_size = 0.006;
  // Organized clouds: fill missing pixels from valid neighbours within this many pixels (0 = no filling).
  int hole_fill_radius_px = 2;
};

// A point is "explained" by an instance when it lies within `tolerance_m` of its posed model surface; the test
// uses a voxel band of the model surface (voxel = tolerance / 3), so explained points lie within
// 1.29 x tolerance and every point within 0.71 x tolerance is explained. The default covers > 4 sigma of a
// 0.5 mm depth noise: a held part's own noisy points must not block its retreat.
struct InstanceLabelParams {
  double tolerance_m = 0.003;
  // The held part's own points (RayCloud::HeldBy; the retreat, where the picked part leaves with the gripper):
  // within this wider tolerance of the instance (>= tolerance_m; same voxel band, so every point within
  // held_tolerance_m - 0.29 x tolerance_m, 3.6 mm by default, is held). Why wider: the held part's collision
  // model is inflated by GraspPlannerParams::held_part_margin_m (3 mm) and a recognised pose is off by 1-3 mm
  // in the plane of a flat part (the demo bin: 2-3 mm), so the part's own points along the edge it is shifted
  // away from fall outside tolerance_m yet inside the inflated held part, and the lift "collides" with the
  // part itself at its first step. A neighbour's points this close to the picked part are not obstacles of the
  // lift either, except a neighbour thinner than this lying on it (the same holds, at 3 mm, for tolerance_m).
  double held_tolerance_m = 0.0045;
  int64_t max_voxels = 8'000'000;  // the voxel size grows beyond this (very large parts)
};

class RayCloud {
 public:
  static constexpr int kMaxLabelledInstances = 64;  // instances beyond this explain no point (conservative)

  // cloud_W: points in W (non-finite points are skipped); p_WS: the sensor origin in W.
  // InvalidArgument for a non-finite sensor origin, a non-positive cell size, or a point at the sensor origin.
  static absl::StatusOr<RayCloud> Build(const PointCloud& cloud_W, const Eigen::Vector3d& p_WS,
                                        const RayCloudParams& params = {});

  // Marks the points explained by each instance of one part (mesh_O, metres) posed at X_WO[i]; instance i is
  // the index in X_WO; and the points each would take along when held (params.held_tolerance_m). Replaces
  // earlier labels. InvalidArgument for an empty mesh or a bad tolerance (held_tolerance_m < tolerance_m).
  absl::Status LabelInstances(const TriangleMesh& mesh_O, const std::vector<Eigen::Isometry3d>& X_WO,
                              const InstanceLabelParams& params = {});

  // Indices of the points whose ray may reach box_K (in a frame K) posed at X_WK (a superset; exact: none is missed).
  void PointsWhoseRaysMayReach(const Eigen::AlignedBox3d& box_K, const Eigen::Isometry3d& X_WK,
                               std::vector<int32_t>* indices) const;
  // The same set, appended to `indices`, skipping the index cells whose nearest point is beyond the box's
  // farthest corner (a ray starts at its point, so it cannot reach a box that lies entirely nearer the sensor).
  void AppendPointsWhoseRaysMayReach(const Eigen::AlignedBox3f& box_K, const Eigen::Isometry3d& X_WK,
                                     std::vector<int32_t>* indices) const;
  // Calls visit(i) for the same set, in index order; stops early (returns false) when visit returns false.
  template <typename Visit>
  bool ForEachPointWhoseRayMayReach(const Eigen::AlignedBox3f& box_K, const Eigen::Isometry3d& X_WK,
                                    Visit&& visit) const;

  size_t size() const { return points_W_.size(); }
  int num_filled_points() const { return num_filled_; }
  const Eigen::Vector3f& point_W(int32_t i) const { return points_W_[i]; }
  const Eigen::Vector3f& direction_W(int32_t i) const { return directions_W_[i]; }
  float range_m(int32_t i) const { return ranges_[i]; }
  // True when point i is explained by instance `instance` (false for instance >= kMaxLabelledInstances).
  bool ExplainedBy(int32_t i, int instance) const {
    return instance >= 0 && instance < kMaxLabelledInstances && ((labels_[i] >> instance) & 1u);
  }
  // True when point i belongs to instance `instance` once it is lifted away (see InstanceLabelParams); every
  // point explained by it is held by it too.
  bool HeldBy(int32_t i, int instance) const {
    return instance >= 0 && instance < kMaxLabelledInstances && ((held_labels_[i] >> instance) & 1u);
  }
  int64_t num_explained_by(int instance) const;
  const Eigen::Vector3d& p_WS() const { return p_WS_; }

 private:
  RayCloud() = default;
  Eigen::Vector3d p_WS_ = Eigen::Vector3d::Zero();
  // Points sorted by index cell (better locality); sensor-relative data in float.
  std::vector<Eigen::Vector3f> points_W_;
  std::vector<Eigen::Vector3f> directions_W_;  // unit, from the sensor through the point
  std::vector<float> ranges_;                   // |p - sensor| (metres)
  std::vector<uint64_t> labels_;
  std::vector<uint64_t> held_labels_;  // a superset of labels_ (held_tolerance_m)
  std::vector<uint8_t> filled_;  // 1 for a ray made up for a missing pixel
  int num_filled_ = 0;
  // Angular index: axis, basis, grid of cells over (u, v) = (d.e1 / d.a, d.e2 / d.a).
  Eigen::Vector3d axis_W_ = Eigen::Vector3d::UnitZ(), e1_W_ = Eigen::Vector3d::UnitX(), e2_W_ = Eigen::Vector3d::UnitY();
  double u_min_ = 0.0, v_min_ = 0.0, cell_ = 1.0;
  int cols_ = 0, rows_ = 0;
  std::vector<int32_t> cell_start_;   // rows * cols + 1 offsets into the sorted points
  std::vector<float> cell_min_range_; // rows * cols: range of the nearest point of each cell (+inf when empty)
  std::vector<int32_t> wide_points_;  // points too far off the axis for the grid: always returned

  // The index query of a box: the cells [c0, c1] x [r0, r1] (all points when `all`) and the range limit.
  struct CellWindow {
    bool empty = true, all = false;
    int c0 = 0, c1 = -1, r0 = 0, r1 = -1;
    float r_limit = 0.0f;
  };
  CellWindow WindowOf(const Eigen::AlignedBox3d& box_K, const Eigen::Isometry3d& X_WK) const;
  template <typename Visit>
  bool ForEachInWindow(const CellWindow& win, Visit&& visit) const;
};

template <typename Visit>
bool RayCloud::ForEachPointWhoseRayMayReach(const Eigen::AlignedBox3f& box_K, const Eigen::Isometry3d& X_WK,
                                            Visit&& visit) const {
  return ForEachInWindow(WindowOf(box_K.cast<double>(), X_WK), visit);
}

template <typename Visit>
bool RayCloud::ForEachInWindow(const CellWindow& win, Visit&& visit) const {
  if (win.empty) return true;
  if (win.all) {
    for (int32_t i = 0; i < static_cast<int32_t>(ranges_.size()); ++i) {
      if (ranges_[i] <= win.r_limit && !visit(i)) return false;
    }
    return true;
  }
  for (int row = win.r0; row <= win.r1; ++row) {
    for (int cell = row * cols_ + win.c0; cell <= row * cols_ + win.c1; ++cell) {
      if (cell_min_range_[cell] > win.r_limit) continue;
      for (int32_t i = cell_start_[cell]; i < cell_start_[cell + 1]; ++i) {
        if (ranges_[i] <= win.r_limit && !visit(i)) return false;
      }
    }
  }
  for (int32_t i : wide_points_) {
    if (ranges_[i] <= win.r_limit && !visit(i)) return false;
  }
  return true;
}

// How rays are culled before they are cast (the benchmark compares them; results are identical).
enum class RayCulling {
  kNone,                // every ray is cast against the body's scene
  kBounds,              // rays that miss the body's bounds (slab test in K) are not cast
  kAngularIndexBounds,  // the angular index first, then the bounds: cost follows the points near the body
  // Per connected component of the body and per level: the angular index for each component's box (cells
  // whose nearest point lies beyond the box skipped), then the slab test against the component boxes; the
  // collision mesh is tested first (a collision skips the shells: clearance 0), then the clearance shells from
  // the innermost out, each with its own (larger) boxes, until one is touched (the shells are nested, as the
  // other modes assume too). Rays in the empty space between the fingers, or near the body but clear of its
  // tight bounds, are never cast. Hand-written culling in front of Embree (which still answers every cast ray):
  // measured, the queries against the loose union box and all shells were the cost (grasp_planning_bench,
  // 1440 candidates: 2.7M Embree queries with kAngularIndexBounds, 1.5k with this).
  kComponentBounds,
};

struct CloudRayTestOptions {
  int picked_instance = -1;         // its explained points are not collisions inside the body's contact zones
  bool exclude_all_picked = false;  // retreat: the held part leaves with the body; none of its points (HeldBy) count
  // A suction cup resting on a face: points beyond the plane {p : normal_W . p = offset_W} (normal_W . p_W >
  // offset_W; normal into the part) are not collisions. The cup never goes below the face it lands on (approach
  // down to it, retreat up from it), and a ray starts at its point and runs away from the sensor, which sees the
  // face, so it stays beyond the plane: only the margin and the lip's press into the face reach there.
  bool ignore_beyond_plane = false;
  Eigen::Vector3f plane_normal_W = Eigen::Vector3f::UnitZ();
  float plane_offset_W = 0.0f;
  bool stop_at_first_hit = true;
  bool measure_clearance = true;    // uses the body's clearance shells
  RayCulling culling = RayCulling::kComponentBounds;
};

struct CloudRayTestResult {
  int hits = 0;  // rays that hit the inflated collision mesh (0 = clear)
  // Lower bound of the distance between the margin-inflated body and the nearest ray (metres): 0 on a hit, the
  // largest clearance level whose shell no ray touches, +infinity when even the outermost shell is clear
  // (or clearance is not measured: then 0 on a hit, +infinity otherwise).
  double clearance_m = 0.0;
  int64_t points_total = 0;     // points in the cloud
  int64_t points_culled = 0;    // not cast: the index or the bounds show they cannot reach the body
  int64_t points_excluded = 0;  // explained by the picked instance where the body is meant to touch it
  int64_t rays_cast = 0;        // Embree queries made (all shells included)
  bool collides() const { return hits > 0; }
};

// Tests `body` posed at X_WK (K = the moving body's frame: T for a gripper, O for a held part) against the cloud.
CloudRayTestResult TestBodyAgainstCloud(const GripperCollisionModel& body, const RayCloud& cloud,
                                        const Eigen::Isometry3d& X_WK, const CloudRayTestOptions& options = {});

// Distance from p to the triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5), metres.
double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c);

}  // namespace binpick
