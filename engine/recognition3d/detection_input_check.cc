#include "engine/recognition3d/detection_input_check.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace binpick {
namespace {

absl::Status ValidateParams(const DetectionParams& p) {
  if (p.max_instances < 1) return absl::InvalidArgumentError("detection: max_instances must be >= 1");
  if (!(p.significance > 0.0 && p.significance < 1.0)) {
    return absl::InvalidArgumentError("detection: significance must be in (0, 1), e.g. 0.01");
  }
  if (!(p.time_budget_s > 0.0) || !std::isfinite(p.time_budget_s)) {
    return absl::InvalidArgumentError("detection: time_budget_s must be a positive number of seconds");
  }
  if (!(p.sampling_step_rel >= 0.0 && p.sampling_step_rel <= 0.25)) {
    return absl::InvalidArgumentError("detection: sampling_step_rel must be in [0, 0.25] (0 = the model's step)");
  }
  if (p.max_references < 1 || p.references_per_round < 1 || p.verifications_per_round < 1 ||
      p.hypotheses_per_reference < 1 || p.prescore_points < 1 || p.voting.peaks_per_reference < 1) {
    return absl::InvalidArgumentError(
        "detection: max_references, references_per_round, verifications_per_round, hypotheses_per_reference, "
        "prescore_points and voting.peaks_per_reference must be >= 1");
  }
  if (!(p.prescore_tolerance_rel > 0.0 && p.prescore_tolerance_rel <= 0.5)) {
    return absl::InvalidArgumentError("detection: prescore_tolerance_rel must be in (0, 0.5]");
  }
  if (!(p.verification.chance_inlier_rate > 0.0 && p.verification.chance_inlier_rate < 1.0)) {
    return absl::InvalidArgumentError("detection: verification.chance_inlier_rate must be in (0, 1)");
  }
  if (p.icp.max_distance_rel.empty()) return absl::InvalidArgumentError("detection: icp.max_distance_rel is empty");
  if (p.roi_S && p.roi_S->isEmpty()) return absl::InvalidArgumentError("detection: roi_S is an empty box");
  for (const auto& plane : p.bin_planes_S) {
    if (!plane.coeffs().allFinite() || std::abs(plane.normal().norm() - 1.0) > 1e-3) {
      return absl::InvalidArgumentError("detection: every bin plane needs a finite unit normal");
    }
  }
  if (!(p.bin_plane_clearance_rel >= 0.0 && p.bin_plane_clearance_rel <= 0.5)) {
    return absl::InvalidArgumentError("detection: bin_plane_clearance_rel must be in [0, 0.5]");
  }
  return absl::OkStatus();
}

// Units sanity: the extent of the finite points and their farthest corner from the sensor against diameter D.
absl::Status CheckSceneExtent(const PointCloud& cloud_S, double D) {
  Eigen::AlignedBox3f box;
  for (const auto& p : cloud_S.points) {
    if (p.allFinite()) box.extend(p);
  }
  if (box.isEmpty()) return absl::InvalidArgumentError("detection: the scene cloud has no finite point (all NaN)");
  const double extent = box.diagonal().norm();
  const double far = box.max().cwiseAbs().cwiseMax(box.min().cwiseAbs()).norm();
  if (far > 2000.0 * D || extent > 2000.0 * D) {
    return absl::InvalidArgumentError(absl::StrCat(
        "detection: the scene spans ", extent, " m at up to ", far, " m from the sensor, ", far / D,
        " times the part diameter (", D, " m); is the cloud in millimetres? give it in metres (scale by 0.001)"));
  }
  if (far < 0.2 * D) {
    return absl::InvalidArgumentError(absl::StrCat(
        "detection: the scene lies within ", far, " m of the sensor, less than a fifth of the part diameter (", D,
        " m); is the cloud in the wrong units (e.g. metres given as kilometres) or the part too large?"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CheckDetectionInput(const PartModel& model, const PointCloud& cloud_S, const DetectionParams& params) {
  if (absl::Status s = ValidateParams(params); !s.ok()) return s;
  if (cloud_S.empty()) return absl::InvalidArgumentError("detection: the scene cloud is empty");
  const int64_t points = static_cast<int64_t>(cloud_S.size());
  if (points > params.max_input_points) {
    return absl::ResourceExhaustedError(absl::StrCat("detection: the scene has ", points,
                                                     " points, more than max_input_points = ", params.max_input_points,
                                                     "; subsample or crop it first"));
  }
  return CheckSceneExtent(cloud_S, model.diameter_m());
}

}  // namespace binpick
