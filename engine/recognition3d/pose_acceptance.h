#pragma once
// PoseAcceptance: the detector's acceptance stage, the seed's statistical test of a refined pose (VerifyPose: the
// binomial test of explained against contradicted predicted-visible points at the level `significance`, the
// visible-fraction floor and the boundary check), and the score that ranks accepted poses: inlier fraction times
// explained points over the model's refine points (a pose explaining much of the part, and well, ranks first).
// Ownership: keeps references to the model and the range image (both must outlive it). Thread-safety: immutable;
// Test may run concurrently (with one result per thread).

#include <optional>

#include <Eigen/Geometry>

#include "engine/recognition3d/part_detector.h"

namespace binpick {

class PoseAcceptance {
 public:
  // The test's params are params.verification with its significance replaced by params.significance.
  PoseAcceptance(const PartModel& model, const SceneRangeImage& range, const DetectionParams& params);

  // Tests refined pose X_SO (part O in S): the verification when it is accepted, else nullopt (counted in
  // result->rejected_by_test). Adds the test's time to result->verify_s.
  std::optional<VerificationResult> Test(const Eigen::Isometry3d& X_SO, DetectionResult* result) const;
  // Ranking score of a verification: inlier_fraction * explained / number of model refine points.
  double Score(const VerificationResult& v) const;

 private:
  const PartModel& model_;
  const SceneRangeImage& range_;
  VerificationParams params_;
  double refine_points_;
};

}  // namespace binpick
