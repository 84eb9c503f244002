#include "server/planar_detector_cache.h"

#include "absl/strings/str_cat.h"
#include "server/derived_model_keys.h"
#include "server/resource_validation.h"

namespace binpick::server {

namespace {

absl::StatusOr<std::shared_ptr<const PlanarPartDetector>> BuildDetector(
    const PlanarDetectionParams& params, const std::function<absl::StatusOr<binpick::v1::Part>()>& load_full) {
  absl::StatusOr<binpick::v1::Part> part = load_full();
  if (!part.ok()) return part.status();
  const binpick::v1::Template2D& t = part->template_2d();
  absl::StatusOr<PartTemplate2d> part_template;
  if (!t.mask_png().empty()) {
    const cv::Point2d origin = t.origin_px_size() == 2 ? cv::Point2d(t.origin_px(0), t.origin_px(1)) : cv::Point2d();
    part_template = PartTemplate2d::FromMaskPng(t.mask_png(), t.mask_mm_per_px() * 1e-3, origin);
  } else if (part->source() == binpick::v1::PART_SOURCE_SCAN) {
    // Taught without sensor poses: O's Z is the first sensor's oblique viewing axis, and the mesh's silhouette
    // along it is not what a camera above the belt sees (docs/teach.md).
    return absl::FailedPreconditionError(absl::StrCat(
        part->name(), " was taught from scans without a 2D template (no sensor poses with the table's normal as "
        "world Z): teach it again with --sensor-poses to pick it in 2D images"));
  } else {
    absl::StatusOr<TriangleMesh> mesh_O = ImportApiMesh(part->mesh(), "part.mesh");
    if (!mesh_O.ok()) return mesh_O.status();
    part_template = PartTemplate2d::FromMesh(*mesh_O, PlanarDetectorCache::kTemplateMetresPerPixel);
  }
  if (!part_template.ok()) {
    return absl::FailedPreconditionError(absl::StrCat(part->name(), " has no usable 2D template: ",
                                                      part_template.status().message()));
  }
  absl::StatusOr<PlanarPartDetector> detector = PlanarPartDetector::Create(*part_template, params);
  if (!detector.ok()) return detector.status();
  return std::make_shared<const PlanarPartDetector>(std::move(*detector));
}

}  // namespace

absl::StatusOr<std::shared_ptr<const PlanarPartDetector>> PlanarDetectorCache::Get(
    const binpick::v1::Part& part_basic, const PlanarDetectionParams& params,
    const std::function<absl::StatusOr<binpick::v1::Part>()>& load_full) {
  const cv::Rect& roi = params.roi_px;
  const std::string content = PartTemplateContentKey(part_basic);
  const std::string key = content.empty() ? "" : absl::StrCat(content, "/", roi.x, ",", roi.y, ",", roi.width, ",",
                                                              roi.height, "/", params.allow_mirrored, "/",
                                                              params.max_detections);
  return entries_.Get(key, [&] { return BuildDetector(params, load_full); });
}

}  // namespace binpick::server
