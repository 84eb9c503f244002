#pragma once
// The declared size of a PNG or JPEG image, read from its header without decoding a pixel, so that every decoder
// can refuse an image bomb (a small file declaring a huge image) before it allocates. Stateless; thread-safe.

#include <cstdint>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace binpick {

// Default pixel limit of every image decoder (camera, depth, checkerboard, 2D mask): 40 MP, several times the
// largest industrial camera; the server may pass its own limit.
inline constexpr int64_t kDefaultMaxImagePixels = 40'000'000;

enum class ImageContainer { kPng, kJpeg };

struct ImageHeader {
  ImageContainer container = ImageContainer::kPng;
  int64_t width_px = 0;     // as declared in the header (PNG IHDR, JPEG start-of-frame)
  int64_t height_px = 0;
  int bit_depth = 0;        // bits per sample: PNG 1..16, JPEG 8 or 12
  int channels = 0;         // samples per pixel: PNG 1..4 (palette images count 1), JPEG components
};

// True when `bytes` starts with the PNG signature / the JPEG start-of-image marker.
bool HasPngSignature(std::string_view bytes);
bool HasJpegSignature(std::string_view bytes);

// Reads the header of a PNG (signature + IHDR) or a JPEG (markers up to the first start-of-frame). InvalidArgument
// when the data is neither, or its header is truncated or malformed (zero size, IHDR not first, no frame before
// the scan), or a JPEG has no end-of-image marker after its first scan (libjpeg would leave the rows it could not
// read uninitialised). Reads at most the bytes given; never allocates in proportion to the declared size.
absl::StatusOr<ImageHeader> ReadImageHeader(std::string_view bytes);

// ResourceExhausted naming `what` when the header declares more than `max_pixels` pixels; OK otherwise.
absl::Status CheckImagePixels(const ImageHeader& header, int64_t max_pixels, absl::string_view what);

}  // namespace binpick
