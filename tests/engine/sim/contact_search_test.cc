#include "engine/sim/contact_search.h"

#include <cmath>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

namespace binpick {
namespace {

// A 2 cm cube resting at p_BO (its centre), as a placed part.
PlacedPart CubeAt(const TriangleMesh& cube_O, const Eigen::Vector3d& p_BO) {
  const Eigen::Isometry3d X_BO{Eigen::Translation3d(p_BO)};
  return {X_BO, TransformedBounds(cube_O, X_BO)};
}

// One 2 cm cube on the floor of B (centre at z = 1 cm) as the only obstacle, and a second cube's contact samples.
class ContactSearch : public ::testing::Test {
 protected:
  void SetUp() override {
    auto built = EmbreeScene::Build({{&cube_O_, placed_.X_BO, 1}});
    ASSERT_TRUE(built.ok()) << built.status();
    scene_.emplace(std::move(*built));
  }
  const TriangleMesh cube_O_ = MakeBoxMesh(Eigen::Vector3d(0.02, 0.02, 0.02));
  const PlacedPart placed_ = CubeAt(cube_O_, Eigen::Vector3d(0.0, 0.0, 0.01));
  const std::vector<Obstacle> obstacles_ = {{&placed_, 1}};
  const std::vector<Eigen::Vector3d> samples_O_ = ContactSamples(cube_O_);
  std::optional<EmbreeScene> scene_;
};

TEST_F(ContactSearch, DropDistanceOfACubeAboveAnotherIsTheirGapAndInfiniteOverNothing) {
  // Shifted sideways by half a cube, its bottom 2 cm above the other's top: it falls 2 cm.
  const PlacedPart above = CubeAt(cube_O_, Eigen::Vector3d(0.01, 0.005, 0.05));
  auto drop = DropDistance(cube_O_, samples_O_, above.X_BO, above.bounds_B, *scene_, obstacles_);
  ASSERT_TRUE(drop.ok()) << drop.status();
  EXPECT_NEAR(*drop, 0.02, 1e-6);
  const PlacedPart beside = CubeAt(cube_O_, Eigen::Vector3d(0.05, 0.0, 0.05));
  auto free_fall = DropDistance(cube_O_, samples_O_, beside.X_BO, beside.bounds_B, *scene_, obstacles_);
  ASSERT_TRUE(free_fall.ok()) << free_fall.status();
  EXPECT_TRUE(std::isinf(*free_fall));
}

TEST_F(ContactSearch, PenetratesWhenTheCubesOverlapAndNotWhenTheyAreHalfAMillimetreApart) {
  const PlacedPart overlapping = CubeAt(cube_O_, Eigen::Vector3d(0.015, 0.0, 0.015));
  auto into = Penetrates(cube_O_, samples_O_, overlapping.X_BO, overlapping.bounds_B, *scene_, obstacles_);
  ASSERT_TRUE(into.ok()) << into.status();
  EXPECT_TRUE(*into);
  const PlacedPart clear = CubeAt(cube_O_, Eigen::Vector3d(0.0205, 0.0, 0.01));
  auto apart = Penetrates(cube_O_, samples_O_, clear.X_BO, clear.bounds_B, *scene_, obstacles_);
  ASSERT_TRUE(apart.ok()) << apart.status();
  EXPECT_FALSE(*apart);
}

TEST_F(ContactSearch, VerticalRaysOfAShortReachMissAnObstacleFartherBelow) {
  const PlacedPart above = CubeAt(cube_O_, Eigen::Vector3d(0.0, 0.0, 0.035));  // 5 mm above the other's top
  int hits = 0;
  const auto count = [&hits](const Eigen::Vector3f&, float) { ++hits; };
  ASSERT_TRUE(
      CastVerticalContactRays(cube_O_, samples_O_, above.X_BO, above.bounds_B, *scene_, obstacles_, 0.004, count).ok());
  EXPECT_EQ(hits, 0);
  ASSERT_TRUE(
      CastVerticalContactRays(cube_O_, samples_O_, above.X_BO, above.bounds_B, *scene_, obstacles_, 0.006, count).ok());
  EXPECT_GT(hits, 0);
}

}  // namespace
}  // namespace binpick
