#include "engine/recognition2d/gray_image_decode.h"

#include <opencv2/imgcodecs.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/common/image_header.h"

namespace binpick {

absl::StatusOr<cv::Mat> DecodeGrayImage(const std::string& bytes, GrayImageEncoding encoding, int width_px,
                                        int height_px, int64_t max_pixels) {
  if (bytes.empty()) return absl::InvalidArgumentError("image data is empty");
  if (encoding == GrayImageEncoding::kGray8) {
    if (width_px <= 0 || height_px <= 0) {
      return absl::InvalidArgumentError("a GRAY8 image needs width_px and height_px > 0");
    }
    if (static_cast<int64_t>(width_px) * height_px > max_pixels) {
      return absl::ResourceExhaustedError(absl::StrCat("image has more than ", max_pixels, " pixels"));
    }
    if (static_cast<int64_t>(bytes.size()) != static_cast<int64_t>(width_px) * height_px) {
      return absl::InvalidArgumentError(absl::StrCat("GRAY8 image of ", width_px, " x ", height_px, " px needs ",
                                                     static_cast<int64_t>(width_px) * height_px, " bytes, got ",
                                                     bytes.size()));
    }
    return cv::Mat(height_px, width_px, CV_8UC1, const_cast<char*>(bytes.data())).clone();
  }
  const bool png = HasPngSignature(bytes), jpeg = HasJpegSignature(bytes);
  if (encoding == GrayImageEncoding::kPng && !png) {
    return absl::InvalidArgumentError(jpeg ? "image is labelled PNG but holds JPEG data" : "image is not PNG data");
  }
  if (encoding == GrayImageEncoding::kJpeg && !jpeg) {
    return absl::InvalidArgumentError(png ? "image is labelled JPEG but holds PNG data" : "image is not JPEG data");
  }
  if (!png && !jpeg) {
    return absl::InvalidArgumentError("image data is neither PNG nor JPEG (use encoding GRAY8 for raw pixels)");
  }
  // The declared size is checked before cv::imdecode allocates it (a few kB of PNG can declare gigapixels).
  absl::StatusOr<ImageHeader> header = ReadImageHeader(bytes);
  if (!header.ok()) return header.status();
  if (absl::Status s = CheckImagePixels(*header, max_pixels, "image"); !s.ok()) return s;
  cv::Mat gray;
  try {
    gray = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())),
                        cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("image cannot be decoded: ", e.what()));
  }
  if (gray.empty()) return absl::InvalidArgumentError("image is corrupt or truncated: it cannot be decoded");
  if (static_cast<int64_t>(gray.total()) > max_pixels) {
    return absl::ResourceExhaustedError(absl::StrCat("image has more than ", max_pixels, " pixels"));
  }
  return gray;
}

}  // namespace binpick
