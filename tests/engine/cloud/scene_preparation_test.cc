#include "engine/cloud/scene_preparation.h"

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "engine/cloud/depth_image_cloud.h"

namespace binpick {
namespace {

// An unorganized grid of points on the plane z = depth in S, spacing `step`, with 1 mm spacing default.
PointCloud PlaneCloud_S(int n, double step, double depth) {
  PointCloud cloud;
  const int centre = n / 2;  // the grid index at x = y = 0
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      cloud.points.emplace_back(static_cast<float>((i - centre) * step), static_cast<float>((j - centre) * step),
                                static_cast<float>(depth));
    }
  }
  return cloud;
}

// An organized cloud of a plane tilted 30 deg about X, 0.8 m ahead, seen by the default 640 x 480 camera.
PointCloud TiltedPlaneOrganized_S(Eigen::Vector3f* plane_normal_S) {
  PinholeCamera camera;
  const Eigen::Vector3d n = Eigen::Vector3d(0.0, std::sin(0.5236), -std::cos(0.5236));  // facing the sensor
  const double d = 0.8;  // plane n . p = -d
  cv::Mat depth(camera.height_px, camera.width_px, CV_32FC1);
  for (int v = 0; v < camera.height_px; ++v) {
    for (int u = 0; u < camera.width_px; ++u) {
      const Eigen::Vector3d ray((u - camera.cx_px) / camera.fx_px, (v - camera.cy_px) / camera.fy_px, 1.0);
      depth.at<float>(v, u) = static_cast<float>(-d / n.dot(ray));
    }
  }
  *plane_normal_S = n.cast<float>();
  return *DepthImageToCloud(depth, 1.0, camera);
}

TEST(ScenePreparation, CropsToTheWorldBoxGivenTheSensorPose) {
  PointCloud cloud_S = PlaneCloud_S(21, 0.01, 1.0);  // x, y in [-0.1, 0.1], z = 1 in S
  ScenePreparationParams params;
  // Sensor 1 m above the world origin looking down: S +Z = -Z_W, so the plane is at z_W = 0.
  params.X_WS.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  params.X_WS.translation() = Eigen::Vector3d(0, 0, 1);
  params.roi_W = Eigen::AlignedBox3d(Eigen::Vector3d(-0.005, -0.1, -0.01), Eigen::Vector3d(0.105, 0.105, 0.01));
  params.normal_method = NormalMethod::kKNeighbours;
  auto prepared = PrepareScene(cloud_S, params);
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_EQ(prepared->input_points, 441);
  EXPECT_EQ(prepared->after_crop, 11 * 21);  // x_W in {0, 0.01, ..., 0.1}
  for (const auto& p_S : prepared->cloud_S.points) EXPECT_GE((params.X_WS * p_S.cast<double>()).x(), -0.005);
  // A box below the plane keeps nothing: an empty result, not an error.
  params.roi_W = Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, -0.5), Eigen::Vector3d(1, 1, -0.1));
  prepared = PrepareScene(cloud_S, params);
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_TRUE(prepared->cloud_S.empty());
}

// The box in S is applied to the points as they are, whatever X_WS says; with both boxes a point must lie in both.
TEST(ScenePreparation, CropsToTheSensorBoxWithoutThePoseAndToBothBoxesTogether) {
  PointCloud cloud_S = PlaneCloud_S(21, 0.01, 1.0);  // x, y in [-0.1, 0.1], z = 1 in S
  ScenePreparationParams params;
  params.X_WS.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  params.X_WS.translation() = Eigen::Vector3d(0, 0, 1);
  params.roi_S = Eigen::AlignedBox3d(Eigen::Vector3d(-0.105, -0.005, 0.9), Eigen::Vector3d(0.105, 0.105, 1.1));
  params.normal_method = NormalMethod::kKNeighbours;
  auto prepared = PrepareScene(cloud_S, params);
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_EQ(prepared->after_crop, 21 * 11);  // y_S in {0, 0.01, ..., 0.1}
  for (const auto& p_S : prepared->cloud_S.points) EXPECT_GE(p_S.y(), -0.005f);
  // And x_W = x_S >= -0.005 through the world box: the quarter x, y >= 0.
  params.roi_W = Eigen::AlignedBox3d(Eigen::Vector3d(-0.005, -0.2, -0.01), Eigen::Vector3d(0.2, 0.2, 0.01));
  prepared = PrepareScene(cloud_S, params);
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_EQ(prepared->after_crop, 11 * 11);
  params.roi_W.reset();
  params.roi_S = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.1, 0.1, std::nan("")));
  EXPECT_EQ(PrepareScene(cloud_S, params).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ScenePreparation, VoxelSubsamplingKeepsOneCentroidPerOccupiedVoxel) {
  PointCloud cloud_S = PlaneCloud_S(40, 0.001, 0.5);  // 40 x 40 points, 1 mm apart
  ScenePreparationParams params;
  params.voxel_size_m = 0.00395;  // 4 x 4 points per voxel, no point within 0.05 mm of a voxel face
  params.normal_method = NormalMethod::kKNeighbours;
  auto prepared = PrepareScene(cloud_S, params);
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_EQ(prepared->after_subsampling, 100);
  EXPECT_EQ(prepared->cloud_S.size(), 100u);
  // Centroids sit at the middle of 4 points: x = -0.0185 + 4 mm * k.
  for (const auto& p : prepared->cloud_S.points) {
    const double k = (p.x() + 0.0185) / 0.004;
    EXPECT_NEAR(k, std::round(k), 1e-3);
    EXPECT_NEAR(p.z(), 0.5f, 1e-6f);
  }
}

