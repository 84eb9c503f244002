#include "engine/recognition3d/part_detector.h"

#include <chrono>

#include "engine/common/stopwatch.h"
#include "engine/recognition3d/best_first_search.h"
#include "engine/recognition3d/detection_input_check.h"
#include "engine/recognition3d/search_scene.h"

namespace binpick {
namespace {

// The budget is checked between stages too, so a short deadline ends the call after at most one stage: true (and
// the result marked with `next_stage`, the stage it cuts, and timed) when it has passed.
bool OutOfTime(StageClock::time_point t0, StageClock::time_point deadline, const char* next_stage,
               DetectionResult* result) {
  if (StageClock::now() < deadline) return false;
  result->budget_exhausted = true;
  result->budget_exhausted_stage = next_stage;
  result->total_s = SecondsSince(t0);
  return true;
}

}  // namespace

absl::StatusOr<DetectionResult> DetectParts(const PartModel& model, const PointCloud& cloud_S,
                                            const DetectionParams& params) {
  const StageClock::time_point t0 = StageClock::now();
  if (absl::Status s = CheckDetectionInput(model, cloud_S, params); !s.ok()) return s;
  const StageClock::time_point deadline =
      t0 + std::chrono::duration_cast<StageClock::duration>(std::chrono::duration<double>(params.time_budget_s));
  DetectionResult result;
  result.input_points = static_cast<int64_t>(cloud_S.size());

  // The search's points: inside the box, subsampled, with normals, off the bin's floor and walls.
  StageClock::time_point t = StageClock::now();
  absl::StatusOr<PointCloud> scene_S = PrepareSearchScene(model, cloud_S, params, &result.bin_points);
  if (!scene_S.ok()) return scene_S.status();
  result.prepared_points = static_cast<int64_t>(scene_S->size());
  result.unexplained_points = result.prepared_points;
  result.prepare_s = SecondsSince(t);
  if (OutOfTime(t0, deadline, "detect.range_image", &result)) return result;

  // Range image of the whole full-resolution cloud, not cropped: free space seen outside the ROI (the bin floor
  // and walls) still contradicts poses that float in it or hides poses sunk into it.
  t = StageClock::now();
  absl::StatusOr<SceneRangeImage> range = SceneRangeImage::Build(cloud_S);
  if (!range.ok()) return range.status();
  result.range_image_s = SecondsSince(t);
  if (OutOfTime(t0, deadline, "detect.ranking", &result)) return result;
  if (scene_S->size() < 3) {
    result.total_s = SecondsSince(t0);
    return result;
  }

  // Reference ranking and the search's indexes, then the search.
  t = StageClock::now();
  BestFirstSearch search(model, *scene_S, *range, params);
  result.references_available = search.references_available();
  result.ranking_s = SecondsSince(t);
  if (OutOfTime(t0, deadline, "detect.search", &result)) return result;
  search.Run(t0, deadline, &result);
  result.total_s = SecondsSince(t0);
  return result;
}

absl::StatusOr<DetectionResult> DetectParts(const TriangleMesh& mesh_O, const PartModelParams& model_params,
                                            const PointCloud& cloud_S, const DetectionParams& params) {
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(mesh_O, model_params);
  if (!model.ok()) return model.status();
  return DetectParts(**model, cloud_S, params);
}

}  // namespace binpick
