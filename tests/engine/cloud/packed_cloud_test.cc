#include "engine/cloud/packed_cloud.h"

#include <cmath>
#include <cstring>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include "engine/cloud/depth_image_cloud.h"
#include "tests/engine/common/hostile_input.h"

namespace binpick {
namespace {

std::string Pack(const std::vector<float>& values) {
  std::string bytes(values.size() * 4, '\0');
  std::memcpy(bytes.data(), values.data(), bytes.size());
  return bytes;
}

std::string DepthPng(const cv::Mat& depth) {
  std::vector<uchar> buf;
  cv::imencode(".png", depth, buf);
  return std::string(buf.begin(), buf.end());
}

// The finding of issue 14: a ~2 MB PNG declaring 32768 x 32768 16-bit pixels, sent as PlanPicks.depth_image, made
// the server allocate 2 GiB for the decoded image and 12 GiB more for its cloud. Now the PNG header is refused
// before anything is decoded. The child process may map only 1 GiB more than it has, so today's decoder fails its
// allocation (or dies) instead of taking the machine down; either way the exit code is not ResourceExhausted.
TEST(PackedCloud, RefusesA2MbPngDeclaring32768By32768DepthPixelsBeforeAllocatingThem) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::string bomb = testing::ZeroPng(32768, 32768, 16);
  ASSERT_LT(bomb.size(), 3u << 20);
  ASSERT_GT(bomb.size(), 1u << 20);
  EXPECT_EXIT(
      {
        testing::LimitAddressSpaceToCurrentPlus(1ull << 30);
        absl::StatusOr<cv::Mat> depth = DecodeDepthImage16(bomb, false, 0, 0);
        if (!depth.ok()) testing::ExitWithStatusCode(depth.status());
        PinholeCamera camera;
        camera.width_px = depth->cols;
        camera.height_px = depth->rows;
        camera.fx_px = camera.fy_px = 1000;
        camera.cx_px = camera.cy_px = 16384;
        testing::ExitWithStatusCode(DepthImageToCloud(*depth, 1e-3, camera).status());
      },
      ::testing::ExitedWithCode(static_cast<int>(absl::StatusCode::kResourceExhausted)), "");
}

TEST(PackedCloud, DecodesDepthPngsUpToThePixelLimitAndOnlyAtTheStatedSize) {
  cv::Mat depth(48, 64, CV_16UC1, cv::Scalar(812));
  const std::string png = DepthPng(depth);
  auto decoded = DecodeDepthImage16(png, false, 64, 48, 64 * 48);
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  EXPECT_EQ(decoded->at<uint16_t>(20, 30), 812);
  EXPECT_EQ(DecodeDepthImage16(png, false, 0, 0, 64 * 48 - 1).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(DecodeDepthImage16(png, false, 63, 48).status().code(), absl::StatusCode::kInvalidArgument);
  // The default limit (40 MP) refuses an 8000 x 6000 bomb from its header.
  EXPECT_EQ(DecodeDepthImage16(testing::ZeroPng(8000, 6000, 16), false, 0, 0).status().code(),
            absl::StatusCode::kResourceExhausted);
}

TEST(PackedCloud, RefusesDepthImagesThatAreNot16BitPngs) {
  cv::Mat gray(48, 64, CV_8UC1, cv::Scalar(80));
  std::vector<uchar> jpeg, tiff;
  cv::imencode(".jpg", gray, jpeg);
  cv::imencode(".tiff", cv::Mat(48, 64, CV_16UC1, cv::Scalar(800)), tiff);
  for (const std::string& bytes : {std::string(jpeg.begin(), jpeg.end()), std::string(tiff.begin(), tiff.end()),
                                   DepthPng(gray), DepthPng(gray).substr(0, 20)}) {
    EXPECT_EQ(DecodeDepthImage16(bytes, false, 0, 0).status().code(), absl::StatusCode::kInvalidArgument);
  }
}

TEST(PackedCloud, RefusesRawDepthImagesOverThePixelLimitBeforeCopying) {
  const std::string raw(2 * 64 * 48, '\x01');
  EXPECT_TRUE(DecodeDepthImage16(raw, true, 64, 48).ok());
  EXPECT_EQ(DecodeDepthImage16(raw, true, 64, 48, 1000).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(DecodeDepthImage16(raw, true, 1 << 20, 1 << 20).status().code(), absl::StatusCode::kResourceExhausted);
}

TEST(PackedCloud, UnpacksScaledPointsAndUnitNormalsAndKeepsNanPointsOnlyWhenOrganized) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::string points = Pack({1000, 0, 500, nan, 0, 0, 0, -250, 750});
  const std::string normals = Pack({0, 0, 2, 1, 0, 0, 0, 0, 0});
  auto unorganized = UnpackXyzCloud(points, normals, 1e-3);
  ASSERT_TRUE(unorganized.ok()) << unorganized.status();
  ASSERT_EQ(unorganized->points.size(), 2u);
  EXPECT_EQ(unorganized->points[0], Eigen::Vector3f(1.0f, 0.0f, 0.5f));
  EXPECT_EQ(unorganized->normals[0], Eigen::Vector3f(0, 0, 1));
  EXPECT_TRUE(std::isnan(unorganized->normals[1].x()));  // a zero normal becomes NaN
  auto organized = UnpackXyzCloud(points, normals, 1e-3, 3, 1);
  ASSERT_TRUE(organized.ok()) << organized.status();
  ASSERT_EQ(organized->points.size(), 3u);
  EXPECT_TRUE(std::isnan(organized->points[1].x()));
  EXPECT_EQ(organized->width, 3);
}

TEST(PackedCloud, RefusesPointCountsOverTheLimitAndMalformedSizes) {
  const std::string points = Pack({1, 2, 3, 4, 5, 6});
  EXPECT_EQ(UnpackXyzCloud(points, "", 1.0, 0, 0, 1).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(UnpackXyzCloud(points.substr(1), "", 1.0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(UnpackXyzCloud(points, points.substr(12), 1.0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(UnpackXyzCloud(points, "", 1.0, 3, 1).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(UnpackXyzCloud(points, "", 1.0, -2, 1).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(UnpackXyzCloud(points, "", 0.0).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
