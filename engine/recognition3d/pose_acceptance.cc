#include "engine/recognition3d/pose_acceptance.h"

#include <algorithm>

#include "engine/common/stopwatch.h"

namespace binpick {

PoseAcceptance::PoseAcceptance(const PartModel& model, const SceneRangeImage& range, const DetectionParams& params)
    : model_(model), range_(range), params_(params.verification),
      refine_points_(static_cast<double>(std::max<size_t>(1, model.refine_points_O().size()))) {
  params_.significance = params.significance;
}

std::optional<VerificationResult> PoseAcceptance::Test(const Eigen::Isometry3d& X_SO, DetectionResult* result) const {
  const StageClock::time_point t = StageClock::now();
  VerificationResult v = VerifyPose(model_, X_SO, range_, params_);
  result->verify_s += SecondsSince(t);
  if (!v.accepted) {
    ++result->rejected_by_test;
    return std::nullopt;
  }
  return v;
}

double PoseAcceptance::Score(const VerificationResult& v) const {
  return v.inlier_fraction * v.explained / refine_points_;
}

}  // namespace binpick
