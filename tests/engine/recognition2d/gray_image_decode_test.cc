#include "engine/recognition2d/gray_image_decode.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include "tests/engine/common/hostile_input.h"

namespace binpick {
namespace {

std::string Encode(const cv::Mat& img, const char* ext) {
  std::vector<uchar> buf;
  cv::imencode(ext, img, buf);
  return std::string(buf.begin(), buf.end());
}

TEST(GrayImageDecode, DecodesPngJpegAndRawGray) {
  cv::Mat img(48, 64, CV_8UC1, cv::Scalar(77));
  auto png = DecodeGrayImage(Encode(img, ".png"), GrayImageEncoding::kAuto);
  ASSERT_TRUE(png.ok()) << png.status();
  EXPECT_EQ(png->cols, 64);
  EXPECT_EQ(png->at<uchar>(10, 10), 77);
  auto jpeg = DecodeGrayImage(Encode(img, ".jpg"), GrayImageEncoding::kJpeg);
  ASSERT_TRUE(jpeg.ok()) << jpeg.status();
  EXPECT_NEAR(jpeg->at<uchar>(10, 10), 77, 2);
  auto raw = DecodeGrayImage(std::string(64 * 48, '\x05'), GrayImageEncoding::kGray8, 64, 48);
  ASSERT_TRUE(raw.ok());
  EXPECT_EQ(raw->rows, 48);
}

TEST(GrayImageDecode, RejectsEmptyCorruptMislabelledAndMissizedData) {
  cv::Mat img(48, 64, CV_8UC1, cv::Scalar(77));
  const std::string png = Encode(img, ".png");
  EXPECT_EQ(DecodeGrayImage("", GrayImageEncoding::kAuto).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodeGrayImage("GIF89a....", GrayImageEncoding::kAuto).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodeGrayImage(png.substr(0, 40), GrayImageEncoding::kAuto).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodeGrayImage(png, GrayImageEncoding::kJpeg).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodeGrayImage(std::string(100, 'x'), GrayImageEncoding::kGray8, 64, 48).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodeGrayImage(std::string(100, 'x'), GrayImageEncoding::kGray8, 0, 48).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodeGrayImage(png, GrayImageEncoding::kAuto, 0, 0, 100).status().code(),
            absl::StatusCode::kResourceExhausted);
}

// A few kB of PNG declaring 48 MP: refused from its header under the default 40 MP limit, before cv::imdecode
// allocates the image (the limit was 100 MP and checked after decoding).
TEST(GrayImageDecode, RefusesImagesDeclaringMoreThan40MegapixelsBeforeDecodingThem) {
  const std::string bomb = testing::ZeroPng(8000, 6000, 8);
  ASSERT_LT(bomb.size(), 100'000u);
  const absl::Status status = DecodeGrayImage(bomb, GrayImageEncoding::kAuto).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kResourceExhausted) << status;
  EXPECT_NE(status.message().find("8000 x 6000"), std::string::npos) << status;
  EXPECT_TRUE(DecodeGrayImage(testing::ZeroPng(640, 480, 8), GrayImageEncoding::kPng).ok());
  EXPECT_EQ(DecodeGrayImage(std::string(1000, 'x'), GrayImageEncoding::kGray8, 1 << 16, 1 << 16).status().code(),
            absl::StatusCode::kResourceExhausted);
}

// libjpeg decodes a JPEG cut short "successfully" and leaves the rows it could not read uninitialised: the same
// request gave a different image on every call (and memory of earlier requests). Such JPEGs are refused now.
TEST(GrayImageDecode, RefusesTruncatedJpegsInsteadOfReturningUninitialisedRows) {
  cv::Mat img(120, 160, CV_8UC1);
  cv::randu(img, 0, 255);
  const std::string jpeg = Encode(img, ".jpg");
  ASSERT_TRUE(DecodeGrayImage(jpeg, GrayImageEncoding::kAuto).ok());
  for (size_t size : {jpeg.size() / 10, jpeg.size() / 2, jpeg.size() - 2}) {
    EXPECT_EQ(DecodeGrayImage(jpeg.substr(0, size), GrayImageEncoding::kAuto).status().code(),
              absl::StatusCode::kInvalidArgument)
        << size << " of " << jpeg.size() << " bytes";
  }
}

}  // namespace
}  // namespace binpick
