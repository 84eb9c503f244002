#include "engine/recognition3d/part_symmetry.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

TEST(PartSymmetryFinder, LElbowHasNoSymmetry) {
  absl::StatusOr<PartSymmetries> s = FindPartSymmetries(testing_parts::Elbow());
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->elements.size(), 1u) << s->description;
  EXPECT_FALSE(s->continuous_axis_O.has_value());
}

TEST(PartSymmetryFinder, BracketWithOneOffCentreHoleHasNoSymmetry) {
  absl::StatusOr<PartSymmetries> s = FindPartSymmetries(testing_parts::BracketWithHoles());
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->elements.size(), 1u) << s->description;
}

TEST(PartSymmetryFinder, BoxHasTheFourHalfTurnsAboutItsAxes) {
  absl::StatusOr<PartSymmetries> s = FindPartSymmetries(testing_parts::BoxAt({0.06, 0.04, 0.02}, {0.01, 0, 0}));
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->elements.size(), 4u) << s->description;
  EXPECT_NEAR(s->centroid_O.x(), 0.01, 1e-3);
}

TEST(PartSymmetryFinder, PlateWithACentralHoleIsFourFoldButTheOffCentreHoleBreaksIt) {
  // A square 5 x 5 cell plate with its hole in the middle: 4-fold about its normal and 2-fold about the 4 axes in
  // its plane (8 elements); the hole one cell off the middle leaves only the half turn about the axis through it.
  TriangleMesh centred = testing_parts::PlateWithHoles(5, 5, 0.01, 0.006, 0.003, {{2, 2}});
  absl::StatusOr<PartSymmetries> s = FindPartSymmetries(centred);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->elements.size(), 8u) << s->description;
  TriangleMesh off = testing_parts::PlateWithHoles(5, 5, 0.01, 0.006, 0.003, {{2, 1}});
  s = FindPartSymmetries(off);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->elements.size(), 2u) << s->description;
}

TEST(PartSymmetryFinder, SteppedShaftIsRoundAboutItsAxisAndNotEndForEnd) {
  absl::StatusOr<PartSymmetries> s = FindPartSymmetries(testing_parts::Shaft());
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_TRUE(s->continuous_axis_O.has_value()) << s->description;
  EXPECT_GT(std::abs(s->continuous_axis_O->z()), 0.999);
  EXPECT_EQ(s->elements.size(), 360u) << s->description;  // round, but no half turn end for end (stepped)
}

// Turn-overs: the half and quarter turns about the principal axes that are not symmetries.
TEST(PartTurnOvers, LElbowHasAllNineTurnsAboutItsPrincipalAxes) {
  absl::StatusOr<std::vector<Eigen::Isometry3d>> turns = FindTurnOvers(testing_parts::Elbow());
  ASSERT_TRUE(turns.ok()) << turns.status();
  EXPECT_EQ(turns->size(), 9u);
}

TEST(PartSymmetryFinder, EmptyMeshIsAnError) {
  EXPECT_EQ(FindPartSymmetries(TriangleMesh{}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(FindTurnOvers(TriangleMesh{}).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
