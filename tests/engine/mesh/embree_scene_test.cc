#include "engine/mesh/embree_scene.h"

#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace binpick {
namespace {

Ray MakeRay(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction) {
  Ray ray;
  ray.origin_F = origin;
  ray.direction_F = direction;
  return ray;
}

TEST(EmbreeScene, HitsBoxFaceAtKnownDistanceWithOutwardNormal) {
  const TriangleMesh box = MakeBoxMesh({0.2, 0.2, 0.2});
  Eigen::Isometry3d X_FM = Eigen::Isometry3d::Identity();
  X_FM.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);  // box spans z in [0.9, 1.1]
  auto scene = EmbreeScene::Build({{&box, X_FM, 7}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  const RayHit hit = scene->CastRay(MakeRay({0.01f, -0.02f, 0.0f}, {0.0f, 0.0f, 1.0f}));
  ASSERT_TRUE(hit.hit());
  EXPECT_NEAR(hit.distance, 0.9f, 1e-6f);
  EXPECT_EQ(hit.geometry_id, 7);
  EXPECT_GE(hit.primitive_id, 0);
  EXPECT_LT(hit.primitive_id, 12);
  EXPECT_NEAR(hit.normal_F.z(), -1.0f, 1e-6f);  // the -z face, seen from outside
  EXPECT_TRUE(hit.front_face({0.0f, 0.0f, 1.0f}));
  // From inside the box the closest hit is the far (+z) face, seen from behind.
  const RayHit inner = scene->CastRay(MakeRay({0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 1.0f}));
  ASSERT_TRUE(inner.hit());
  EXPECT_NEAR(inner.distance, 0.1f, 1e-6f);
  EXPECT_FALSE(inner.front_face({0.0f, 0.0f, 1.0f}));
  EXPECT_EQ(scene->num_triangles(), 12);
  EXPECT_NEAR(scene->bounds_F().min().z(), 0.9, 1e-12);
}

TEST(EmbreeScene, ReportsTheClosestOfSeveralMeshesAndMissesElsewhere) {
  const TriangleMesh box = MakeBoxMesh({0.1, 0.1, 0.1});
  Eigen::Isometry3d near = Eigen::Isometry3d::Identity(), far = Eigen::Isometry3d::Identity();
  near.translation() = Eigen::Vector3d(0, 0, 0.5);
  far.translation() = Eigen::Vector3d(0, 0, 1.0);
  auto scene = EmbreeScene::Build({{&box, far, 2}, {&box, near, 1}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_EQ(scene->num_meshes(), 2);
  EXPECT_EQ(scene->CastRay(MakeRay({0, 0, 0}, {0, 0, 1})).geometry_id, 1);
  EXPECT_EQ(scene->CastRay(MakeRay({0, 0, 2}, {0, 0, -1})).geometry_id, 2);
  EXPECT_FALSE(scene->CastRay(MakeRay({0.5f, 0, 0}, {0, 0, 1})).hit());
  Ray short_ray = MakeRay({0, 0, 0}, {0, 0, 1});
  short_ray.t_far = 0.4f;  // stops before the near box
  EXPECT_FALSE(scene->CastRay(short_ray).hit());
  EXPECT_FALSE(scene->Occluded(short_ray));
  short_ray.t_far = 0.46f;
  EXPECT_TRUE(scene->Occluded(short_ray));
  EXPECT_EQ(scene->CountCrossings(MakeRay({0, 0, 0}, {0, 0, 1}), 1), 2);
  EXPECT_EQ(scene->CountCrossings(MakeRay({0, 0, 0}, {0, 0, 1}), 2), 2);
}

TEST(EmbreeScene, BatchedRaysGiveTheSameHitsAsSingleRays) {
  const TriangleMesh box = MakeBoxMesh({0.3, 0.2, 0.1});
  Eigen::Isometry3d X_FM(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  auto scene = EmbreeScene::Build({{&box, X_FM, 0}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uniform(-0.3f, 0.3f);
  std::vector<Ray> rays;
  for (int i = 0; i < 1001; ++i) {  // not a multiple of 16: the last packet is partial
    rays.push_back(MakeRay({uniform(rng), uniform(rng), -1.0f},
                           Eigen::Vector3f(uniform(rng), uniform(rng), 1.0f).normalized()));
  }
  std::vector<RayHit> hits;
  scene->CastRays(rays, &hits);
  ASSERT_EQ(hits.size(), rays.size());
  int hit_count = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const RayHit single = scene->CastRay(rays[i]);
    ASSERT_EQ(single.geometry_id, hits[i].geometry_id) << i;
    if (single.hit()) {
      ++hit_count;
      EXPECT_NEAR(single.distance, hits[i].distance, 1e-6f);
      EXPECT_EQ(single.primitive_id, hits[i].primitive_id);
    }
  }
  EXPECT_GT(hit_count, 100);
  EXPECT_LT(hit_count, 1001);
}

// Embree's SSE4.2, AVX2 and AVX-512 kernels return the same hit a few ulps apart, so a depth image rendered on one
// CPU differed from another's and so did every search on it. The distance is the hit triangle's plane, in double:
// bit for bit the same whatever the instruction set (ctest runs this under each, BINPICK_EMBREE_ISA), single rays
// and 16-wide packets alike.
TEST(EmbreeScene, HitDistanceIsTheHitTrianglesPlaneInDoubleBitForBit) {
  TriangleMesh soup;  // 400 random triangles in front of a pinhole
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> uniform(-0.3f, 0.3f);
  for (int t = 0; t < 400; ++t) {
    const Eigen::Vector3d c(uniform(rng), uniform(rng), 0.5 + uniform(rng));
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(c + 0.3 * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)));
    soup.triangles.push_back({3 * t, 3 * t + 1, 3 * t + 2});
  }
  auto scene = EmbreeScene::Build({{&soup, Eigen::Isometry3d::Identity(), 0}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  std::vector<Ray> rays;
  for (int v = 0; v < 60; ++v) {
    for (int u = 0; u < 80; ++u) rays.push_back(MakeRay({0, 0, 0}, {(u - 40) / 60.0f, (v - 30) / 60.0f, 1.0f}));
  }
  std::vector<RayHit> packed;
  scene->CastRays(rays, &packed);
  int hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const RayHit single = scene->CastRay(rays[i]);
    if (!single.hit()) continue;
    ++hits;
    const auto& tri = soup.triangles[single.primitive_id];
    // The vertices as the scene holds them (float), the plane in double, each sum in one written-out order.
    const Eigen::Vector3f a = soup.vertices[tri[0]].cast<float>(), b = soup.vertices[tri[1]].cast<float>(),
                          c = soup.vertices[tri[2]].cast<float>();
    const double ux = double{b.x()} - a.x(), uy = double{b.y()} - a.y(), uz = double{b.z()} - a.z();
    const double vx = double{c.x()} - a.x(), vy = double{c.y()} - a.y(), vz = double{c.z()} - a.z();
    const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    const Eigen::Vector3f& d = rays[i].direction_F;
    const float expected = static_cast<float>((nx * a.x() + ny * a.y() + nz * a.z()) /
                                              (nx * d.x() + ny * d.y() + nz * d.z()));
    ASSERT_EQ(single.distance, expected) << "ray " << i;
    ASSERT_EQ(packed[i].distance, expected) << "ray " << i;
  }
  EXPECT_GT(hits, 1000);
}

TEST(EmbreeScene, TellsPointsInsideAClosedMeshFromPointsOutside) {
  const TriangleMesh box = MakeBoxMesh({0.2, 0.1, 0.05});
  Eigen::Isometry3d X_FM(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()));
  X_FM.translation() = Eigen::Vector3d(0.1, 0.0, 0.3);
  auto scene = EmbreeScene::Build({{&box, X_FM, 4}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uniform(-0.15, 0.15);
  int inside = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p_M(uniform(rng), uniform(rng), 0.5 * uniform(rng));
    const bool truth = std::abs(p_M.x()) < 0.1 && std::abs(p_M.y()) < 0.05 && std::abs(p_M.z()) < 0.025;
    inside += truth;
    ASSERT_EQ(scene->IsInside((X_FM * p_M).cast<float>(), 4), truth) << p_M.transpose();
    ASSERT_FALSE(scene->IsInside((X_FM * p_M).cast<float>(), 5));  // another id: never inside
  }
  EXPECT_GT(inside, 50);
}

TEST(EmbreeScene, ConcurrentCastsFromThreadsMatchSerialCasts) {
  const TriangleMesh box = MakeBoxMesh({0.2, 0.2, 0.2});
  auto scene = EmbreeScene::Build({{&box, Eigen::Isometry3d::Identity(), 0}});
  ASSERT_TRUE(scene.ok()) << scene.status();
  std::vector<Ray> rays;
  for (int i = 0; i < 4000; ++i) {
    const int row = i / 64, column = i % 64;  // a 64-wide grid
    rays.push_back(MakeRay({-0.15f + 0.3f * column / 63.0f, -0.15f + 0.3f * row / 63.0f, -1.0f}, {0, 0, 1}));
  }
  std::vector<RayHit> serial;
  scene->CastRays(rays, &serial);
  std::vector<std::vector<RayHit>> parallel(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      parallel[t].resize(rays.size());
      for (size_t i = 0; i < rays.size(); ++i) parallel[t][i] = scene->CastRay(rays[i]);
    });
  }
  for (auto& thread : threads) thread.join();
  for (int t = 0; t < 4; ++t) {
    for (size_t i = 0; i < rays.size(); ++i) {
      ASSERT_EQ(parallel[t][i].geometry_id, serial[i].geometry_id);
      ASSERT_EQ(parallel[t][i].distance, serial[i].distance);
    }
  }
}

TEST(EmbreeScene, RejectsMissingEmptyBadIndexAndNegativeIdMeshes) {
  EXPECT_EQ(EmbreeScene::Build({}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(EmbreeScene::Build({{nullptr, Eigen::Isometry3d::Identity(), 0}}).status().code(),
            absl::StatusCode::kInvalidArgument);
  TriangleMesh empty;
  EXPECT_EQ(EmbreeScene::Build({{&empty, Eigen::Isometry3d::Identity(), 0}}).status().code(),
            absl::StatusCode::kInvalidArgument);
  TriangleMesh bad = MakeBoxMesh({1, 1, 1});
  bad.triangles[3][1] = 8;
  EXPECT_EQ(EmbreeScene::Build({{&bad, Eigen::Isometry3d::Identity(), 0}}).status().code(),
            absl::StatusCode::kInvalidArgument);
  const TriangleMesh box = MakeBoxMesh({1, 1, 1});
  EXPECT_EQ(EmbreeScene::Build({{&box, Eigen::Isometry3d::Identity(), -3}}).status().code(),
            absl::StatusCode::kInvalidArgument);
  TriangleMesh nan_mesh = box;
  nan_mesh.vertices[2].x() = std::nan("");
  EXPECT_EQ(EmbreeScene::Build({{&nan_mesh, Eigen::Isometry3d::Identity(), 0}}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
