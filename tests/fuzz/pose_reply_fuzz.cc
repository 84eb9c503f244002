// Fuzz target: the TCP line protocol's pose reply ("POSE x_mm,y_mm,z_mm,a,b,c", clients/cell/line_pose_reply.h),
// the flange pose an eye-in-hand cell maps its scans with. Input: the convention byte, then the reply line. A
// parsed pose must be finite, within the documented position range and a proper rotation.
#include <cmath>
#include <string>

#include "clients/cell/line_pose_reply.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  binpick::fuzz::FuzzInput input(data, size);
  using binpick::cell::RotationConvention;
  const RotationConvention conventions[] = {RotationConvention::kUrRotationVector, RotationConvention::kAbbQuaternion,
                                            RotationConvention::kKukaAbc, RotationConvention::kFanucWpr,
                                            RotationConvention::kMitsubishiAbc};
  const RotationConvention convention = input.Pick(conventions);
  const std::string line = input.Rest();
  absl::StatusOr<Eigen::Isometry3d> X_WE = binpick::cell::ParseLinePoseReply(line, "POSE", convention);
  if (!X_WE.ok()) {
    binpick::fuzz::Require(!X_WE.status().message().empty());
    return 0;
  }
  binpick::fuzz::Require(X_WE->matrix().allFinite());
  binpick::fuzz::Require(X_WE->translation().cwiseAbs().maxCoeff() <= 100.0 + 1e-9);
  const Eigen::Matrix3d R = X_WE->linear();
  binpick::fuzz::Require((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6);
  binpick::fuzz::Require(std::abs(R.determinant() - 1.0) < 1e-6);
  return 0;
}