TEST(ScenePreparation, OrientsKNeighbourNormalsTowardTheSensor) {
  PointCloud cloud_S = PlaneCloud_S(30, 0.002, 0.7);
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.0002f);
  for (auto& p : cloud_S.points) p.z() += noise(rng);
  cloud_S.normals.assign(cloud_S.size(), Eigen::Vector3f(0, 0, 1));  // away from the sensor: must be recomputed
  ScenePreparationParams params;
  params.normal_method = NormalMethod::kKNeighbours;
  auto prepared = PrepareScene(cloud_S, params);
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  ASSERT_EQ(prepared->cloud_S.size(), cloud_S.size());
  for (size_t i = 0; i < prepared->cloud_S.size(); ++i) {
    EXPECT_GT(-prepared->cloud_S.normals[i].z(), 0.95f) << i;
    EXPECT_GE(prepared->cloud_S.normals[i].dot(-prepared->cloud_S.points[i]), 0.0f);
  }
}

TEST(ScenePreparation, KeepsFileNormalsButTurnsThemTowardTheSensor) {
  PointCloud cloud_S = PlaneCloud_S(10, 0.01, 1.0);
  cloud_S.normals.assign(cloud_S.size(), Eigen::Vector3f(0, 0, 2));
  auto prepared = PrepareScene(cloud_S, {});
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_EQ(prepared->normals_flipped, 100);
  for (const auto& n : prepared->cloud_S.normals) EXPECT_NEAR(n.z(), -1.0f, 1e-6f);
}

TEST(ScenePreparation, PixelWindowNormalsOfATiltedPlaneMatchItsNormal) {
  Eigen::Vector3f plane_normal_S;
  const PointCloud cloud_S = TiltedPlaneOrganized_S(&plane_normal_S);
  ScenePreparationParams params;
  params.voxel_size_m = 0.003;
  auto prepared = PrepareScene(cloud_S, params);  // kAuto on an organized cloud = pixel window
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_FALSE(prepared->used_integral_image);
  EXPECT_GT(prepared->cloud_S.size(), 10000u);
  EXPECT_LT(prepared->dropped_without_normal, prepared->after_subsampling / 10);
  for (size_t i = 0; i < prepared->cloud_S.size(); i += 7) {
    ASSERT_GT(prepared->cloud_S.normals[i].dot(plane_normal_S), 0.999f) << i;
  }
}

TEST(ScenePreparation, PixelWindowNormalsDoNotMixAcrossADepthStep) {
  // A 640x480 floor at 1 m with a raised square block top at 0.95 m in the middle: every normal near the step's
  // edge, on either side, still points straight at the sensor (neighbours across the step are > radius away).
  PointCloud cloud_S;
  cloud_S.width = 640;
  cloud_S.height = 480;
  const float f = 600.0f;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const bool top = std::abs(u - 320) < 100 && std::abs(v - 240) < 100;
      const float z = top ? 0.95f : 1.0f;
      cloud_S.points.emplace_back((u - 320) * z / f, (v - 240) * z / f, z);
    }
  }
  ScenePreparationParams params;
  params.voxel_size_m = 0.004;
  auto prepared = PrepareScene(cloud_S, params);
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  for (size_t i = 0; i < prepared->cloud_S.size(); ++i) {
    ASSERT_LT(prepared->cloud_S.normals[i].z(), -0.999f) << prepared->cloud_S.points[i].transpose();
  }
}

