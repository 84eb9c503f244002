#pragma once
// PartModel: the voting model of one rigid part (Drost et al. 2010, "Model globally, match locally"), built once from
// the part's mesh in its own frame O and then shared read-only by every request for that part revision.
// It holds: area-weighted surface samples with outward normals, subsampled at a step relative to the part diameter
// (the voting points); a denser subsample for ICP and verification; the point pair features (distance + 3 angles)
// of all ordered pairs of voting points within the diameter, quantized into a dense table (a perfect hash: one
// array offset per feature cell, O(1) look-up); per-view visibility of the verification points (precomputed
// orthographic z-buffers from directions around the part) for the acceptance test; the part's symmetry; and its
// turn-overs (half and quarter turns that are not symmetries).
// Ownership: Build returns a shared_ptr to an immutable model. Thread-safety: all const methods are thread-safe.

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/common/stop_check.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

// Rotational symmetry of a part about an axis through point_O with direction axis_O (O frame, metres).
struct PartSymmetry {
  enum class Kind { kNone = 0, kDiscrete = 1, kContinuous = 2 };
  Kind kind = Kind::kNone;
  int order = 1;                                      // kDiscrete: N of the N-fold symmetry (>= 2)
  Eigen::Vector3d axis_O = Eigen::Vector3d::UnitZ();  // unit direction of the symmetry axis
  // A point on the axis (metres). PartModel::Build moves it along the axis to the point nearest the part's centre
  // (kNone: the centre), where SymmetricPoseDistance measures translations.
  Eigen::Vector3d point_O = Eigen::Vector3d::Zero();

  // The symmetry group's rotations as poses X_OO' (kNone: identity only; kDiscrete: N; kContinuous: `samples`
  // rotations about the axis, a discretisation used where a finite set is needed, e.g. ADD-S).
  std::vector<Eigen::Isometry3d> Elements(int continuous_samples = 36) const;
};

// Distance between two poses X_SO of a part that respects its symmetry: translation of the symmetry-invariant
// reference point (the axis point, metres) and the smallest rotation angle (radians) between X_SO1 and any
// symmetric equivalent of X_SO2 (kContinuous: the angle between the two axis directions).
struct PoseDistance {
  double translation_m = 0.0;
  double rotation_rad = 0.0;
};
PoseDistance SymmetricPoseDistance(const Eigen::Isometry3d& X_SO1, const Eigen::Isometry3d& X_SO2,
                                   const PartSymmetry& symmetry);

struct PartModelParams {
  double sampling_step_rel = 0.04;   // voting point spacing, relative to the part diameter
  double refine_step_rel = 0.02;     // ICP / verification point spacing, relative to the diameter
  // Quantisation of the three feature angles over [0, pi]: 31 bins of 5.8 degrees. Odd, so that 90 degrees (every
  // edge of a box-like part) falls in the middle of a bin, not on a border where noise splits it in two.
  int angle_bins = 31;
  int rotation_bins = 30;            // quantisation of the rotation angle alpha over [-pi, pi) (12 degrees)
  double normal_merge_angle_rad = 0.5236;  // subsampling keeps two points closer than a step if normals differ more
  // Sample normals are interpolated across mesh edges flatter than this (a tessellated cylinder or a scanned
  // freeform mesh gets its smooth surface normal); sharper edges stay sharp. 0 = flat face normals.
  double crease_angle_rad = 0.5236;
  int visibility_views = 162;        // view directions for precomputed self-occlusion (icosphere-like spiral)
  // The most populated share of the used feature cells is "common" (pairs on one flat face, seen everywhere in a
  // scene of planes); voting may skip them (VotingParams::common_share_to_vote).
  double common_feature_share = 0.01;
  uint32_t seed = 1;                 // surface sampling
  PartSymmetry symmetry;
  // Find the part's symmetries and turn-overs from the mesh (turn_overs_O, IsSymmetryTurn), which the detector's
  // turn-over check needs (DetectionParams::check_turn_overs, off by default); costs model build time (0.3-1.5 s).
  bool find_turn_overs = false;
};

// One entry of the feature table: the ordered model pair (i, j) of voting points with rotation angle alpha_m of
// the pair about the x-axis of point i's local frame.
struct ModelPairEntry {
  uint16_t i;        // reference voting point
  uint16_t padding;  // keeps the entry at 8 bytes
  float alpha_m;     // radians in [-pi, pi)
};

class PartModel {
 public:
  // Samples, subsamples and hashes `mesh_O` (metres, outward CCW triangles). InvalidArgument for an empty,
  // non-finite or zero-area mesh, bad indices, or out-of-range params (e.g. more than 65535 voting points).
  // `stop` is asked between the stages and every few hundred rows of the pair table and views of the visibility:
  // the build returns its status when it is not OK (a caller's deadline or cancellation).
  static absl::StatusOr<std::shared_ptr<const PartModel>> Build(const TriangleMesh& mesh_O,
                                                                const PartModelParams& params = {},
                                                                const StopCheck& stop = {});

  // Part diameter (metres): the largest distance between two surface samples.
  double diameter_m() const { return diameter_m_; }
  double sampling_step_m() const { return sampling_step_m_; }
  double distance_step_m() const { return distance_step_m_; }
  const PartModelParams& params() const { return params_; }
  const PartSymmetry& symmetry() const { return params_.symmetry; }
  // Centre of the samples' bounding box (O, metres).
  const Eigen::Vector3f& centre_O() const { return centre_O_; }

