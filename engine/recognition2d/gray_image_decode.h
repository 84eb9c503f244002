#pragma once
// Decoding camera image bytes (PNG, JPEG, or raw 8-bit gray) into a gray CV_8UC1 image. Thread-safe.

#include <string>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "engine/common/image_header.h"

namespace binpick {

enum class GrayImageEncoding { kAuto, kPng, kJpeg, kGray8 };

// kAuto tells PNG from JPEG by their magic bytes. kGray8 needs width_px * height_px == bytes.size().
// InvalidArgument naming the problem for empty, truncated, corrupt or mislabelled data; ResourceExhausted for
// images over `max_pixels`, refused from the PNG/JPEG header (or width_px * height_px for GRAY8) before any pixel
// is decoded or allocated.
absl::StatusOr<cv::Mat> DecodeGrayImage(const std::string& bytes, GrayImageEncoding encoding, int width_px = 0,
                                        int height_px = 0,
                                        int64_t max_pixels = kDefaultMaxImagePixels);

}  // namespace binpick
