#include "engine/sim/contact_search.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace binpick {
namespace {

// A 2 cm cube resting at X_BO (its centre), as a placed part.
PlacedPart CubeAt(const TriangleMesh& cube_O, const Eigen::Vector3d& p_BO) {
  const Eigen::Isometry3d X_BO{Eigen::Translation3d(p_BO)};
  return {X_BO, TransformedBounds(cube_O, X_BO)};
}

TEST(ContactSearch, DropDistanceOfACubeAboveAnotherIsTheirGapAndInfiniteOverNothing) {
  const TriangleMesh cube_O = MakeBoxMesh(Eigen::Vector3d(0.02, 0.02, 0.02));
  const PlacedPart below = CubeAt(cube_O, Eigen::Vector3d(0.0, 0.0, 0.01));
  auto scene = EmbreeScene::Build({{&cube_O, below.X_BO, 1}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  const std::vector<Obstacle> obstacles = {{&below, 1}};
  const std::vector<Eigen::Vector3d> samples_O = ContactSamples(cube_O);
  // Shifted sideways by half a cube, its bottom 2 cm above the other's top: it falls 2 cm.
  const PlacedPart above = CubeAt(cube_O, Eigen::Vector3d(0.01, 0.005, 0.05));
  auto drop = DropDistance(cube_O, samples_O, above.X_BO, above.bounds_B, *scene, obstacles);
  ASSERT_TRUE(drop.ok()) << drop.status();
  EXPECT_NEAR(*drop, 0.02, 1e-6);
  const PlacedPart beside = CubeAt(cube_O, Eigen::Vector3d(0.05, 0.0, 0.05));
  auto free_fall = DropDistance(cube_O, samples_O, beside.X_BO, beside.bounds_B, *scene, obstacles);
  ASSERT_TRUE(free_fall.ok()) << free_fall.status();
  EXPECT_TRUE(std::isinf(*free_fall));
}

TEST(ContactSearch, PenetratesWhenTheCubesOverlapAndNotWhenTheyTouchWithAGap) {
  const TriangleMesh cube_O = MakeBoxMesh(Eigen::Vector3d(0.02, 0.02, 0.02));
  const PlacedPart placed = CubeAt(cube_O, Eigen::Vector3d(0.0, 0.0, 0.01));
  auto scene = EmbreeScene::Build({{&cube_O, placed.X_BO, 1}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  const std::vector<Obstacle> obstacles = {{&placed, 1}};
  const std::vector<Eigen::Vector3d> samples_O = ContactSamples(cube_O);
  const PlacedPart overlapping = CubeAt(cube_O, Eigen::Vector3d(0.015, 0.0, 0.015));
  auto into = Penetrates(cube_O, samples_O, overlapping.X_BO, overlapping.bounds_B, *scene, obstacles);
  ASSERT_TRUE(into.ok()) << into.status();
  EXPECT_TRUE(*into);
  const PlacedPart clear = CubeAt(cube_O, Eigen::Vector3d(0.0205, 0.0, 0.01));
  auto apart = Penetrates(cube_O, samples_O, clear.X_BO, clear.bounds_B, *scene, obstacles);
  ASSERT_TRUE(apart.ok()) << apart.status();
  EXPECT_FALSE(*apart);
}

}  // namespace
}  // namespace binpick