TEST(ScenePreparation, IntegralImageNormalsOfATiltedPlaneMatchItsNormal) {
  Eigen::Vector3f plane_normal_S;
  const PointCloud cloud_S = TiltedPlaneOrganized_S(&plane_normal_S);
  ScenePreparationParams params;
  params.voxel_size_m = 0.003;
  params.normal_method = NormalMethod::kIntegralImage;
  const auto start = std::chrono::steady_clock::now();
  auto prepared = PrepareScene(cloud_S, params);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_TRUE(prepared->used_integral_image);
  EXPECT_EQ(prepared->input_points, 640 * 480);
  EXPECT_GT(prepared->cloud_S.size(), 10000u);
  EXPECT_LT(prepared->dropped_without_normal, prepared->after_subsampling / 10);
  for (size_t i = 0; i < prepared->cloud_S.size(); i += 7) {
    ASSERT_GT(prepared->cloud_S.normals[i].dot(plane_normal_S), 0.999f) << i;
  }
  std::printf("[ figures ] 640x480 organized: integral normals %.1f ms, crop %.1f ms, voxel %.1f ms, total %.1f ms "
              "(%lld -> %lld points)\n",
              1e3 * prepared->normals_s, 1e3 * prepared->crop_s, 1e3 * prepared->subsample_s, 1e3 * seconds,
              static_cast<long long>(prepared->input_points), static_cast<long long>(prepared->cloud_S.size()));
  // The same cloud as unorganized with k-neighbour normals gives the same orientation.
  PointCloud unorganized = cloud_S;
  unorganized.width = unorganized.height = 0;
  params.normal_method = NormalMethod::kKNeighbours;
  auto knn = PrepareScene(unorganized, params);
  ASSERT_TRUE(knn.ok()) << knn.status();
  EXPECT_FALSE(knn->used_integral_image);
  for (size_t i = 0; i < knn->cloud_S.size(); i += 7) ASSERT_GT(knn->cloud_S.normals[i].dot(plane_normal_S), 0.999f);
  std::printf("[ figures ] 640x480 as unorganized, 3 mm voxels: k=12 normals %.1f ms on %lld points\n",
              1e3 * knn->normals_s, static_cast<long long>(knn->after_subsampling));
}

// A 640 x 480 depth image (f = 600 px) of a floor 1 m away with a block on it (top 30 mm higher), a ball (60 mm) and a
// ramp tilted 35 deg: flat faces, steps, a curved surface, as a bin's parts give.
PointCloud BlocksBallAndRampOrganized_S() {
  PointCloud cloud_S;
  cloud_S.width = 640;
  cloud_S.height = 480;
  const float f = 600.0f;
  const Eigen::Vector3f ball(0.12f, -0.08f, 0.96f);
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3f ray((u - 320) / f, (v - 240) / f, 1.0f);
      float z = 1.0f;
      if (std::abs(u - 200) < 90 && std::abs(v - 240) < 70) z = 0.97f;
      if (u > 420 && v > 300) z = std::min(z, 1.0f - std::tan(0.61f) * (u - 420) * z / f);  // the ramp, approx.
      // The ball: the nearer intersection of the ray with the sphere, when it is nearer than the rest.
      const float b = ray.dot(ball), c = ball.squaredNorm() - 0.03f * 0.03f, a = ray.squaredNorm();
      const float disc = b * b - a * c;
      if (disc > 0.0f) z = std::min(z, (b - std::sqrt(disc)) / a);
      cloud_S.points.push_back(ray * z);
    }
  }
  return cloud_S;
}

