#include "engine/common/image_header.h"

#include "absl/strings/str_cat.h"

namespace binpick {
namespace {

constexpr std::string_view kPngSignature("\x89PNG\r\n\x1a\n", 8);

uint8_t Byte(std::string_view b, size_t at) { return static_cast<uint8_t>(b[at]); }
uint32_t BigEndian16(std::string_view b, size_t at) { return (uint32_t{Byte(b, at)} << 8) | Byte(b, at + 1); }
uint32_t BigEndian32(std::string_view b, size_t at) {
  return (BigEndian16(b, at) << 16) | BigEndian16(b, at + 2);
}

absl::StatusOr<ImageHeader> ReadPngHeader(std::string_view bytes) {
  // Signature, then the IHDR chunk, which the PNG standard requires first: length 13, "IHDR", width, height,
  // bit depth, colour type, compression, filter, interlace.
  if (bytes.size() < 8 + 8 + 13) return absl::InvalidArgumentError("PNG data is truncated inside its header");
  if (BigEndian32(bytes, 8) != 13 || bytes.substr(12, 4) != "IHDR") {
    return absl::InvalidArgumentError("PNG data does not start with an IHDR chunk");
  }
  ImageHeader header;
  header.container = ImageContainer::kPng;
  header.width_px = BigEndian32(bytes, 16);
  header.height_px = BigEndian32(bytes, 20);
  header.bit_depth = Byte(bytes, 24);
  const uint8_t colour_type = Byte(bytes, 25);
  const int channels_of_type[7] = {1, 0, 3, 1, 2, 0, 4};  // gray, -, RGB, palette, gray + alpha, -, RGBA
  header.channels = colour_type < 7 ? channels_of_type[colour_type] : 0;
  if (header.width_px == 0 || header.height_px == 0 || header.width_px > 0x7fffffff ||
      header.height_px > 0x7fffffff) {
    return absl::InvalidArgumentError(
        absl::StrCat("PNG header declares an invalid size of ", header.width_px, " x ", header.height_px, " px"));
  }
  if (header.channels == 0) {
    return absl::InvalidArgumentError(absl::StrCat("PNG header declares an unknown colour type ", colour_type));
  }
  return header;
}

// Markers without a length field: TEM, RST0..7, SOI, EOI.
bool IsStandaloneMarker(uint8_t marker) { return marker == 0x01 || (marker >= 0xD0 && marker <= 0xD9); }
// Start-of-frame markers (SOF0..15 without DHT 0xC4, JPG 0xC8 and DAC 0xCC): they carry the image size.
bool IsStartOfFrame(uint8_t marker) {
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

absl::StatusOr<ImageHeader> ReadJpegHeader(std::string_view bytes) {
  // Walks the marker segments the way libjpeg does (bytes before a marker are skipped, 0xFF fill bytes too, and
  // 0xFF00 is not a marker) up to the first start-of-frame, which declares the size.
  size_t at = 2;
  for (;;) {
    while (at < bytes.size() && Byte(bytes, at) != 0xFF) ++at;
    while (at < bytes.size() && Byte(bytes, at) == 0xFF) ++at;
    if (at >= bytes.size()) return absl::InvalidArgumentError("JPEG data ends before its frame header");
    const uint8_t marker = Byte(bytes, at++);
    if (marker == 0x00 || IsStandaloneMarker(marker)) {
      if (marker == 0xD8 || marker == 0xD9) {
        return absl::InvalidArgumentError("JPEG data has a misplaced start- or end-of-image marker before its frame");
      }
      continue;
    }
    if (at + 2 > bytes.size()) return absl::InvalidArgumentError("JPEG data is truncated inside a marker segment");
    const size_t length = BigEndian16(bytes, at);  // counts its own 2 bytes
    if (length < 2 || at + length > bytes.size()) {
      return absl::InvalidArgumentError("JPEG data is truncated inside a marker segment");
    }
    if (marker == 0xDA) return absl::InvalidArgumentError("JPEG data has a scan before its frame header");
    if (IsStartOfFrame(marker)) {
      if (length < 8) return absl::InvalidArgumentError("JPEG frame header is too short");
      ImageHeader header;
      header.container = ImageContainer::kJpeg;
      header.bit_depth = Byte(bytes, at + 2);
      header.height_px = BigEndian16(bytes, at + 3);
      header.width_px = BigEndian16(bytes, at + 5);
      header.channels = Byte(bytes, at + 7);
      if (header.width_px == 0 || header.height_px == 0 || header.channels == 0) {
        return absl::InvalidArgumentError(absl::StrCat("JPEG frame header declares an empty image (",
                                                       header.width_px, " x ", header.height_px, " px, ",
                                                       header.channels, " components)"));
      }
      // libjpeg "decodes" a JPEG cut short without an error and leaves the missing rows uninitialised, so the
      // end-of-image marker must follow the first scan (0xFFD9 cannot occur inside entropy-coded data).
      const size_t scan = bytes.find("\xFF\xDA", at + length);
      if (scan == std::string_view::npos || bytes.find("\xFF\xD9", scan + 2) == std::string_view::npos) {
        return absl::InvalidArgumentError("JPEG data is truncated: no end-of-image marker follows its scan");
      }
      return header;
    }
    at += length;
  }
}

}  // namespace

bool HasPngSignature(std::string_view bytes) { return bytes.substr(0, 8) == kPngSignature; }

bool HasJpegSignature(std::string_view bytes) {
  return bytes.size() >= 3 && Byte(bytes, 0) == 0xFF && Byte(bytes, 1) == 0xD8 && Byte(bytes, 2) == 0xFF;
}

absl::StatusOr<ImageHeader> ReadImageHeader(std::string_view bytes) {
  if (HasPngSignature(bytes)) return ReadPngHeader(bytes);
  if (HasJpegSignature(bytes)) return ReadJpegHeader(bytes);
  return absl::InvalidArgumentError("image data is neither PNG nor JPEG");
}

absl::Status CheckImagePixels(const ImageHeader& header, int64_t max_pixels, absl::string_view what) {
  const int64_t pixels = header.width_px * header.height_px;
  if (pixels > max_pixels) {
    return absl::ResourceExhaustedError(absl::StrCat(what, " declares ", header.width_px, " x ", header.height_px,
                                                     " = ", pixels, " pixels, more than the limit of ", max_pixels,
                                                     "; send a smaller image"));
  }
  return absl::OkStatus();
}

}  // namespace binpick
