#include "engine/recognition3d/point_grid.h"

#include <algorithm>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace binpick {
namespace {

// Points on a 0.3 m patch (a bin's worth of surface), seeded; `outlier` adds one point 50 m away, which makes the
// grid too sparse for the dense cell index (the hashed one is used then).
std::vector<Eigen::Vector3f> Patch(int n, bool outlier) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-0.15f, 0.15f), h(0.0f, 0.05f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < n; ++i) points.emplace_back(u(rng), u(rng), 0.8f + h(rng));
  if (outlier) points.emplace_back(50.0f, -20.0f, 30.0f);
  return points;
}

std::vector<int32_t> BruteRadius(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& q, float r) {
  std::vector<int32_t> out;
  for (size_t i = 0; i < points.size(); ++i) {
    if ((points[i] - q).squaredNorm() <= r * r) out.push_back(static_cast<int32_t>(i));
  }
  return out;
}

int32_t BruteNearest(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& q, float max_dist) {
  int32_t best = -1;
  float best_d2 = max_dist * max_dist;
  for (size_t i = 0; i < points.size(); ++i) {
    const float d2 = (points[i] - q).squaredNorm();
    if (d2 < best_d2) best = static_cast<int32_t>(i), best_d2 = d2;  // ties: the lowest index, as the grid
  }
  return best;
}

class PointGridTest : public ::testing::TestWithParam<bool> {};

// Every radius and nearest query matches brute force, for radii below, at and above the cell edge, and queries
// inside and outside the points' box; the dense and the hashed index give the same answers.
TEST_P(PointGridTest, QueriesMatchBruteForce) {
  const std::vector<Eigen::Vector3f> points = Patch(3000, GetParam());
  const float cell = 0.02f;
  const PointGrid grid(&points, cell);
  ASSERT_EQ(grid.size(), points.size());
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f), h(0.75f, 0.9f);
  int found = 0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3f q(u(rng), u(rng), h(rng));
    for (const float r : {0.3f * cell, cell, 2.5f * cell}) {
      std::vector<int32_t> got;
      grid.RadiusSearch(q, r, &got);
      std::sort(got.begin(), got.end());
      ASSERT_EQ(got, BruteRadius(points, q, r)) << "query " << k << " radius " << r;
      float d2 = -1.0f;
      const int32_t nearest = grid.Nearest(q, r, &d2);
      ASSERT_EQ(nearest, BruteNearest(points, q, r)) << "query " << k << " radius " << r;
      if (nearest >= 0) {
        ++found;
        EXPECT_FLOAT_EQ(d2, (points[nearest] - q).squaredNorm());
      }
    }
  }
  EXPECT_GT(found, 300);  // the queries do hit points (not a test of empty answers only)
}

TEST_P(PointGridTest, RadiusSearchListsByCellThenIndexTheSameTwice) {
  const std::vector<Eigen::Vector3f> points = Patch(2000, GetParam());
  const PointGrid grid(&points, 0.03f);
  std::vector<int32_t> a, b;
  grid.RadiusSearch(Eigen::Vector3f(0.01f, -0.02f, 0.82f), 0.05f, &a);
  grid.RadiusSearch(Eigen::Vector3f(0.01f, -0.02f, 0.82f), 0.05f, &b);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b);
}

INSTANTIATE_TEST_SUITE_P(DenseAndHashed, PointGridTest, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "Hashed" : "Dense"; });

TEST(PointGrid, EmptyGridAnswersNothing) {
  const std::vector<Eigen::Vector3f> none;
  const PointGrid grid(&none, 0.01f);
  std::vector<int32_t> out;
  grid.RadiusSearch(Eigen::Vector3f::Zero(), 1.0f, &out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(grid.Nearest(Eigen::Vector3f::Zero(), 1.0f), -1);
}

}  // namespace
}  // namespace binpick
