#pragma once
// SameInstancePose: whether two poses X_SO of a part are one instance, by the clustering distance: the
// symmetry-aware distance (SymmetricPoseDistance) within ClusteringParams' translation (of the diameter) and
// rotation thresholds. Pose clustering joins hypotheses by it; the detector uses it to drop near-equal peaks of one
// reference and to skip clusters at poses already tried.
// Ownership: keeps a reference to the model's symmetry (the model must outlive it). Thread-safety: immutable.

#include <Eigen/Geometry>

#include "engine/recognition3d/part_model.h"

namespace binpick {

struct ClusteringParams;

class SameInstancePose {
 public:
  // Thresholds from `params` (max_translation_rel times the model's diameter, max_rotation_rad).
  SameInstancePose(const PartModel& model, const ClusteringParams& params);

  // True when a_SO and b_SO (part O in sensor S) are within both thresholds of each other modulo the symmetry.
  bool operator()(const Eigen::Isometry3d& a_SO, const Eigen::Isometry3d& b_SO) const;

  double max_translation_m() const { return max_translation_m_; }

 private:
  const PartSymmetry& symmetry_;
  double max_translation_m_;
  double max_rotation_rad_;
};

}  // namespace binpick
