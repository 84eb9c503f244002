#include "engine/recognition3d/roi_containment.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

class RoiContainmentTest : public testing_parts::ElbowModelTest {
 protected:
  void SetUp() override {
    ElbowModelTest::SetUp();
    D = model->diameter_m();
    box_S = Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.15, 0.7), Eigen::Vector3d(0.2, 0.15, 1.0));
  }
  // The part with its bounding-box centre at c_S.
  Eigen::Isometry3d CentredAt(const Eigen::Vector3d& c_S) const {
    return Eigen::Isometry3d(Eigen::Translation3d(c_S - model->centre_O().cast<double>()));
  }
  // How far (metres) the part's refine points reach beyond x = 0.2 when centred at x.
  double Overhang(double x) const {
    double reach = -1e9;
    const Eigen::Isometry3d X_SO = CentredAt({x, 0, 0.85});
    for (const auto& p : model->refine_points_O()) reach = std::max(reach, (X_SO * p.cast<double>()).x());
    return reach - 0.2;
  }
  double D = 0.0;
  Eigen::AlignedBox3d box_S;
};

TEST_F(RoiContainmentTest, RefinedPoseMayOverhangTheBoxOnlyByTheSlack) {
  const RoiContainment roi(*model, box_S, 0.1);
  ASSERT_TRUE(roi.active());
  EXPECT_TRUE(roi.ContainsRefined(CentredAt({0.0, 0.0, 0.85})));
  // Moved toward +x until its far end overhangs the box by 0.05 D (inside the slack), then by 0.15 D.
  const double x_in = 0.0 + (0.05 * D - Overhang(0.0)), x_out = 0.0 + (0.15 * D - Overhang(0.0));
  EXPECT_NEAR(Overhang(x_in), 0.05 * D, 1e-9);
  EXPECT_TRUE(roi.ContainsRefined(CentredAt({x_in, 0.0, 0.85})));
  EXPECT_FALSE(roi.ContainsRefined(CentredAt({x_out, 0.0, 0.85})));
  // A raw hypothesis is held to 0.05 D more.
  const double x_raw = 0.0 + (0.13 * D - Overhang(0.0));
  EXPECT_FALSE(roi.ContainsRefined(CentredAt({x_raw, 0.0, 0.85})));
  EXPECT_TRUE(roi.ContainsHypothesis(CentredAt({x_raw, 0.0, 0.85})));
  EXPECT_FALSE(roi.ContainsHypothesis(CentredAt({0.0, 0.0, 2.0})));  // under the floor
}

TEST_F(RoiContainmentTest, WithoutABoxEveryPoseIsContained) {
  const RoiContainment roi(*model, std::nullopt, 0.1);
  EXPECT_FALSE(roi.active());
  EXPECT_TRUE(roi.ContainsRefined(CentredAt({5.0, 0.0, 0.0})));
  EXPECT_TRUE(roi.ContainsHypothesis(CentredAt({5.0, 0.0, 0.0})));
}

}  // namespace
}  // namespace binpick
