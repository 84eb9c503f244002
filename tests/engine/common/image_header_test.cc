#include "engine/common/image_header.h"

#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include "tests/engine/common/hostile_input.h"

namespace binpick {
namespace {

std::string Encode(const cv::Mat& img, const char* ext, const std::vector<int>& params = {}) {
  std::vector<uchar> buf;
  cv::imencode(ext, img, buf, params);
  return std::string(buf.begin(), buf.end());
}

TEST(ImageHeader, ReadsTheDeclaredSizeOfPngsAndJpegsAsTheDecoderSeesIt) {
  const cv::Mat gray(48, 64, CV_8UC1, cv::Scalar(90));
  const cv::Mat colour(30, 20, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat depth(7, 5, CV_16UC1, cv::Scalar(700));
  struct Case {
    std::string bytes;
    ImageContainer container;
    int width, height, bit_depth, channels;
  };
  for (const Case& c : {Case{Encode(gray, ".png"), ImageContainer::kPng, 64, 48, 8, 1},
                        Case{Encode(colour, ".png"), ImageContainer::kPng, 20, 30, 8, 3},
                        Case{Encode(depth, ".png"), ImageContainer::kPng, 5, 7, 16, 1},
                        Case{Encode(gray, ".jpg"), ImageContainer::kJpeg, 64, 48, 8, 1},
                        Case{Encode(colour, ".jpg", {cv::IMWRITE_JPEG_PROGRESSIVE, 1}), ImageContainer::kJpeg, 20,
                             30, 8, 3}}) {
    absl::StatusOr<ImageHeader> header = ReadImageHeader(c.bytes);
    ASSERT_TRUE(header.ok()) << header.status();
    EXPECT_EQ(header->container, c.container);
    EXPECT_EQ(header->width_px, c.width);
    EXPECT_EQ(header->height_px, c.height);
    EXPECT_EQ(header->bit_depth, c.bit_depth);
    EXPECT_EQ(header->channels, c.channels);
    const cv::Mat decoded = cv::imdecode(std::vector<uchar>(c.bytes.begin(), c.bytes.end()), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(decoded.cols, c.width);
    EXPECT_EQ(decoded.rows, c.height);
  }
}

TEST(ImageHeader, SkipsJpegFillBytesAndGarbageBeforeAMarkerAsLibjpegDoes) {
  std::string jpeg = Encode(cv::Mat(48, 64, CV_8UC1, cv::Scalar(90)), ".jpg");
  const size_t sof = jpeg.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  jpeg.insert(sof, "junk\xFF\xFF");  // libjpeg warns and skips both
  absl::StatusOr<ImageHeader> header = ReadImageHeader(jpeg);
  ASSERT_TRUE(header.ok()) << header.status();
  EXPECT_EQ(header->width_px, 64);
  EXPECT_EQ(cv::imdecode(std::vector<uchar>(jpeg.begin(), jpeg.end()), cv::IMREAD_GRAYSCALE).cols, 64);
}

TEST(ImageHeader, ReadsAHugeDeclaredSizeFromAFewBytesWithoutDecoding) {
  const std::string bomb = testing::ZeroPng(32768, 32768, 16);
  absl::StatusOr<ImageHeader> header = ReadImageHeader(bomb.substr(0, 64));
  ASSERT_TRUE(header.ok()) << header.status();
  EXPECT_EQ(header->width_px * header->height_px, int64_t{1} << 30);
  EXPECT_EQ(CheckImagePixels(*header, kDefaultMaxImagePixels, "depth image").code(),
            absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(CheckImagePixels(*header, int64_t{1} << 30, "depth image").ok());
}

TEST(ImageHeader, RefusesTruncatedMalformedAndOtherImageFormats) {
  const std::string png = Encode(cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)), ".png");
  const std::string jpeg = Encode(cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)), ".jpg");
  std::string zero_width = png;
  zero_width.replace(16, 4, std::string(4, '\0'));
  std::string not_ihdr = png;
  not_ihdr.replace(12, 4, "IDAT");
  const size_t sof = jpeg.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  std::string scan_first = jpeg;
  scan_first[sof + 1] = '\xDA';  // a scan before any frame header
  std::string zero_height = jpeg;
  zero_height.replace(sof + 5, 2, std::string(2, '\0'));
  for (const std::string& bytes : {std::string(), std::string("GIF89a\x01\x00\x01\x00", 10), png.substr(0, 20),
                                   zero_width, not_ihdr, jpeg.substr(0, 3), jpeg.substr(0, sof + 6), scan_first,
                                   zero_height, jpeg.substr(0, jpeg.size() - 2)}) {
    EXPECT_EQ(ReadImageHeader(bytes).status().code(), absl::StatusCode::kInvalidArgument) << bytes.size();
  }
}

}  // namespace
}  // namespace binpick
