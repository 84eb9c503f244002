#include "engine/recognition3d/part_model.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "engine/recognition3d/pose_verification.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

TEST(PartModel, BuildsPairTableWithinMemoryBudgetAndReportsIt) {
  const TriangleMesh mesh = testing_parts::Elbow();
  auto model = PartModel::Build(mesh);
  ASSERT_TRUE(model.ok()) << model.status();
  const PartModel& m = **model;
  // The true diameter of the elbow is its bounding-box diagonal (opposite corners are on the surface).
  EXPECT_NEAR(m.diameter_m(), mesh.BoundsDiagonal(), 0.03 * mesh.BoundsDiagonal());
  EXPECT_NEAR(m.sampling_step_m(), 0.04 * m.diameter_m(), 1e-9);
  const int64_t n = static_cast<int64_t>(m.points_O().size());
  EXPECT_GT(n, 200);
  EXPECT_GT(m.num_pairs(), n * (n - 1) / 2);  // ordered pairs within the diameter: most of all n(n-1)
  EXPECT_LE(m.num_pairs(), n * (n - 1));
  EXPECT_GT(m.memory_bytes(), m.num_pairs() * 8);
  EXPECT_LT(m.memory_bytes(), 50ll << 20);
  EXPECT_GT(m.build_seconds(), 0.0);
  EXPECT_GT(m.refine_points_O().size(), m.points_O().size());
}

// Crease-angle normals: the facets of a 16-sided cylinder (22.5 degrees apart) are smoothed, so side samples get
// the true radial normal instead of their facet's (up to 11 degrees off); the 90-degree rim stays sharp (caps keep
// +-Z). With crease_angle_rad = 0 the facet normals come back.
TEST(PartModel, SmoothsNormalsAcrossFlatEdgesAndKeepsSharpOnes) {
  const TriangleMesh cylinder = testing_parts::Cylinder(0.02, 0.0, 0.05, 16);
  const auto worst_errors = [&](double crease, double* side_deg, double* cap_deg) {
    PartModelParams params;
    params.crease_angle_rad = crease;
    auto model = PartModel::Build(cylinder, params);
    ASSERT_TRUE(model.ok()) << model.status();
    *side_deg = *cap_deg = 0.0;
    const auto& p = (*model)->refine_points_O();
    const auto& n = (*model)->refine_normals_O();
    for (size_t k = 0; k < p.size(); ++k) {
      const bool cap = std::abs(n[k].z()) > 0.7f;
      const Eigen::Vector3f truth = cap ? Eigen::Vector3f(0, 0, n[k].z() > 0 ? 1 : -1)
                                        : Eigen::Vector3f(p[k].x(), p[k].y(), 0).normalized();
      const double err = std::acos(std::clamp(static_cast<double>(n[k].dot(truth)), -1.0, 1.0)) * 180.0 / M_PI;
      (cap ? *cap_deg : *side_deg) = std::max(cap ? *cap_deg : *side_deg, err);
    }
  };
  double side, cap;
  worst_errors(PartModelParams{}.crease_angle_rad, &side, &cap);
  EXPECT_LT(side, 0.5);
  EXPECT_LT(cap, 1e-3);
  worst_errors(0.0, &side, &cap);
  EXPECT_GT(side, 8.0);
  EXPECT_LT(cap, 1e-3);
}

// Per-view self-visibility, seen from above (+Z_O) on the angle bracket: the base's top face is visible, except
// where the tab stands on it (the face under the tab is inside the part); the bottom face is never.
TEST(PartModel, ViewFromAboveSeesTheTopFaceAndNotWhatTheTabHides) {
  auto model = PartModel::Build(testing_parts::Bracket());
  ASSERT_TRUE(model.ok()) << model.status();
  const PartModel& m = **model;
  const int view = m.NearestView(Eigen::Vector3f::UnitZ());
  int open = 0, open_seen = 0, under_tab = 0, under_tab_seen = 0, bottom = 0, bottom_seen = 0;
  for (size_t k = 0; k < m.refine_points_O().size(); ++k) {
    const Eigen::Vector3f& p = m.refine_points_O()[k];
    const Eigen::Vector3f& n = m.refine_normals_O()[k];
    const bool seen = m.RefinePointVisible(view, static_cast<int>(k));
    if (std::abs(p.z()) < 1e-4f && n.z() < -0.9f) ++bottom, bottom_seen += seen;
    if (std::abs(p.z() - 0.006f) > 1e-4f || n.z() < 0.9f) continue;  // the base's top face only
    const bool in_tab = p.x() > 0.012f && p.x() < 0.028f && p.y() > 0.008f && p.y() < 0.016f;
    const bool near_tab = p.x() > 0.004f && p.x() < 0.036f && p.y() > 0.0f && p.y() < 0.024f;
    if (in_tab) ++under_tab, under_tab_seen += seen;
    if (!near_tab && p.x() > -0.03f) ++open, open_seen += seen;
  }
  ASSERT_GT(open, 100);
  ASSERT_GT(under_tab, 5);
  ASSERT_GT(bottom, 100);
  EXPECT_GT(open_seen, 0.95 * open);
  EXPECT_EQ(under_tab_seen, 0);
  EXPECT_EQ(bottom_seen, 0);
}

