#include "engine/sim/synthetic_bin.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "engine/cloud/depth_image_cloud.h"
#include "engine/mesh/embree_scene.h"
#include "engine/sim/bin_drop.h"
#include "engine/sim/depth_png_files.h"
#include "engine/sim/pile_settling.h"

namespace binpick {
namespace {

// A closed torus about +Z_O (major radius R, tube radius r, metres): non-convex, so instances can interlock.
TriangleMesh MakeTorus(double R, double r, int major_steps = 32, int minor_steps = 16) {
  TriangleMesh mesh;
  for (int i = 0; i < major_steps; ++i) {
    const double a = 2.0 * M_PI * i / major_steps;
    for (int j = 0; j < minor_steps; ++j) {
      const double b = 2.0 * M_PI * j / minor_steps;
      mesh.vertices.emplace_back((R + r * std::cos(b)) * std::cos(a), (R + r * std::cos(b)) * std::sin(a),
                                 r * std::sin(b));
    }
  }
  auto index = [&](int i, int j) { return ((i % major_steps) * minor_steps) + (j % minor_steps); };
  for (int i = 0; i < major_steps; ++i) {
    for (int j = 0; j < minor_steps; ++j) {
      mesh.triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      mesh.triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  }
  return mesh;
}

// Area-weighted surface samples plus vertices (fixed seed).
std::vector<Eigen::Vector3d> SurfaceSamples(const TriangleMesh& mesh, int count) {
  std::vector<Eigen::Vector3d> samples = mesh.vertices;
  std::mt19937 rng(77);
  std::uniform_int_distribution<size_t> pick(0, mesh.triangles.size() - 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    const auto& t = mesh.triangles[pick(rng)];
    double a = unit(rng), b = unit(rng);
    if (a + b > 1.0) a = 1.0 - a, b = 1.0 - b;
    samples.push_back(mesh.vertices[t[0]] + a * (mesh.vertices[t[1]] - mesh.vertices[t[0]]) +
                      b * (mesh.vertices[t[2]] - mesh.vertices[t[0]]));
  }
  return samples;
}

SyntheticBinParams PileParams(uint32_t seed, int count) {
  SyntheticBinParams params;
  params.seed = seed;
  params.num_instances = count;
  params.bin_inner_size_m = {0.30, 0.24, 0.15};
  return params;
}

TEST(SyntheticBin, InstancesDoNotPenetrateEachOtherOrTheBinAndRestOnSomething) {
  const TriangleMesh torus = MakeTorus(0.04, 0.012);
  const TriangleMesh box = MakeBoxMesh({0.08, 0.05, 0.02});
  for (const TriangleMesh* part : {&torus, &box}) {
    const SyntheticBinParams params = PileParams(3, 14);
    auto scene = MakeSyntheticBinScene(*part, params);
    ASSERT_TRUE(scene.ok()) << scene.status();
    ASSERT_GE(scene->instances.size(), 10u);
    std::printf("[ figures ] %zu/%d instances dropped in %.1f ms, rendered in %.1f ms\n", scene->instances.size(),
                scene->requested_instances, 1e3 * scene->drop_s, 1e3 * scene->render_s);
    // The bin is 5 touching boxes (8 vertices, 12 triangles each): one id per box keeps the parity test exact.
    std::vector<TriangleMesh> bin_boxes(5);
    for (int k = 0; k < 5; ++k) {
      bin_boxes[k].vertices.assign(scene->bin_mesh_W.vertices.begin() + 8 * k,
                                   scene->bin_mesh_W.vertices.begin() + 8 * k + 8);
      for (int t = 0; t < 12; ++t) {
        const auto& tri = scene->bin_mesh_W.triangles[12 * k + t];
        bin_boxes[k].triangles.push_back({tri[0] - 8 * k, tri[1] - 8 * k, tri[2] - 8 * k});
      }
    }
    const int32_t kFirstBoxId = 1000;
    std::vector<EmbreeSceneMesh> meshes;
    for (int k = 0; k < 5; ++k) meshes.push_back({&bin_boxes[k], Eigen::Isometry3d::Identity(), kFirstBoxId + k});
    for (size_t i = 0; i < scene->instances.size(); ++i) {
      meshes.push_back({part, scene->instances[i].X_WO, static_cast<int32_t>(i + 1)});
    }
    auto world = EmbreeScene::Build(meshes);
    ASSERT_TRUE(world.ok()) << world.status();
    const std::vector<Eigen::Vector3d> samples_O = SurfaceSamples(*part, 3000);
    std::vector<Eigen::AlignedBox3d> bounds_W;
    for (const auto& instance : scene->instances) {
      bounds_W.emplace_back();
      for (const auto& v : part->vertices) bounds_W.back().extend(instance.X_WO * v);
    }
    const Eigen::Vector3d inner = params.bin_inner_size_m;
    int resting = 0;
    for (size_t i = 0; i < scene->instances.size(); ++i) {
      const Eigen::Isometry3d& X_WO = scene->instances[i].X_WO;
      double lowest_gap = 1e9;  // the shortest drop ray from this instance to anything below it
      for (const auto& s_O : samples_O) {
        const Eigen::Vector3d s_W = X_WO * s_O;
        // Inside the bin's inner volume (X_WB = identity): no wall or floor penetrated.
        ASSERT_LE(std::abs(s_W.x()), 0.5 * inner.x());
        ASSERT_LE(std::abs(s_W.y()), 0.5 * inner.y());
        ASSERT_GE(s_W.z(), 0.0);
        for (int k = 0; k < 5; ++k) {
          ASSERT_FALSE(world->IsInside(s_W.cast<float>(), kFirstBoxId + k)) << "instance " << i << " in bin box " << k;
        }
        for (size_t j = 0; j < scene->instances.size(); ++j) {
          if (j == i || !bounds_W[j].contains(s_W)) continue;
          ASSERT_FALSE(world->IsInside(s_W.cast<float>(), static_cast<int32_t>(j + 1)))
              << "instance " << i << " penetrates instance " << j;
        }
        Ray down;
        down.origin_F = s_W.cast<float>();
        down.direction_F = -Eigen::Vector3f::UnitZ();
        down.t_near = 1e-6f;
        const RayHit hit = world->CastRay(down);
        if (hit.hit() && hit.geometry_id != static_cast<int32_t>(i + 1)) {
          lowest_gap = std::min(lowest_gap, static_cast<double>(hit.distance));
        }
      }
      // Lowered until contact: something lies within a few gaps below (or it touches a neighbour's top sideways).
      if (lowest_gap < 4.0 * params.contact_gap_m) ++resting;
    }
    EXPECT_GE(resting, static_cast<int>(scene->instances.size()) * 8 / 10);
  }
}

TEST(SyntheticBin, SameSeedGivesAnIdenticalSceneAndAnotherSeedDoesNot) {
  const TriangleMesh torus = MakeTorus(0.04, 0.012, 24, 12);
  auto a = MakeSyntheticBinScene(torus, PileParams(42, 6));
  auto b = MakeSyntheticBinScene(torus, PileParams(42, 6));
  auto c = MakeSyntheticBinScene(torus, PileParams(43, 6));
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_EQ(a->instances.size(), b->instances.size());
  for (size_t i = 0; i < a->instances.size(); ++i) {
    EXPECT_TRUE(a->instances[i].X_WO.matrix() == b->instances[i].X_WO.matrix()) << i;
    EXPECT_EQ(a->instances[i].visible_pixels, b->instances[i].visible_pixels);
  }
  EXPECT_EQ(cv::norm(a->depth_m, b->depth_m, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::countNonZero(a->instance_id != b->instance_id), 0);
  EXPECT_GT(cv::norm(a->depth_m, c->depth_m, cv::NORM_INF), 0.01);
  EXPECT_FALSE(a->instances[0].X_WO.matrix() == c->instances[0].X_WO.matrix());
}

TEST(SyntheticBin, DepthOfTheEmptyBinFloorIsItsDistanceWithinNoise) {
  SyntheticBinParams params = PileParams(5, 0);
  params.X_WS = DefaultBinSensorPose(params.X_WB, 0.9);  // floor 0.9 m ahead along S +Z
  params.random_dropout_fraction = 0.0;
  auto scene = MakeSyntheticBinScene(MakeBoxMesh({0.05, 0.05, 0.05}), params);
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_TRUE(scene->instances.empty());
  // The central 200 x 160 px see the floor (0.34 m x 0.27 m at 0.9 m; the floor is 0.30 x 0.24 m).
  const cv::Mat centre = scene->depth_m(cv::Rect(320 - 80, 240 - 60, 160, 120));
  ASSERT_EQ(cv::countNonZero(centre), centre.total());
  cv::Scalar mean, stddev;
  cv::meanStdDev(centre, mean, stddev);
  EXPECT_NEAR(mean[0], 0.9, 0.0001);
  EXPECT_NEAR(stddev[0], 0.0005, 0.00005);
  EXPECT_EQ(scene->instance_id.at<int32_t>(240, 320), SyntheticBinScene::kBinLabel);
  // Outside the bin nothing is hit: no return.
  EXPECT_EQ(scene->depth_m.at<float>(0, 0), 0.0f);
  EXPECT_EQ(scene->instance_id.at<int32_t>(0, 0), SyntheticBinScene::kNoHitLabel);
  // Without noise the depth is exact.
  params.depth_sigma_m = 0.0;
  auto exact = MakeSyntheticBinScene(MakeBoxMesh({0.05, 0.05, 0.05}), params);
  ASSERT_TRUE(exact.ok());
  EXPECT_NEAR(exact->depth_m.at<float>(200, 300), 0.9f, 2e-6f);
}

TEST(SyntheticBin, DropsOutGrazingReturnsAndTheRequestedRandomFraction) {
  SyntheticBinParams params = PileParams(6, 0);
  params.random_dropout_fraction = 0.1;
  auto scene = MakeSyntheticBinScene(MakeBoxMesh({0.05, 0.05, 0.05}), params);
  ASSERT_TRUE(scene.ok());
  const cv::Mat centre = scene->depth_m(cv::Rect(260, 200, 120, 80));
  const double dropped = 1.0 - cv::countNonZero(centre) / static_cast<double>(centre.total());
  EXPECT_NEAR(dropped, 0.1, 0.02);
  // Seen from 1 m the inner wall faces are hit at 75-85 deg incidence, the floor at < 15 deg: with grazing
  // dropouts most wall returns vanish while the floor keeps all of its returns.
  params.random_dropout_fraction = 0.0;
  auto grazing = MakeSyntheticBinScene(MakeBoxMesh({0.05, 0.05, 0.05}), params);
  params.grazing_dropout_start_rad = 1.5706;  // effectively off
  params.grazing_dropout_full_rad = 1.5707;
  auto no_grazing = MakeSyntheticBinScene(MakeBoxMesh({0.05, 0.05, 0.05}), params);
  ASSERT_TRUE(grazing.ok() && no_grazing.ok());
  auto count_returns = [](const SyntheticBinScene& s, int* wall, int* floor) {
    *wall = *floor = 0;
    for (int v = 0; v < 480; ++v) {
      for (int u = 0; u < 640; ++u) {
        const float z = s.depth_m.at<float>(v, u);
        if (z <= 0.0f) continue;
        const Eigen::Vector3d p_W = s.X_WS * Eigen::Vector3d((u - 319.5) / 525.0 * z, (v - 239.5) / 525.0 * z, z);
        if (p_W.z() < 0.005) ++*floor;
        else if (p_W.z() > 0.01 && p_W.z() < 0.14) ++*wall;  // below the wall tops (0.15 m): inner wall faces
      }
    }
  };
  int wall_with = 0, floor_with = 0, wall_without = 0, floor_without = 0;
  count_returns(*grazing, &wall_with, &floor_with);
  count_returns(*no_grazing, &wall_without, &floor_without);
  EXPECT_GT(wall_without, 1000);
  EXPECT_LT(wall_with, wall_without / 2);
  EXPECT_EQ(floor_with, floor_without);
}

TEST(SyntheticBin, CloudOfTheRenderedSceneTransformedByXWSLiesInsideTheBin) {
  const TriangleMesh torus = MakeTorus(0.04, 0.012, 24, 12);
  const SyntheticBinParams params = PileParams(8, 10);
  auto scene = MakeSyntheticBinScene(torus, params);
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto cloud_S = SyntheticSceneCloud_S(*scene);
  ASSERT_TRUE(cloud_S.ok()) << cloud_S.status();
  ASSERT_TRUE(cloud_S->organized());
  const PointCloud cloud_W = TransformCloud(*cloud_S, scene->X_WS);
  const double t = params.bin_wall_thickness_m, tol = 0.003;  // 6 sigma of the noise
  Eigen::AlignedBox3d outer_W(
      Eigen::Vector3d(-0.5 * params.bin_inner_size_m.x() - t - tol, -0.5 * params.bin_inner_size_m.y() - t - tol,
                      -tol),
      Eigen::Vector3d(0.5 * params.bin_inner_size_m.x() + t + tol, 0.5 * params.bin_inner_size_m.y() + t + tol,
                      params.bin_inner_size_m.z() + tol));
  int finite = 0, on_parts = 0;
  for (size_t i = 0; i < cloud_W.size(); ++i) {
    const Eigen::Vector3f& p_W = cloud_W.points[i];
    if (!p_W.allFinite()) continue;
    ++finite;
    ASSERT_TRUE(outer_W.contains(p_W.cast<double>())) << p_W.transpose();
    if (scene->instance_id.at<int32_t>(static_cast<int>(i) / 640, static_cast<int>(i) % 640) >= 0) ++on_parts;
  }
  EXPECT_GT(finite, 20000);  // the floor alone is ~157 x 126 px
  EXPECT_GT(on_parts, 5000);
  // X_SO is consistent with X_WO and X_WS.
  for (const auto& instance : scene->instances) {
    EXPECT_TRUE((scene->X_WS * instance.X_SO).matrix().isApprox(instance.X_WO.matrix(), 1e-12));
  }
}

TEST(SyntheticBin, VisibleFractionsCountFirstHitsOverTheSilhouetteAlone) {
  const TriangleMesh torus = MakeTorus(0.04, 0.012, 24, 12);
  auto scene = MakeSyntheticBinScene(torus, PileParams(9, 12));
  ASSERT_TRUE(scene.ok()) << scene.status();
  int labelled = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) labelled += scene->instance_id.at<int32_t>(v, u) >= 0;
  }
  int visible_sum = 0, mostly_visible = 0, partly_hidden = 0;
  for (const auto& instance : scene->instances) {
    visible_sum += instance.visible_pixels;
    EXPECT_GE(instance.visible_fraction, 0.0);
    EXPECT_LE(instance.visible_fraction, 1.0 + 1e-9);
    EXPECT_LE(instance.visible_pixels, instance.silhouette_pixels);
    EXPECT_GT(instance.silhouette_pixels, 100);  // a 104 mm torus at ~0.9 m covers hundreds of pixels
    mostly_visible += instance.visible_fraction > 0.9;
    partly_hidden += instance.visible_fraction < 0.9;
  }
  EXPECT_EQ(visible_sum, labelled);
  EXPECT_GT(mostly_visible, 0);
  EXPECT_GT(partly_hidden, 0);  // a pile hides parts of the lower ones
  // The last one dropped lies on top: nothing covers it.
  EXPECT_GT(scene->instances.back().visible_fraction, 0.95);
}

TEST(SyntheticBin, WritesA16BitPngAndIntrinsicsThatRoundTrip) {
  const TriangleMesh torus = MakeTorus(0.04, 0.012, 24, 12);
  auto scene = MakeSyntheticBinScene(torus, PileParams(10, 4));
  ASSERT_TRUE(scene.ok()) << scene.status();
  const std::string dir = ::testing::TempDir();
  const std::string png_path = dir + "/synthetic_bin_test_depth.png";
  ASSERT_TRUE(WriteDepthPngWithIntrinsics(*scene, png_path, 1e-4).ok());
  const cv::Mat read = cv::imread(png_path, cv::IMREAD_ANYDEPTH);
  ASSERT_EQ(read.type(), CV_16UC1);
  auto cloud_png = DepthImageToCloud(read, 1e-4, scene->camera);
  auto cloud_float = SyntheticSceneCloud_S(*scene);
  ASSERT_TRUE(cloud_png.ok() && cloud_float.ok());
  for (size_t i = 0; i < cloud_png->size(); ++i) {
    const bool a = cloud_png->points[i].allFinite(), b = cloud_float->points[i].allFinite();
    ASSERT_EQ(a, b) << i;
    if (a) {
      ASSERT_NEAR(cloud_png->points[i].z(), cloud_float->points[i].z(), 0.5e-4 + 1e-6);
    }
  }
  std::FILE* json = std::fopen((dir + "/synthetic_bin_test_depth.json").c_str(), "r");
  ASSERT_NE(json, nullptr);
  char text[2048] = {0};
  std::fread(text, 1, sizeof(text) - 1, json);
  std::fclose(json);
  EXPECT_NE(std::string(text).find("\"fx_px\": 525"), std::string::npos) << text;
  EXPECT_NE(std::string(text).find("\"depth_scale_m\": 0.0001"), std::string::npos) << text;
  // 7 m does not fit 16 bits at 0.1 mm.
  cv::Mat far(2, 2, CV_32FC1, cv::Scalar(7.0f));
  EXPECT_EQ(EncodeDepthPng16(far, 1e-4).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(EncodeDepthPng16(far, 1e-3).ok());
}

// How far instance i (of `part` at X_WO[i]) could fall straight down before touching the bin (X_WB = identity) or
// another instance: downward rays from its samples against everything else, upward rays from the others' samples
// against it. The test's own samples, not the engine's.
double FreeDrop(const TriangleMesh& part, const TriangleMesh& bin_W, const std::vector<Eigen::Isometry3d>& X_WO,
                size_t i, const std::vector<Eigen::Vector3d>& samples_O) {
  std::vector<EmbreeSceneMesh> others = {{&bin_W, Eigen::Isometry3d::Identity(), 0}};
  for (size_t j = 0; j < X_WO.size(); ++j) {
    if (j != i) others.push_back({&part, X_WO[j], static_cast<int32_t>(j + 1)});
  }
  auto rest = EmbreeScene::Build(others);
  auto self = EmbreeScene::Build({{&part, X_WO[i], 0}});
  EXPECT_TRUE(rest.ok() && self.ok());
  // Only instances whose bounds overlap i's seen from above can be under it.
  const auto bounds = [&](const Eigen::Isometry3d& X) {
    Eigen::AlignedBox3d b;
    for (const auto& v : part.vertices) b.extend(X * v);
    return b;
  };
  const Eigen::AlignedBox3d bounds_i = bounds(X_WO[i]);
  std::vector<bool> overlaps_xy(X_WO.size());
  for (size_t j = 0; j < X_WO.size(); ++j) {
    const Eigen::AlignedBox3d b = bounds(X_WO[j]);
    overlaps_xy[j] = b.min().x() <= bounds_i.max().x() && b.max().x() >= bounds_i.min().x() &&
                     b.min().y() <= bounds_i.max().y() && b.max().y() >= bounds_i.min().y();
  }
  double drop = 1e9;
  for (const auto& s_O : samples_O) {
    Ray down;
    down.origin_F = (X_WO[i] * s_O).cast<float>();
    down.direction_F = -Eigen::Vector3f::UnitZ();
    const RayHit hit = rest->CastRay(down);
    if (hit.hit()) drop = std::min(drop, static_cast<double>(hit.distance));
    for (size_t j = 0; j < X_WO.size(); ++j) {
      if (j == i || !overlaps_xy[j]) continue;
      Ray up;
      up.origin_F = (X_WO[j] * s_O).cast<float>();
      up.direction_F = Eigen::Vector3f::UnitZ();
      const RayHit up_hit = self->CastRay(up);
      if (up_hit.hit()) drop = std::min(drop, static_cast<double>(up_hit.distance));
    }
  }
  return drop;
}

TEST(SyntheticBin, SettleLowersAPartThatLostItsSupportAndLeavesAPartThatRests) {
  const TriangleMesh box = MakeBoxMesh({0.08, 0.05, 0.02});
  SyntheticBinParams bin = PileParams(1, 0);
  bin.X_WB = Eigen::Translation3d(0.1, -0.2, 0.05) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  const double gap = bin.contact_gap_m;
  // In B: one box flat on the floor, a second one turned by 0.5 rad lying on it, the contact gap between them.
  Eigen::Isometry3d X_B_lower = Eigen::Isometry3d::Identity();
  X_B_lower.translation() = Eigen::Vector3d(0.0, 0.0, 0.01 + gap);
  Eigen::Isometry3d X_B_upper(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  X_B_upper.translation() = Eigen::Vector3d(0.02, 0.01, 0.02 + 2.0 * gap + 0.01);
  const Eigen::Isometry3d X_W_lower = bin.X_WB * X_B_lower, X_W_upper = bin.X_WB * X_B_upper;

  // Both there: each rests on something, nothing moves.
  std::vector<Eigen::Isometry3d> both = {X_W_lower, X_W_upper};
  auto rested = SettleInstances(box, bin, &both);
  ASSERT_TRUE(rested.ok()) << rested.status();
  EXPECT_EQ(rested->moved, 0);
  EXPECT_EQ(rested->passes, 1);
  EXPECT_TRUE(both[0].isApprox(X_W_lower, 1e-12));
  EXPECT_TRUE(both[1].isApprox(X_W_upper, 1e-12));

  // The lower one taken out: the upper one falls to the floor, straight down, orientation kept.
  std::vector<Eigen::Isometry3d> left = {X_W_upper};
  auto fell = SettleInstances(box, bin, &left);
  ASSERT_TRUE(fell.ok()) << fell.status();
  EXPECT_EQ(fell->moved, 1);
  EXPECT_NEAR(fell->max_drop_m, 0.02 + gap, 1e-5);
  const Eigen::Isometry3d X_B_fallen = bin.X_WB.inverse() * left[0];
  EXPECT_TRUE(X_B_fallen.linear().isApprox(X_B_upper.linear(), 1e-9));
  EXPECT_NEAR(X_B_fallen.translation().x(), 0.02, 1e-9);
  EXPECT_NEAR(X_B_fallen.translation().y(), 0.01, 1e-9);
  EXPECT_NEAR(X_B_fallen.translation().z(), 0.01 + gap, 1e-5);  // resting on the floor, the gap kept
}

TEST(SyntheticBin, SettlingAPileAfterTakingOutItsBottomPartsLeavesEveryPartRestingAndNoneInsideAnother) {
  const TriangleMesh torus = MakeTorus(0.04, 0.012, 24, 12);
  const TriangleMesh box = MakeBoxMesh({0.08, 0.05, 0.02});
  for (const bool tip : {false, true}) {
    for (const TriangleMesh* part : {&torus, &box}) {
      const SyntheticBinParams params = PileParams(3, 12);
      SettleParams settle;
      settle.tip = tip;
      auto scene = MakeSyntheticBinScene(*part, params);
      ASSERT_TRUE(scene.ok()) << scene.status();
      ASSERT_GE(scene->instances.size(), 10u);
      // The first four dropped lie at the bottom of the pile: take them out.
      std::vector<Eigen::Isometry3d> X_WO;
      for (size_t i = 4; i < scene->instances.size(); ++i) X_WO.push_back(scene->instances[i].X_WO);
      const std::vector<Eigen::Vector3d> samples_O = SurfaceSamples(*part, 12000);
      double largest_free_drop = 0.0;
      for (size_t i = 0; i < X_WO.size(); ++i) {
        largest_free_drop = std::max(largest_free_drop, FreeDrop(*part, scene->bin_mesh_W, X_WO, i, samples_O));
      }
      EXPECT_GT(largest_free_drop, 0.005) << "the test needs parts that lost their support";
      std::vector<Eigen::Isometry3d> settled = X_WO;
      auto result = SettleInstances(*part, params, &settled, settle);
      ASSERT_TRUE(result.ok()) << result.status();
      std::printf("[ figures ] tip %d: %d of %zu moved in %d passes, %d tip steps (largest drop %.1f mm) in %.1f ms\n",
                  tip, result->moved, settled.size(), result->passes, result->tip_steps, 1e3 * result->max_drop_m,
                  1e3 * result->settle_s);
      EXPECT_GE(result->moved, 1);
      EXPECT_LT(result->passes, 8);
      // Deterministic.
      std::vector<Eigen::Isometry3d> again = X_WO;
      ASSERT_TRUE(SettleInstances(*part, params, &again, settle).ok());
      for (size_t i = 0; i < settled.size(); ++i) EXPECT_TRUE(settled[i].matrix() == again[i].matrix()) << i;
      // Without tipping: orientation kept, moved straight down only, never up.
      for (size_t i = 0; i < settled.size() && !tip; ++i) {
        EXPECT_TRUE(settled[i].linear().isApprox(X_WO[i].linear(), 1e-12)) << i;
        EXPECT_NEAR(settled[i].translation().x(), X_WO[i].translation().x(), 1e-12);
        EXPECT_NEAR(settled[i].translation().y(), X_WO[i].translation().y(), 1e-12);
        EXPECT_LE(settled[i].translation().z(), X_WO[i].translation().z());
      }
      // Every part now rests (within 1 mm of the floor or another part below it), inside the bin, and no part
      // enters another (beyond 0.1 mm).
      std::vector<EmbreeSceneMesh> meshes;
      std::vector<Eigen::AlignedBox3d> settled_bounds(settled.size());
      for (size_t i = 0; i < settled.size(); ++i) {
        meshes.push_back({part, settled[i], static_cast<int32_t>(i + 1)});
        for (const auto& v : part->vertices) settled_bounds[i].extend(settled[i] * v);
      }
      auto world = EmbreeScene::Build(meshes);
      ASSERT_TRUE(world.ok()) << world.status();
      for (size_t i = 0; i < settled.size(); ++i) {
        {
          Eigen::AlignedBox3d b;
          for (const auto& v : part->vertices) b.extend(settled[i] * v);
          EXPECT_LT(FreeDrop(*part, scene->bin_mesh_W, settled, i, samples_O), 0.001)
              << "instance " << i << " floats; bounds " << b.min().transpose() << " / " << b.max().transpose();
        }
        for (const auto& s_O : samples_O) {
          const Eigen::Vector3d s_W = settled[i] * s_O;
          ASSERT_GE(s_W.z(), 0.0);
          ASSERT_LE(std::abs(s_W.x()), 0.5 * params.bin_inner_size_m.x());
          for (size_t j = 0; j < settled.size(); ++j) {
            if (j == i || !settled_bounds[j].contains(s_W)) continue;
            if (world->IsInside(s_W.cast<float>(), static_cast<int32_t>(j + 1))) {
              auto other = EmbreeScene::Build({{part, settled[j], 0}});
              double depth = 1e9;
              for (int a = 0; a < 6; ++a) {
                Ray r;
                r.origin_F = s_W.cast<float>();
                r.direction_F = Eigen::Vector3f::Zero();
                r.direction_F(a / 2) = a % 2 ? -1.0f : 1.0f;
                const RayHit h = other->CastRay(r);
                if (h.hit()) depth = std::min(depth, static_cast<double>(h.distance));
              }
              // The contact search's resolution (samples ~2 mm apart, 0.5 mm gap): a nick of curved surfaces between
              // samples, never deeper than 0.1 mm (the axis-ray distance bounds the depth from above).
              EXPECT_LT(depth, 1e-4) << "instance " << i << " penetrates instance " << j;
            }
          }
        }
      }
    }
  }
}

// Tipping: a box resting on one long edge, tilted 30 deg, falls over onto its large face; a box standing on its
// small end face (centre of mass above it) stays; with tip off the tilted one only comes down.
TEST(SyntheticBin, SettleTipsAPartOnAnEdgeOntoAFaceAndLeavesAStablePartStanding) {
  const TriangleMesh box = MakeBoxMesh({0.08, 0.05, 0.02});
  const SyntheticBinParams bin = PileParams(1, 0);
  const double gap = bin.contact_gap_m;
  const auto lowest_z = [&box](const Eigen::Isometry3d& X_WO) {
    double z = 1e9;
    for (const auto& v : box.vertices) z = std::min(z, (X_WO * v).z());
    return z;
  };
  Eigen::Isometry3d X_tilted(Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()));
  X_tilted.translation() = Eigen::Vector3d(-0.05, 0.0, 0.0);
  X_tilted.translation().z() += 0.004 - lowest_z(X_tilted);  // 4 mm above the floor
  Eigen::Isometry3d X_standing(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));  // on a 50 x 20 face
  X_standing.translation() = Eigen::Vector3d(0.07, 0.0, 0.0);
  X_standing.translation().z() += gap - lowest_z(X_standing);
  for (const bool tip : {true, false}) {
    SettleParams settle;
    settle.tip = tip;
    std::vector<Eigen::Isometry3d> X_WO = {X_tilted, X_standing};
    auto result = SettleInstances(box, bin, &X_WO, settle);
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_TRUE(X_WO[1].isApprox(X_standing, 1e-12)) << "a stable part does not move";
    EXPECT_NEAR(lowest_z(X_WO[0]), gap, 2e-4);
    const double up_z = std::abs(X_WO[0].linear()(2, 2));  // +Z_O (the 80 x 50 face normal) against +Z_W
    if (tip) {
      EXPECT_GT(up_z, std::cos(3.0 * M_PI / 180.0)) << "lies flat";
      EXPECT_GE(result->tip_steps, 3);
      EXPECT_EQ(result->moved, 1);
    } else {
      EXPECT_TRUE(X_WO[0].linear().isApprox(X_tilted.linear(), 1e-12));
      EXPECT_EQ(result->tip_steps, 0);
    }
  }
}

TEST(SyntheticBin, DropInstancesPlacesExactlyTheInstancesOfTheScene) {
  const TriangleMesh torus = MakeTorus(0.04, 0.012, 24, 12);
  auto scene = MakeSyntheticBinScene(torus, PileParams(42, 6));
  auto poses = DropInstances(torus, PileParams(42, 6));
  ASSERT_TRUE(scene.ok() && poses.ok());
  ASSERT_EQ(poses->size(), scene->instances.size());
  for (size_t i = 0; i < poses->size(); ++i) EXPECT_TRUE((*poses)[i].matrix() == scene->instances[i].X_WO.matrix());
}

TEST(SyntheticBin, RejectsAPartInMillimetresAndBadParameters) {
  TriangleMesh torus_mm = MakeTorus(40.0, 12.0, 12, 6);
  EXPECT_EQ(MakeSyntheticBinScene(torus_mm, PileParams(1, 3)).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeSyntheticBinScene(TriangleMesh{}, PileParams(1, 3)).status().code(),
            absl::StatusCode::kInvalidArgument);
  SyntheticBinParams params = PileParams(1, -1);
  EXPECT_EQ(MakeSyntheticBinScene(MakeBoxMesh({0.05, 0.05, 0.05}), params).status().code(),
            absl::StatusCode::kInvalidArgument);
  params = PileParams(1, 1);
  params.X_WS = DefaultBinSensorPose(params.X_WB, -0.5);  // below the floor
  EXPECT_EQ(MakeSyntheticBinScene(MakeBoxMesh({0.05, 0.05, 0.05}), params).status().code(),
            absl::StatusCode::kInvalidArgument);
  params = PileParams(1, 1);
  params.camera.fx_px = -1.0;
  EXPECT_EQ(MakeSyntheticBinScene(MakeBoxMesh({0.05, 0.05, 0.05}), params).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