  // Voting points (O, metres) and unit outward normals.
  const std::vector<Eigen::Vector3f>& points_O() const { return points_O_; }
  const std::vector<Eigen::Vector3f>& normals_O() const { return normals_O_; }
  // Denser points (O) with normals used by ICP and verification.
  const std::vector<Eigen::Vector3f>& refine_points_O() const { return refine_points_O_; }
  const std::vector<Eigen::Vector3f>& refine_normals_O() const { return refine_normals_O_; }

  // X_LO for voting point i: the local frame L in which point i is the origin and its normal is +x.
  const Eigen::Isometry3f& X_LO(int i) const { return X_LO_[i]; }

  // Point pair feature of (p1, n1) -> (p2, n2) in continuous bin units: f[0] = |d| / distance step,
  // f[1..3] = angle(n1, d), angle(n2, d), angle(n1, n2) / angle step. False for coincident points.
  bool PairFeatureBins(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                       const Eigen::Vector3f& n2, float f[4]) const;
  // Key of the feature cell with integer bins, or -1 when outside the table (distance beyond the diameter).
  int64_t FeatureKey(int d_bin, int a1_bin, int a2_bin, int a3_bin) const;
  int num_distance_bins() const { return num_distance_bins_; }
  int angle_bins() const { return params_.angle_bins; }
  // Entries [begin, end) for a key (O(1)).
  const ModelPairEntry* EntriesBegin(int64_t key) const { return entries_.data() + offsets_[key]; }
  const ModelPairEntry* EntriesEnd(int64_t key) const { return entries_.data() + offsets_[key + 1]; }
  int64_t num_keys() const { return static_cast<int64_t>(offsets_.size()) - 1; }
  // Cells with at least this many entries are common (see PartModelParams::common_feature_share); 0 = none.
  uint32_t common_cell_min_entries() const { return common_cell_min_entries_; }

  // Visibility: index of the precomputed view whose direction (unit, O frame, from the part toward the sensor)
  // is nearest to `toward_sensor_O`, and whether refine point k is visible (front-facing, not self-occluded)
  // from that view.
  int NearestView(const Eigen::Vector3f& toward_sensor_O) const;
  bool RefinePointVisible(int view, int k) const {
    return (visibility_[static_cast<size_t>(view) * visibility_words_ + (k >> 6)] >> (k & 63)) & 1u;
  }

  // The part's turn-overs X_OO' (FindTurnOvers: half and quarter turns about its principal axes that are not
  // symmetries of its outer
  // surface), less any its declared symmetry has; a detection is checked against each (TurnOverCheck). Empty unless
  // built with PartModelParams::find_turn_overs.
  const std::vector<Eigen::Isometry3d>& turn_overs_O() const { return turn_overs_O_; }
  // Whether the turn X_OO' is one of the part's symmetries (found from the mesh, FindPartSymmetries; declared; or a
  // turn-over candidate that maps the outer surface, the refine points some view sees, onto itself):
  // rotation within 5 deg of an element's and the centre moved within 5 % of the diameter of where it moves it.
  bool IsSymmetryTurn(const Eigen::Isometry3d& X_OO) const;

  // Build report.
  int64_t num_pairs() const { return static_cast<int64_t>(entries_.size()); }
  int64_t memory_bytes() const;
  double build_seconds() const { return build_seconds_; }

 private:
  PartModel() = default;

  PartModelParams params_;
  double diameter_m_ = 0.0;
  double sampling_step_m_ = 0.0;
  double distance_step_m_ = 0.0;
  Eigen::Vector3f centre_O_ = Eigen::Vector3f::Zero();
  std::vector<Eigen::Vector3f> points_O_, normals_O_;
  std::vector<Eigen::Vector3f> refine_points_O_, refine_normals_O_;
  std::vector<Eigen::Isometry3f> X_LO_;
  std::vector<Eigen::Isometry3d> turn_overs_O_;
  std::vector<Eigen::Isometry3d> symmetry_elements_O_;  // found from the mesh and declared
  int num_distance_bins_ = 0;
  uint32_t common_cell_min_entries_ = 0;
  std::vector<uint32_t> offsets_;        // CSR over feature keys, size num_keys + 1
  std::vector<ModelPairEntry> entries_;  // sorted by key
  std::vector<Eigen::Vector3f> view_dirs_O_;
  std::vector<uint64_t> visibility_;     // views x visibility_words_ bits
  size_t visibility_words_ = 0;
  double build_seconds_ = 0.0;
};

// Pair feature helpers shared by model build and scene voting.
// Local frame of an oriented point (p, n): X_LP maps p to the origin and n to +x.
Eigen::Isometry3f LocalFrameOf(const Eigen::Vector3f& p, const Eigen::Vector3f& n);
// Angle of point q (already in the local frame of its reference point) about +x, radians in [-pi, pi]:
// rotating by R_x(alpha_s - alpha_m) maps the model pair's second point onto the scene pair's half-plane.
inline float PairAngle(const Eigen::Vector3f& q_L) { return std::atan2(q_L.z(), q_L.y()); }

}  // namespace binpick
