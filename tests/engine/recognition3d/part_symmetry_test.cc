#include "engine/recognition3d/part_symmetry.h"

#include <cmath>

#include <string>

#include <gtest/gtest.h>

#include "engine/common/file_contents.h"
#include "engine/mesh/mesh_import.h"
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

// The demo's L pipe joint (data/demo/l_pipe_joint.obj, millimetres): two boxes appended, 70 x 26 and 26 x 44 mm,
// 20 mm thick, that share a 26 x 20 mm face inside the solid. Its two arms are equally long (70 mm from the outer
// corner), so the half turn about the diagonal x = y in its mid-plane (z = 10 mm) maps it onto itself.
TriangleMesh LPipeJoint() {
  absl::StatusOr<std::string> obj = ReadFileContents(std::string(BINPICK_SOURCE_DIR) + "/data/demo/l_pipe_joint.obj");
  EXPECT_TRUE(obj.ok()) << obj.status();
  absl::StatusOr<TriangleMesh> mesh = ImportMesh(obj.ok() ? *obj : "", MeshFileFormat::kObj, 1e-3);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return mesh.ok() ? *std::move(mesh) : TriangleMesh{};
}

TEST(OuterSurfaceSamples, LeaveOutTheFaceTwoAppendedBoxesShareInsideTheSolid) {
  const TriangleMesh joint = LPipeJoint();
  const std::vector<Eigen::Vector3d> all = SampleMeshSurface(joint, 20000);
  const std::vector<Eigen::Vector3d> outer = SampleOuterSurface(joint, 20000);
  const auto on_shared_face = [](const Eigen::Vector3d& p) {  // y = -9 mm, x in [-35, -9] mm: both boxes' face
    return std::abs(p.y() + 0.009) < 1e-7 && p.x() < -0.009 + 1e-7;
  };
  const auto count = [&](const std::vector<Eigen::Vector3d>& samples) {
    return std::count_if(samples.begin(), samples.end(), on_shared_face);
  };
  // The shared face is twice 520 of the boxes' 12 568 mm2: ~8 % of all samples, none of the outer ones.
  EXPECT_GT(count(all), 1300);
  EXPECT_EQ(count(outer), 0);
  EXPECT_GT(outer.size(), all.size() - count(all) - 20);  // the outside is all kept (but a few samples on edges)
  // A single box keeps every sample.
  EXPECT_EQ(SampleOuterSurface(testing_parts::BoxAt({0.06, 0.04, 0.02}, {0.01, 0, 0}), 5000).size(), 5000u);
}

TEST(PartSymmetryFinder, LPipeJointOfTwoBoxesHasItsHalfTurnAboutTheDiagonal) {
  absl::StatusOr<PartSymmetries> s = FindPartSymmetries(LPipeJoint());
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->elements.size(), 2u) << s->description;
  EXPECT_FALSE(s->continuous_axis_O.has_value());
  // The turn swaps x and y and mirrors z about 10 mm: every corner of the joint onto its image.
  for (const Eigen::Vector3d p_mm : {Eigen::Vector3d(-35, -35, 0), Eigen::Vector3d(35, -9, 20),
                                     Eigen::Vector3d(-9, 35, 0), Eigen::Vector3d(-9, -9, 20)}) {
    const Eigen::Vector3d p_O = 1e-3 * p_mm;
    const Eigen::Vector3d image_O(p_O.y(), p_O.x(), 0.02 - p_O.z());
    EXPECT_LT((s->elements[1] * p_O - image_O).norm(), 2e-4) << p_mm.transpose();
  }
}

TEST(PartTurnOvers, LPipeJointHasEightTurnsTheDiagonalHalfTurnIsNotOne) {
  absl::StatusOr<std::vector<Eigen::Isometry3d>> turns = FindTurnOvers(LPipeJoint());
  ASSERT_TRUE(turns.ok()) << turns.status();
  EXPECT_EQ(turns->size(), 8u);
  for (const Eigen::Isometry3d& X_OO : *turns) {
    const Eigen::Vector3d corner_O(0.035, -0.009, 0.02), image_O(-0.009, 0.035, 0.0);
    EXPECT_GT((X_OO * corner_O - image_O).norm(), 1e-3);  // none is the symmetry
  }
}

// A 60 x 40 x 20 mm box: its three half turns are symmetries (found with axes fitted to the surface), so of the nine
// turns about its principal axes only the six quarter turns are turn-overs, each about the centroid. The principal
// axes of the samples are 0.7 deg off the box's here, which moves the long axis's half turn 0.37 mm at the ends: a
// turn is tested against the symmetries found, not only against the surface.
TEST(PartTurnOvers, BoxHasOnlyItsQuarterTurns) {
  absl::StatusOr<std::vector<Eigen::Isometry3d>> box =
      FindTurnOvers(testing_parts::BoxAt({0.06, 0.04, 0.02}, {0.01, 0, 0}));
  ASSERT_TRUE(box.ok()) << box.status();
  ASSERT_EQ(box->size(), 6u);
  for (const Eigen::Isometry3d& X_OO : *box) {
    EXPECT_NEAR(Eigen::AngleAxisd(X_OO.linear()).angle(), 0.5 * M_PI, 1e-6);
    // About the centroid of the samples: within 0.3 mm of the box's (50 000 random samples; the tolerance is 0.37 mm).
    EXPECT_LT((X_OO * Eigen::Vector3d(0.01, 0, 0) - Eigen::Vector3d(0.01, 0, 0)).norm(), 3e-4);
  }
}

TEST(PartSymmetryFinder, EmptyMeshIsAnError) {
  EXPECT_EQ(FindPartSymmetries(TriangleMesh{}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(FindTurnOvers(TriangleMesh{}).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
