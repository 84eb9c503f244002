#include "engine/cloud/support_planes.h"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

namespace binpick {
namespace {

// Points of the rectangle [x0, x1] x [y0, y1] at depth z (S: the sensor at the origin looking along +Z), on a 3 mm
// grid with 0.3 mm depth noise; `keep(x, y)` false leaves a point out.
template <typename Keep>
void AddRectangle(double x0, double x1, double y0, double y1, double z, Keep keep, std::mt19937* rng,
                  PointCloud* cloud) {
  std::normal_distribution<float> noise(0.0f, 0.0003f);
  for (double x = x0; x <= x1; x += 0.003) {
    for (double y = y0; y <= y1; y += 0.003) {
      if (keep(x, y)) cloud->points.emplace_back(x, y, z + noise(*rng));
    }
  }
}

// Squares of 60 mm on a 100 mm pitch: tops of flat parts.
bool OnAPart(double x, double y) {
  const auto in = [](double c) { return std::abs(c - 0.1 * std::round(c / 0.1)) < 0.03; };
  return in(x) && in(y);
}

TEST(SupportPlanes, FindsTheFloorUnderFlatPartsWithItsNormalTowardTheSensor) {
  std::mt19937 rng(1);
  PointCloud cloud_S;
  AddRectangle(-0.3, 0.3, -0.2, 0.2, 1.0, [](double x, double y) { return !OnAPart(x, y); }, &rng, &cloud_S);
  AddRectangle(-0.3, 0.3, -0.2, 0.2, 0.98, OnAPart, &rng, &cloud_S);  // the parts' tops, 20 mm up
  cloud_S.points.emplace_back(NAN, NAN, NAN);                            // a dropout
  const std::vector<Eigen::Hyperplane<double, 3>> planes = EstimateSupportPlanes_S(cloud_S);
  ASSERT_GE(planes.size(), 1u);
  EXPECT_NEAR(planes[0].normal().z(), -1.0, 1e-3);  // toward the sensor
  EXPECT_NEAR(planes[0].offset(), 1.0, 0.001);      // z = 1 m
  for (const auto& plane : planes) {
    EXPECT_GT(plane.signedDistance(Eigen::Vector3d::Zero()), 0.0);  // the sensor is in front of every plane
    EXPECT_GT(std::abs(plane.signedDistance(Eigen::Vector3d(0.0, 0.0, 0.98))), 0.01) << "the tops taken for a floor";
  }
  // The same cloud gives the same planes, bit for bit.
  const std::vector<Eigen::Hyperplane<double, 3>> again = EstimateSupportPlanes_S(cloud_S);
  ASSERT_EQ(again.size(), planes.size());
  for (size_t i = 0; i < planes.size(); ++i) EXPECT_EQ(again[i].coeffs(), planes[i].coeffs());
}

// The tops of a layer of flat parts are one plane with more points than the floor between them; the floor lies
// behind it, so it is no support.
TEST(SupportPlanes, RefusesTheCommonTopOfALayerOfPartsWithTheFloorBehindIt) {
  std::mt19937 rng(2);
  PointCloud cloud_S;
  const auto wide = [](double x, double y) {
    const auto in = [](double c) { return std::abs(c - 0.1 * std::round(c / 0.1)) < 0.042; };
    return in(x) && in(y);
  };
  AddRectangle(-0.3, 0.3, -0.2, 0.2, 1.0, [&](double x, double y) { return !wide(x, y); }, &rng, &cloud_S);
  AddRectangle(-0.3, 0.3, -0.2, 0.2, 0.98, wide, &rng, &cloud_S);
  const std::vector<Eigen::Hyperplane<double, 3>> planes = EstimateSupportPlanes_S(cloud_S);
  ASSERT_GE(planes.size(), 1u);
  EXPECT_NEAR(planes[0].offset(), 1.0, 0.001);
  for (const auto& plane : planes) EXPECT_GT(std::abs(plane.signedDistance(Eigen::Vector3d(0, 0, 0.98))), 0.01);
}

// A bin scanned without its cell: its floor first, then its walls (upright strips seen at a grazing angle), which
// match flat faces as the floor does; an upright face of a part is shorter than a wall.
TEST(SupportPlanes, FindsTheWallsOfABinAfterItsFloor) {
  std::mt19937 rng(4);
  PointCloud cloud_S;
  AddRectangle(-0.2, 0.2, -0.15, 0.15, 1.0, [](double, double) { return true; }, &rng, &cloud_S);  // floor
  std::normal_distribution<float> noise(0.0f, 0.0003f);
  for (const float x : {0.2f, -0.2f}) {  // the walls at x = +-0.2 m
    for (double y = -0.15; y <= 0.15; y += 0.003) {
      for (double z = 0.8; z <= 1.0; z += 0.006) cloud_S.points.emplace_back(x + noise(rng), y, z);
    }
  }
  for (double y = -0.02; y <= 0.02; y += 0.003) {
    for (double z = 0.95; z <= 1.0; z += 0.003) cloud_S.points.emplace_back(0.05f + noise(rng), y, z);  // a part's side
  }
  const std::vector<Eigen::Hyperplane<double, 3>> planes = EstimateSupportPlanes_S(cloud_S);
  std::string found;
  for (const auto& plane : planes) found += " (" + std::to_string(plane.normal().x()) + ", " +
                                           std::to_string(plane.normal().y()) + ", " + std::to_string(plane.normal().z()) +
                                           "; " + std::to_string(plane.offset()) + ")";
  ASSERT_EQ(planes.size(), 3u) << found;
  EXPECT_NEAR(planes[0].normal().z(), -1.0, 1e-3);
  for (size_t i = 1; i < planes.size(); ++i) {
    EXPECT_NEAR(std::abs(planes[i].normal().x()), 1.0, 1e-2) << i;
    EXPECT_NEAR(std::abs(planes[i].offset()), 0.2, 0.002) << i;  // not the part's side at 0.05 m
  }
}

// A bin of 600 x 450 x 250 mm seen without its cell, 1 m below the sensor: its floor, three walls seen whole, the
// rims on top of the walls (one plane parallel to the floor, with the floor behind it), the common top of a layer of
// parts (the same) and a fourth wall mostly hidden by parts leaning on it. Both refused planes have more points than
// that wall: with one try to spare (before) the search stopped at the fourth plane it found and the wall was left in
// the search, where 24 c-clamps matched it.
TEST(SupportPlanes, FindsTheFourthWallAfterTheRimsAndALayersTopAreRefused) {
  std::mt19937 rng(6);
  std::normal_distribution<float> noise(0.0f, 0.0003f);
  PointCloud cloud_S;
  const auto all = [](double, double) { return true; };
  AddRectangle(-0.3, 0.3, -0.225, 0.225, 1.0, all, &rng, &cloud_S);  // the floor
  // The rims: 20 mm wide on the walls seen whole, 250 mm above the floor (the fourth one hidden by the parts).
  AddRectangle(-0.32, 0.32, -0.245, 0.225, 0.75,
               [](double x, double y) { return std::abs(x) > 0.3 || y < -0.225; }, &rng, &cloud_S);
  AddRectangle(-0.15, 0.1, -0.15, 0.1, 0.9, all, &rng, &cloud_S);  // the tops of a layer, 100 mm up
  const auto wall = [&](bool along_x, float at, double from, double to, double z_top) {
    for (double s = from; s <= to; s += 0.003) {
      for (double z = z_top; z <= 1.0; z += 0.006) {
        cloud_S.points.push_back(along_x ? Eigen::Vector3f(s, at + noise(rng), z) : Eigen::Vector3f(at + noise(rng), s, z));
      }
    }
  };
  wall(false, 0.3f, -0.225, 0.225, 0.75);
  wall(false, -0.3f, -0.225, 0.225, 0.75);
  wall(true, -0.225f, -0.3, 0.3, 0.75);
  wall(true, 0.225f, -0.3, 0.0, 0.85);  // half of it, its lower part, seen between the parts
  const std::vector<Eigen::Hyperplane<double, 3>> planes = EstimateSupportPlanes_S(cloud_S);
  ASSERT_EQ(planes.size(), 5u);
  EXPECT_NEAR(planes[0].normal().z(), -1.0, 1e-3);
  int walls_y = 0;
  for (size_t i = 1; i < planes.size(); ++i) {
    EXPECT_LT(std::abs(planes[i].normal().z()), 0.01) << i;
    if (std::abs(planes[i].normal().y()) < 0.99) continue;
    ++walls_y;
    EXPECT_NEAR(planes[i].offset(), 0.225, 0.002) << i;
  }
  EXPECT_EQ(walls_y, 2);
}

// One flat face of a part, seen alone (no floor in view), is smaller than a support must be.
TEST(SupportPlanes, RefusesAFlatFaceSmallerThanASupport) {
  std::mt19937 rng(3);
  PointCloud cloud_S;
  AddRectangle(-0.04, 0.04, -0.04, 0.04, 0.9, [](double, double) { return true; }, &rng, &cloud_S);
  SupportPlaneParams params;
  params.min_extent_m = 0.15;
  EXPECT_TRUE(EstimateSupportPlanes_S(cloud_S, params).empty());
  EXPECT_TRUE(EstimateSupportPlanes_S(PointCloud{}, params).empty());
}

}  // namespace
}  // namespace binpick
