#include "engine/pick/turn_ambiguous_grasps.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

// A plate seen on its top face (O +Z up in W), a half turn about that face's normal through O invisible from the
// view: the alternative pose X_WO * Rz(pi). Grasp frames G on the top face, approach -Z_O (G +Z into the part).
struct TurnScene {
  Eigen::Isometry3d X_WO = Eigen::Translation3d(0.3, -0.1, 0.05) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  Eigen::Isometry3d X_WO_turned = X_WO * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ());
  Eigen::Isometry3d X_GT = Eigen::Translation3d(0.0, 0.0, -0.002) * Eigen::Isometry3d::Identity();
};

GraspPointModel GraspAt(const char* name, double x_m, bool half_turn_symmetric) {
  GraspPointModel g;
  g.name = name;
  g.X_OG = Eigen::Translation3d(x_m, 0.0, 0.01) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX());
  if (half_turn_symmetric) {
    g.symmetry.kind = GraspSymmetry::Kind::kDiscrete;
    g.symmetry.order = 2;
  }
  return g;
}

PlannedGrasp Planned(const TurnScene& s, const std::vector<GraspPointModel>& points, int grasp_point) {
  PlannedGrasp g;
  g.key.instance = 0;
  g.key.grasp_point = grasp_point;
  g.X_WO = s.X_WO;
  g.X_WT = s.X_WO * points[grasp_point].X_OG * s.X_GT;
  return g;
}

// At the face's centre with a two-fold grasp, the turned pose puts a grasp frame exactly where this one is: kept.
// 30 mm off the centre the turned pose has no grasp there: refused as LOW_CONFIDENCE, and the plan has no grasp left.
TEST(TurnAmbiguousGrasps, KeepsOnlyGraspsTheTurnInvisibleFromTheViewLeavesInPlace) {
  const TurnScene s;
  const std::vector<GraspPointModel> points = {GraspAt("centre", 0.0, true), GraspAt("end", 0.03, true)};
  GraspPlan plan;
  plan.verdict = PickVerdict::kGraspsFound;
  plan.grasps = {Planned(s, points, 0), Planned(s, points, 1)};
  KeepGraspsTheSameUnderTurns({{s.X_WO_turned}}, points, s.X_GT, &plan);
  ASSERT_EQ(plan.grasps.size(), 1u);
  EXPECT_EQ(plan.grasps[0].key.grasp_point, 0);
  ASSERT_EQ(plan.rejections.size(), 1u);
  EXPECT_EQ(plan.rejections[0].key.grasp_point, 1);
  EXPECT_EQ(plan.rejections[0].reason, GraspRejection::kLowConfidence);
  EXPECT_NE(plan.rejections[0].detail.find("turned"), std::string::npos) << plan.rejections[0].detail;
  EXPECT_EQ(plan.verdict, PickVerdict::kGraspsFound);

  GraspPlan ends_only;
  ends_only.verdict = PickVerdict::kGraspsFound;
  ends_only.grasps = {Planned(s, points, 1)};
  KeepGraspsTheSameUnderTurns({{s.X_WO_turned}}, points, s.X_GT, &ends_only);
  EXPECT_TRUE(ends_only.grasps.empty());
  EXPECT_EQ(ends_only.verdict, PickVerdict::kNoPickablePart);
}

// The grasp at one end is the same under the turn when the part has the matching grasp at the other end (the
// turned pose's "other end" lands where this one is, and its two-fold symmetry matches the frame); a one-fold
// centre grasp is not (the turn swings its frame half round its approach).
TEST(TurnAmbiguousGrasps, AGraspIsTheSameWhenTheTurnedPoseHasAGraspFrameThere) {
  const TurnScene s;
  const std::vector<GraspPointModel> points = {GraspAt("centre", 0.0, false), GraspAt("end", 0.03, true),
                                               GraspAt("other_end", -0.03, true)};
  GraspPlan plan;
  plan.verdict = PickVerdict::kGraspsFound;
  plan.grasps = {Planned(s, points, 0), Planned(s, points, 1), Planned(s, points, 2)};
  KeepGraspsTheSameUnderTurns({{s.X_WO_turned}}, points, s.X_GT, &plan);
  ASSERT_EQ(plan.grasps.size(), 2u);
  EXPECT_EQ(plan.grasps[0].key.grasp_point, 1);
  EXPECT_EQ(plan.grasps[1].key.grasp_point, 2);
  ASSERT_EQ(plan.rejections.size(), 1u);
  EXPECT_EQ(plan.rejections[0].key.grasp_point, 0);
}

// Without turn alternatives (the pose is not turn-ambiguous) nothing changes.
TEST(TurnAmbiguousGrasps, LeavesGraspsOfPosesWithoutAlternativesAlone) {
  const TurnScene s;
  const std::vector<GraspPointModel> points = {GraspAt("end", 0.03, false)};
  GraspPlan plan;
  plan.verdict = PickVerdict::kGraspsFound;
  plan.grasps = {Planned(s, points, 0)};
  KeepGraspsTheSameUnderTurns({{}}, points, s.X_GT, &plan);
  EXPECT_EQ(plan.grasps.size(), 1u);
  EXPECT_TRUE(plan.rejections.empty());
}

}  // namespace
}  // namespace binpick
