#pragma once
// Cache of 2D detectors (template + precomputed fields), keyed by the template's content
// (server/derived_model_keys.h) + detection params.
// Derived data: may be dropped at any time and rebuilt. Thread-safe; entries are shared read-only; concurrent
// misses of one key build once (DerivedCache's single flight).

#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "binpick/v1/parts.pb.h"
#include "engine/recognition2d/planar_part_detector.h"
#include "server/derived_cache.h"

namespace binpick::server {

class PlanarDetectorCache {
 public:
  explicit PlanarDetectorCache(size_t max_entries = 64) : entries_(max_entries) {}

  // `part` must carry its mesh bytes (view FULL) on a miss; `load_full` fetches them only then.
  absl::StatusOr<std::shared_ptr<const PlanarPartDetector>> Get(
      const binpick::v1::Part& part_basic, const PlanarDetectionParams& params,
      const std::function<absl::StatusOr<binpick::v1::Part>()>& load_full);

  // Template resolution for meshes: 0.25 mm per template pixel.
  static constexpr double kTemplateMetresPerPixel = 0.00025;
  // The underlying cache's counters (metrics).
  const DerivedCache<PlanarPartDetector>& entries() const { return entries_; }

 private:
  DerivedCache<PlanarPartDetector> entries_;
};

}  // namespace binpick::server
