#include "engine/sim/part_support.h"

#include <vector>

#include <gtest/gtest.h>

namespace binpick {
namespace {

// Four support points at the corners of a 2 cm square (z = 1 cm except one corner), in B.
std::vector<Eigen::Vector3d> SquareSupport() {
  return {{0.0, 0.0, 0.01}, {0.02, 0.0, 0.01}, {0.02, 0.02, 0.013}, {0.0, 0.02, 0.01}};
}

TEST(PartSupport, CentreOfMassOverTheSupportSquareIsInside) {
  const SupportTest test = TestSupport(SquareSupport(), Eigen::Vector2d(0.01, 0.012), 0.0005);
  EXPECT_TRUE(test.inside);
}

TEST(PartSupport, CentreOfMassBesideTheSquareIsOutsideWithTheNearestEdgePointAndItsHeightAsPivot) {
  const SupportTest test = TestSupport(SquareSupport(), Eigen::Vector2d(0.03, 0.018), 0.0005);
  EXPECT_FALSE(test.inside);
  EXPECT_NEAR(test.nearest.x(), 0.02, 1e-7);  // on the edge x = 0.02 (float hull), at the same y
  EXPECT_NEAR(test.nearest.y(), 0.018, 1e-7);
  EXPECT_DOUBLE_EQ(test.pivot_z, 0.013);  // the corner (0.02, 0.02) is the support point nearest to it
}

TEST(PartSupport, CentreOfMassWithinTheMarginOfAnEdgeCountsAsInside) {
  EXPECT_TRUE(TestSupport(SquareSupport(), Eigen::Vector2d(0.0204, 0.01), 0.0005).inside);
  EXPECT_FALSE(TestSupport(SquareSupport(), Eigen::Vector2d(0.0206, 0.01), 0.0005).inside);
}

TEST(PartSupport, ALineOfSupportPointsHasNoInside) {
  const std::vector<Eigen::Vector3d> line = {{0.0, 0.0, 0.0}, {0.01, 0.0, 0.0}, {0.02, 0.0, 0.0}};
  EXPECT_FALSE(TestSupport(line, Eigen::Vector2d(0.01, 0.002), 0.0005).inside);
}

TEST(PartSupport, ABoxOnTheFloorIsSupportedByItsBottomFaceOnly) {
  const TriangleMesh box_O = MakeBoxMesh(Eigen::Vector3d(0.04, 0.02, 0.01));
  const TriangleMesh floor_B = [] {
    TriangleMesh floor = MakeBoxMesh(Eigen::Vector3d(0.2, 0.2, 0.01));
    floor.Transform(Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, -0.005)));  // top face at z = 0
    return floor;
  }();
  auto scene = EmbreeScene::Build({{&floor_B, Eigen::Isometry3d::Identity(), 0}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  const Eigen::Isometry3d X_BO(Eigen::Translation3d(0.01, 0.0, 0.0055));  // 0.5 mm above the floor
  const std::vector<Eigen::Vector3d> samples_O = ContactSamples(box_O);
  auto support = SupportPoints(box_O, samples_O, X_BO, TransformedBounds(box_O, X_BO), *scene, {}, 0.001);
  ASSERT_TRUE(support.ok()) << support.status();
  ASSERT_FALSE(support->empty());
  for (const Eigen::Vector3d& p_B : *support) {
    EXPECT_GE(p_B.z(), 0.0005 - 1e-6);  // samples of the bottom face or at most `reach` above the floor
    EXPECT_LE(p_B.z(), 0.001 + 1e-6);
  }
  EXPECT_TRUE(TestSupport(*support, Eigen::Vector2d(0.01, 0.0), 0.0005).inside);
  EXPECT_FALSE(TestSupport(*support, Eigen::Vector2d(0.04, 0.0), 0.0005).inside);
}

}  // namespace
}  // namespace binpick
