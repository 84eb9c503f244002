// Fuzz target: PlanPicks.image and the checkerboard image (DecodeGrayImage). Input: encoding byte (auto, PNG, JPEG,
// GRAY8), width and height (uint16, for GRAY8), then the image bytes. Pixel limit 1 MP (40 MP in the server).
#include "engine/recognition2d/gray_image_decode.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using binpick::GrayImageEncoding;
  binpick::fuzz::FuzzInput input(data, size);
  static const GrayImageEncoding kEncodings[] = {GrayImageEncoding::kAuto, GrayImageEncoding::kPng,
                                                 GrayImageEncoding::kJpeg, GrayImageEncoding::kGray8};
  const GrayImageEncoding encoding = input.Pick(kEncodings);
  const int width = input.Uint16(), height = input.Uint16();
  const std::string bytes = input.Rest();
  constexpr int64_t kMaxPixels = 1 << 20;
  absl::StatusOr<cv::Mat> gray = binpick::DecodeGrayImage(bytes, encoding, width, height, kMaxPixels);
  if (gray.ok()) binpick::fuzz::Require(gray->type() == CV_8UC1 && static_cast<int64_t>(gray->total()) <= kMaxPixels);
  return 0;
}
