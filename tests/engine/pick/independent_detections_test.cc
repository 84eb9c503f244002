// Independent detections (engine/pick/independent_detections.h): which other parts a pick leaves untouched.
#include "engine/pick/independent_detections.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

TEST(IndependentDetections, OnABeltEveryOtherPart) {
  EXPECT_EQ(IndependentDetectionsOnBelt(4, 2), (std::vector<int>{0, 1, 3}));
  EXPECT_TRUE(IndependentDetectionsOnBelt(1, 0).empty());
}

TEST(IndependentDetections, InABinPartsFartherThanADiameterPlusTenMillimetres) {
  const double diameter_m = 0.08;
  const Eigen::Vector3d c_O(0.01, 0.0, 0.0);  // centre of the part's bounds, off O's origin
  auto at = [](double x) { return InstancePose{Eigen::Isometry3d(Eigen::Translation3d(x, 0, 0)), 1.0}; };
  const std::vector<InstancePose> instances = {at(0.0), at(0.089), at(0.091), at(-0.2)};
  EXPECT_EQ(IndependentDetectionsInBin(instances, 0, c_O, diameter_m), (std::vector<int>{2, 3}));
  EXPECT_EQ(IndependentDetectionsInBin(instances, 1, c_O, diameter_m), (std::vector<int>{3}));
}

}  // namespace
}  // namespace binpick