// A laser scanner's cloud is the same points without the grid. Its normals are the organized cloud's (the pixel
// window's: the PCA of the points within 1.5 voxels in 3D) found on a voxel grid instead, so the two preparations
// give the same points and, but for rounding, the same normals; k neighbours among the voxel centroids (before) blur
// every edge and step over the neighbouring voxels.
TEST(ScenePreparation, AnUnorganizedScannerCloudGetsTheNormalsOfItsDepthImage) {
  const PointCloud organized = BlocksBallAndRampOrganized_S();
  PointCloud unorganized;
  for (const Eigen::Vector3f& p : organized.points) {
    if (p.allFinite()) unorganized.points.push_back(p);
  }
  ScenePreparationParams params;
  params.voxel_size_m = 0.004;
  absl::StatusOr<PreparedScene> pixel = PrepareScene(organized, params);
  absl::StatusOr<PreparedScene> voxel = PrepareScene(unorganized, params);
  ASSERT_TRUE(pixel.ok() && voxel.ok());
  ASSERT_GT(voxel->cloud_S.size(), 10000u);
  // Matched by position (the same voxels and centroids).
  std::map<std::array<float, 3>, Eigen::Vector3f> pixel_normal;
  for (size_t i = 0; i < pixel->cloud_S.size(); ++i) {
    const Eigen::Vector3f& p = pixel->cloud_S.points[i];
    pixel_normal[{p.x(), p.y(), p.z()}] = pixel->cloud_S.normals[i];
  }
  int matched = 0, agree = 0;
  for (size_t i = 0; i < voxel->cloud_S.size(); ++i) {
    const Eigen::Vector3f& p = voxel->cloud_S.points[i];
    const auto it = pixel_normal.find({p.x(), p.y(), p.z()});
    if (it == pixel_normal.end()) continue;
    ++matched;
    agree += it->second.dot(voxel->cloud_S.normals[i]) > std::cos(1.0f * static_cast<float>(M_PI) / 180.0f);
  }
  EXPECT_GE(matched, static_cast<int>(0.99 * static_cast<double>(pixel->cloud_S.size())));
  EXPECT_GE(agree, static_cast<int>(0.995 * matched)) << agree << " of " << matched << " within 1 deg";
  std::printf("[ figures ] 640x480 unorganized vs organized, 4 mm voxels: %d of %d normals within 1 deg; normals "
              "%.1f vs %.1f ms\n", agree, matched, 1e3 * voxel->normals_s, 1e3 * pixel->normals_s);
}

TEST(ScenePreparation, SameInputGivesBitIdenticalOutput) {
  PointCloud cloud_S = PlaneCloud_S(50, 0.001, 0.6);
  std::mt19937 rng(9);
  std::normal_distribution<float> noise(0.0f, 0.0005f);
  for (auto& p : cloud_S.points) p.z() += noise(rng);
  ScenePreparationParams params;
  params.voxel_size_m = 0.002;
  params.num_threads = 2;
  auto a = PrepareScene(cloud_S, params);
  auto b = PrepareScene(cloud_S, params);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->cloud_S.size(), b->cloud_S.size());
  for (size_t i = 0; i < a->cloud_S.size(); ++i) {
    ASSERT_EQ(a->cloud_S.points[i], b->cloud_S.points[i]);
    ASSERT_EQ(a->cloud_S.normals[i], b->cloud_S.normals[i]);
  }
}

TEST(ScenePreparation, RejectsEmptyAllNaNAndBadParameters) {
  EXPECT_EQ(PrepareScene(PointCloud{}, {}).status().code(), absl::StatusCode::kInvalidArgument);
  PointCloud nan_cloud;
  nan_cloud.points.assign(10, Eigen::Vector3f::Constant(std::nanf("")));
  EXPECT_EQ(PrepareScene(nan_cloud, {}).status().code(), absl::StatusCode::kInvalidArgument);
  const PointCloud cloud_S = PlaneCloud_S(5, 0.01, 1.0);
  ScenePreparationParams params;
  params.voxel_size_m = -1.0;
  EXPECT_EQ(PrepareScene(cloud_S, params).status().code(), absl::StatusCode::kInvalidArgument);
  params = {};
  params.normal_k_neighbours = 2;
  EXPECT_EQ(PrepareScene(cloud_S, params).status().code(), absl::StatusCode::kInvalidArgument);
  params = {};
  params.normal_method = NormalMethod::kIntegralImage;  // unorganized input
  EXPECT_EQ(PrepareScene(cloud_S, params).status().code(), absl::StatusCode::kInvalidArgument);
  params = {};
  params.roi_W = Eigen::AlignedBox3d();  // empty box
  EXPECT_EQ(PrepareScene(cloud_S, params).status().code(), absl::StatusCode::kInvalidArgument);
  PointCloud mismatched = cloud_S;
  mismatched.normals.resize(3);
  EXPECT_EQ(PrepareScene(mismatched, {}).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
