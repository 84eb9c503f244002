#pragma once
// The rotational symmetries of a rigid part found from its mesh, for scoring pose estimates (engine/sim/pose_metrics.h)
// and for the detector's turn-over check (the half and quarter turns that are not symmetries, FindTurnOvers): a
// pose turned by a true symmetry of the part is the same pose, a part turned end for end that only looks alike is
// not. Candidates are rotations about the part's principal axes through its area centroid (every rotational
// symmetry of a part maps its inertia tensor onto itself, so its axis is a principal axis; within a plane of equal
// principal moments every direction is tried at 1 deg steps): 2- to max_order-fold turns about each axis, and a
// continuous symmetry when turns of 1 rad and 0.3 rad both map the surface onto itself. A candidate is a symmetry
// when at most outlier_fraction of the samples of the part's outer surface (SampleOuterSurface: what a sensor can
// see; the faces inside the solid, such as the shared faces of two boxes appended into an L, are left out, as they
// are of the centroid and the principal axes), turned, lie farther than the tolerance from the unturned samples (a
// max-distance criterion in the spirit of BOP's MSSD, robust to the sampling). The group is
// closed under composition. Frames: O part; metres, radians. Free functions; thread-safe; deterministic.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/recognition3d/part_model.h"

namespace binpick {

struct SymmetrySearchParams {
  int surface_samples = 50000;    // area-weighted surface samples (fixed seed)
  double tolerance_rel = 0.005;   // of the bounding diagonal; at least 2 sample spacings
  double outlier_fraction = 0.001;
  int max_order = 8;              // n-fold turns tried, n = 2..max_order
  int continuous_samples = 360;   // a continuous symmetry is listed as this many turns (1 deg apart)
};

// The symmetry group of a part (O): its elements X_OO' (identity first) turn the part onto itself.
struct PartSymmetries {
  std::vector<Eigen::Isometry3d> elements{Eigen::Isometry3d::Identity()};
  std::optional<Eigen::Vector3d> continuous_axis_O;  // set when a continuous symmetry was found (then sampled)
  Eigen::Vector3d continuous_point_O = Eigen::Vector3d::Zero();  // a point on that axis
  Eigen::Vector3d centroid_O = Eigen::Vector3d::Zero();  // area centroid; every element fixes it
  std::string description = "none";                  // e.g. "continuous about (0.00 0.00 1.00)", "2-fold about ..."
};

// The turn X_OO' by angle_rad about the axis through point_O with direction axis_O (O, metres, radians).
Eigen::Isometry3d TurnAboutAxis(const Eigen::Vector3d& axis_O, const Eigen::Vector3d& point_O, double angle_rad);

// The angle of the rotation that takes X_OA's rotation to X_OB's (radians; the translations are not compared).
double RotationAngleBetween(const Eigen::Isometry3d& X_OA, const Eigen::Isometry3d& X_OB);

// Area-weighted surface samples of mesh_O (metres, O), `count` of them, from a fixed seed.
std::vector<Eigen::Vector3d> SampleMeshSurface(const TriangleMesh& mesh_O, int count);

// SampleMeshSurface's samples without those no sensor outside the part could see: a sample is kept when, from it
// nudged off its face to either side (1e-4 of the bounding diagonal), a ray along the face normal or along one of 256
// fixed directions on that side leaves the mesh without hitting it (Embree). A face inside the solid has the solid on
// both sides and is dropped, as are the points of a closed cavity. The kept samples are as dense as all of them
// (fewer than `count` when faces are dropped). A mesh Embree refuses (non-finite vertices) keeps every sample.
std::vector<Eigen::Vector3d> SampleOuterSurface(const TriangleMesh& mesh_O, int count);

// Fraction of `samples_O` that the turn X_OO' moves farther than tolerance_m from every sample (0 = a symmetry).
double SymmetryOutlierFraction(const std::vector<Eigen::Vector3d>& samples_O, const Eigen::Isometry3d& X_OO,
                               double tolerance_m);

// The part's symmetries found from its mesh (see the file comment). InvalidArgument for an empty mesh or one with
// no surface area.
absl::StatusOr<PartSymmetries> FindPartSymmetries(const TriangleMesh& mesh_O, const SymmetrySearchParams& params = {});

// The turn-overs of a part: the half and quarter turns X_OO' (180, 90 and 270 deg) about its three principal axes
// through the area centroid that are NOT symmetries of its surface (the same test as FindPartSymmetries). A
// detection turned by one of them (an L elbow turned over, its short arm on the wrong side) puts much of its
// surface where the true part's is, yet its grasp points elsewhere; the detector tries them against each accepted
// pose (TurnOverCheck), besides the same turns about the axes of the part's surface that the scene explains. A turn
// within 5 deg of an element of `symmetries` (the part's, FindPartSymmetries) is not one. Per axis (ascending
// principal moments) the half turn first; empty for a part symmetric under all of them. InvalidArgument as
// FindPartSymmetries.
absl::StatusOr<std::vector<Eigen::Isometry3d>> FindTurnOvers(const TriangleMesh& mesh_O,
                                                             const PartSymmetries& symmetries,
                                                             const SymmetrySearchParams& params = {});
// The same with the part's symmetries found first (FindPartSymmetries).
absl::StatusOr<std::vector<Eigen::Isometry3d>> FindTurnOvers(const TriangleMesh& mesh_O,
                                                             const SymmetrySearchParams& params = {});

// The symmetries a part declares (PartModelParams::symmetry), in the same form (continuous: 360 samples).
PartSymmetries DeclaredSymmetries(const PartSymmetry& symmetry);

}  // namespace binpick
