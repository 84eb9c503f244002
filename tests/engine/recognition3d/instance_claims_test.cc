#include "engine/recognition3d/instance_claims.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

// The true pose as an accepted candidate.
class InstanceClaimsTest : public testing_parts::OneElbowTest {
 protected:
  void SetUp() override {
    OneElbowTest::SetUp();
    truth.icp.X_SO = truth.cluster_X_SO = X_SO;
    truth.verification = VerifyPose(*scene.model, truth.icp.X_SO, *scene.range);
    ASSERT_TRUE(truth.verification.accepted);
    ASSERT_GT(truth.verification.explained_pixels.size(), 100u);
    truth.score = 0.5;
  }
  // Distance from scene point i to the part at its true pose (nearest refine point).
  double DistanceToPart(size_t i) const {
    double best = 1e9;
    for (const auto& p_O : scene.model->refine_points_O()) {
      best = std::min(best, (truth.icp.X_SO * p_O.cast<double>() - scene.scene_S.points[i].cast<double>()).norm());
    }
    return best;
  }
  InstanceCandidate truth;
};

TEST_F(InstanceClaimsTest, AcceptedInstanceClaimsTheSceneSurfaceItExplains) {
  InstanceClaims claims(*scene.model, *scene.range, scene.scene_S, scene.params);
  EXPECT_EQ(claims.UnclaimedPoints(), static_cast<int64_t>(scene.scene_S.size()));
  std::vector<int32_t> replaces;
  EXPECT_TRUE(claims.Admit(truth.verification, truth.score, &replaces));
  EXPECT_TRUE(replaces.empty());
  claims.Accept(truth, 0.25);
  EXPECT_EQ(claims.active(), 1);
  int on_part = 0, on_part_claimed = 0, far_claimed = 0;
  for (size_t i = 0; i < scene.scene_S.size(); ++i) {
    const double d = DistanceToPart(i);
    const bool claimed = claims.Claimed(static_cast<int32_t>(i));
    if (d < 0.002) ++on_part, on_part_claimed += claimed;
    if (d > 0.3 * scene.model->diameter_m()) far_claimed += claimed;
  }
  ASSERT_GT(on_part, 50);
  EXPECT_GT(on_part_claimed, 0.9 * on_part);
  EXPECT_EQ(far_claimed, 0);
  const std::vector<Detection> detections = claims.Detections();
  ASSERT_EQ(detections.size(), 1u);
  EXPECT_TRUE(detections[0].X_SO.matrix() == truth.icp.X_SO.matrix());
  EXPECT_EQ(detections[0].found_after_s, 0.25);
  EXPECT_EQ(detections[0].explained_points, truth.verification.explained);
}

TEST_F(InstanceClaimsTest, PoseOnAClaimedSurfaceIsADuplicateUnlessClearlyBetterThenItReplaces) {
  InstanceClaims claims(*scene.model, *scene.range, scene.scene_S, scene.params);
  claims.Accept(truth, 0.1);
  std::vector<int32_t> replaces;
  EXPECT_FALSE(claims.Admit(truth.verification, 1.1 * truth.score, &replaces));  // below replace_score_ratio 1.2
  replaces.clear();
  ASSERT_TRUE(claims.Admit(truth.verification, 1.3 * truth.score, &replaces));
  ASSERT_EQ(replaces, std::vector<int32_t>{0});
  InstanceCandidate better = truth;
  better.score = 1.3 * truth.score;
  better.replaces = replaces;
  claims.Accept(better, 0.2);
  EXPECT_EQ(claims.active(), 1);
  EXPECT_EQ(claims.replaced(), 1);
  const std::vector<Detection> detections = claims.Detections();
  ASSERT_EQ(detections.size(), 1u);
  EXPECT_EQ(detections[0].score, better.score);
  // The surface stays claimed, now by the better pose.
  EXPECT_FALSE(claims.Admit(truth.verification, truth.score, &replaces));
}

TEST_F(InstanceClaimsTest, WithReplacingOffTheFirstAcceptedKeepsItsSurface) {
  scene.params.replace_score_ratio = 0.0;
  InstanceClaims claims(*scene.model, *scene.range, scene.scene_S, scene.params);
  claims.Accept(truth, 0.1);
  std::vector<int32_t> replaces;
  EXPECT_FALSE(claims.Admit(truth.verification, 100.0 * truth.score, &replaces));
}

TEST_F(InstanceClaimsTest, SmallOverlapIsAdmittedWithoutReplacingAndDetectionsRankByScore) {
  // Two instances from the true pose's explained pixels: the left ones, and the right ones (12 px apart, more than
  // the dilation) plus a tenth as many of the left ones.
  const int width = scene.range->width();
  std::vector<int32_t> us;
  for (const int32_t px : truth.verification.explained_pixels) us.push_back(px % width);
  std::nth_element(us.begin(), us.begin() + us.size() / 2, us.end());
  const int u_mid = us[us.size() / 2];
  InstanceCandidate left = truth, right = truth;
  left.verification.explained_pixels.clear();
  right.verification.explained_pixels.clear();
  for (const int32_t px : truth.verification.explained_pixels) {
    if (px % width < u_mid - 6) left.verification.explained_pixels.push_back(px);
    if (px % width > u_mid + 6) right.verification.explained_pixels.push_back(px);
  }
  ASSERT_GT(left.verification.explained_pixels.size(), 50u);
  ASSERT_GT(right.verification.explained_pixels.size(), 50u);
  const size_t shared = right.verification.explained_pixels.size() / 10;
  right.verification.explained_pixels.insert(right.verification.explained_pixels.end(),
                                             left.verification.explained_pixels.begin(),
                                             left.verification.explained_pixels.begin() + shared);
  right.score = 0.8;
  InstanceClaims claims(*scene.model, *scene.range, scene.scene_S, scene.params);
  claims.Accept(left, 0.1);
  std::vector<int32_t> replaces;
  ASSERT_TRUE(claims.Admit(right.verification, right.score, &replaces));
  EXPECT_TRUE(replaces.empty());
  claims.Accept(right, 0.3);
  EXPECT_EQ(claims.active(), 2);
  EXPECT_EQ(claims.replaced(), 0);
  const std::vector<Detection> detections = claims.Detections();
  ASSERT_EQ(detections.size(), 2u);
  EXPECT_EQ(detections[0].score, 0.8);  // best first, not in acceptance order
  EXPECT_EQ(detections[1].score, truth.score);
}

}  // namespace
}  // namespace binpick
