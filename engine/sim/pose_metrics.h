#pragma once
// Scoring pose estimates of a rigid part against ground truth, strictly: ADD (the mean distance between the part's
// surface points at the estimated and at the true pose) minimised over the part's own symmetries only
// (part_symmetry.h), so that a pose turned by a true symmetry is exact and one turned end for end is wrong (ADD-S,
// the mean distance to the NEAREST true surface point, forgives both); rotation error over the symmetries and the
// centroid's translation error; one-to-one matching of detections to instances (a second detection of an
// instance already matched is a false positive); whether a part lies flat. Frames: O part, W (or any one frame)
// for both poses; metres, radians. Immutable after construction; thread-safe.

#include <vector>

#include <Eigen/Geometry>

#include "engine/mesh/triangle_mesh.h"
#include "engine/recognition3d/part_symmetry.h"

namespace binpick {

// Error of one pose estimate.
struct PoseError {
  double add_m = 0.0;         // ADD minimised over the symmetries
  double rotation_rad = 0.0;  // smallest angle between the estimate and a symmetric equivalent of the truth
  double translation_m = 0.0; // between the area centroids (every symmetry fixes it)
};

class SymmetricPoseMetric {
 public:
  // The part mesh_O (metres) with its symmetries; ADD over `points` area-weighted samples of its outer surface
  // (SampleOuterSurface: faces inside the solid, which no symmetry need map onto each other, are left out).
  SymmetricPoseMetric(const TriangleMesh& mesh_O, PartSymmetries symmetries, int points = 600);

  // ADD minimised over the symmetries (metres). Poses whose centroids lie more than `stop_above_m` apart return a
  // lower bound above it (ADD is at least the centroid distance), without the search.
  double Add(const Eigen::Isometry3d& X_WO_est, const Eigen::Isometry3d& X_WO_true,
             double stop_above_m = 1e9) const;
  PoseError Error(const Eigen::Isometry3d& X_WO_est, const Eigen::Isometry3d& X_WO_true) const;
  // True when the part at X_WO lies on its largest side: the vertical (+Z of the frame) is within max_tilt_rad of
  // the part's thinnest principal direction(s) (a plane of them for a part round about its long axis).
  bool LiesFlat(const Eigen::Isometry3d& X_WO, double max_tilt_rad = 10.0 * M_PI / 180.0) const;

  const PartSymmetries& symmetries() const { return symmetries_; }

 private:
  // Sum over the points of |X_WO_a p - X_WO_b p|, stopped once it reaches stop_above.
  double SumOfDistances(const Eigen::Isometry3d& X_WO_a, const Eigen::Isometry3d& X_WO_b, double stop_above) const;

  std::vector<Eigen::Vector3d> points_O_;
  Eigen::Vector3d points_centroid_O_ = Eigen::Vector3d::Zero();
  PartSymmetries symmetries_;
  std::vector<Eigen::Vector3d> thin_axes_O_;  // principal directions of (near) least width
};

// One-to-one matching of detections to instances: score[d][i] (e.g. ADD, metres), pairs at or above `threshold`
// never match; among the others the lowest score is matched first, each detection and instance at most once.
struct OneToOneMatch {
  std::vector<int> instance_of_detection;  // -1: a false positive
  std::vector<int> detection_of_instance;  // -1: missed
};
OneToOneMatch MatchOneToOne(const std::vector<std::vector<double>>& score, int num_instances, double threshold);

}  // namespace binpick
