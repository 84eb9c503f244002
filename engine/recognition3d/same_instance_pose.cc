#include "engine/recognition3d/same_instance_pose.h"

#include "engine/recognition3d/pose_clustering.h"

namespace binpick {

SameInstancePose::SameInstancePose(const PartModel& model, const ClusteringParams& params)
    : symmetry_(model.symmetry()),
      max_translation_m_(params.max_translation_rel * model.diameter_m()),
      max_rotation_rad_(params.max_rotation_rad) {}

bool SameInstancePose::operator()(const Eigen::Isometry3d& a_SO, const Eigen::Isometry3d& b_SO) const {
  const PoseDistance d = SymmetricPoseDistance(a_SO, b_SO, symmetry_);
  return d.translation_m <= max_translation_m_ && d.rotation_rad <= max_rotation_rad_;
}

}  // namespace binpick