TEST(PartModel, EveryModelPairIsFoundInTheCellOfItsFeature) {
  auto model = PartModel::Build(testing_parts::Bracket());
  ASSERT_TRUE(model.ok()) << model.status();
  const PartModel& m = **model;
  int checked = 0;
  for (int i = 0; i < static_cast<int>(m.points_O().size()); i += 37) {
    for (int j = 1; j < static_cast<int>(m.points_O().size()); j += 53) {
      if (i == j) continue;
      float f[4];
      ASSERT_TRUE(m.PairFeatureBins(m.points_O()[i], m.normals_O()[i], m.points_O()[j], m.normals_O()[j], f));
      const int na = m.angle_bins();
      const int64_t key = m.FeatureKey(static_cast<int>(f[0]), std::min(static_cast<int>(f[1]), na - 1),
                                       std::min(static_cast<int>(f[2]), na - 1), std::min(static_cast<int>(f[3]), na - 1));
      if (key < 0) continue;  // beyond the diameter estimate
      const float alpha = PairAngle(m.X_LO(i) * m.points_O()[j]);
      bool found = false;
      for (const ModelPairEntry* e = m.EntriesBegin(key); e != m.EntriesEnd(key); ++e) {
        found |= e->i == i && std::abs(e->alpha_m - alpha) < 1e-5f;
      }
      EXPECT_TRUE(found) << "pair " << i << "," << j;
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}

TEST(PartModel, LocalFrameMapsPointToOriginAndNormalToX) {
  const Eigen::Vector3f p(0.1f, -0.2f, 0.3f), n = Eigen::Vector3f(-1.0f, 2.0f, 0.5f).normalized();
  const Eigen::Isometry3f X_LP = LocalFrameOf(p, n);
  EXPECT_LT((X_LP * p).norm(), 1e-6f);
  EXPECT_LT((X_LP.linear() * n - Eigen::Vector3f::UnitX()).norm(), 1e-5f);
  const Eigen::Isometry3f X_LQ = LocalFrameOf(p, -Eigen::Vector3f::UnitX());  // antiparallel case
  EXPECT_LT((X_LQ.linear() * -Eigen::Vector3f::UnitX() - Eigen::Vector3f::UnitX()).norm(), 1e-5f);
}

TEST(PartModel, SameMeshAndSeedGiveIdenticalModels) {
  auto a = PartModel::Build(testing_parts::Elbow());
  auto b = PartModel::Build(testing_parts::Elbow());
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ((*a)->points_O().size(), (*b)->points_O().size());
  for (size_t i = 0; i < (*a)->points_O().size(); ++i) ASSERT_EQ((*a)->points_O()[i], (*b)->points_O()[i]);
  EXPECT_EQ((*a)->num_pairs(), (*b)->num_pairs());
}

TEST(PartModel, RejectsEmptyMeshAndBadParams) {
  EXPECT_EQ(PartModel::Build(TriangleMesh{}).status().code(), absl::StatusCode::kInvalidArgument);
  PartModelParams p;
  p.sampling_step_rel = 0.9;
  EXPECT_EQ(PartModel::Build(testing_parts::Elbow(), p).status().code(), absl::StatusCode::kInvalidArgument);
  PartModelParams q;
  q.symmetry.kind = PartSymmetry::Kind::kDiscrete;
  q.symmetry.order = 1;
  EXPECT_EQ(PartModel::Build(testing_parts::Elbow(), q).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(PartSymmetry, EquivalentPosesAreAtZeroDistanceAndOthersAreNot) {
  PartSymmetry four;
  four.kind = PartSymmetry::Kind::kDiscrete;
  four.order = 4;
  const Eigen::Isometry3d X_SO1(Eigen::Translation3d(0.1, 0.0, 0.8) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  const Eigen::Isometry3d quarter(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const PoseDistance same = SymmetricPoseDistance(X_SO1, X_SO1 * quarter, four);
  EXPECT_LT(same.rotation_rad, 1e-6);
  EXPECT_LT(same.translation_m, 1e-9);
  EXPECT_NEAR(SymmetricPoseDistance(X_SO1, X_SO1 * quarter, PartSymmetry{}).rotation_rad, M_PI / 2, 1e-6);
  const Eigen::Isometry3d eighth(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(SymmetricPoseDistance(X_SO1, X_SO1 * eighth, four).rotation_rad, M_PI / 4, 1e-6);
  const PoseDistance spun =
      SymmetricPoseDistance(X_SO1, X_SO1 * Eigen::Isometry3d(Eigen::AngleAxisd(1.234, Eigen::Vector3d::UnitZ())),
                            testing_parts::ShaftSymmetry());
  EXPECT_LT(spun.rotation_rad, 1e-6);
}

TEST(BinomialUpperTail, MatchesExactValues) {
  EXPECT_NEAR(BinomialUpperTail(8, 10, 0.5), 56.0 / 1024.0, 1e-12);
  EXPECT_NEAR(BinomialUpperTail(0, 10, 0.3), 1.0, 1e-12);
  EXPECT_NEAR(BinomialUpperTail(10, 10, 0.5), 1.0 / 1024.0, 1e-12);
  EXPECT_LT(BinomialUpperTail(900, 1000, 0.75), 1e-30);
  EXPECT_GT(BinomialUpperTail(740, 1000, 0.75), 0.5);
}

}  // namespace
}  // namespace binpick
