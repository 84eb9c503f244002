// binpick-belt-drain: the synthetic belt of binpick-cell (clients/cell/sensor_source.h, as tools/ha_soak.py
// configures it: L joints, 4 in view, 4 lamps, day) drained in-process through the engine's 2D pick, without a
// server: each frame is planned (the demo grasp points and gripper, the belt cell of the seed's homography), the
// first grasp closes on the simulated belt, a NOT_PICKABLE reply without an unknown object shakes the belt, and the
// run stops as binpick-cell would (2 scans in a row without a grasp: belt empty, or "call for help" on an unknown
// object). Prints how far it got and, for a stop with parts left, the last reply and the parts' poses; the last
// image goes to /tmp/belt_drain_<seed>.png. By hand: binpick-belt-drain [parts] [seed] (exit 1 if not all delivered);
// binpick-belt-drain 0 0 IMAGE.png [MAX_TILT_DEG]: the verdict and the pick on one saved frame.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "clients/cell/sensor_source.h"
#include "engine/pick/belt_grasp_filter.h"
#include "engine/pick/belt_pick_planner.h"
#include "engine/pick/plan_picks.h"
#include "engine/recognition2d/planar_part_detector.h"
#include "engine/sim/synthetic_conveyor_image.h"
#include "tests/bench/grasp_bench_scene.h"

using namespace binpick;

namespace {

bool HasUnknownObject(const PickResult& r) {
  for (const PickRejection& j : r.rejections) {
    if (j.reason == PickRejectionReason::kUnknownObject) return true;
  }
  return false;
}

void PrintStop(const cell::SyntheticBeltSource& belt, const PickResult& r, uint32_t seed, const cv::Mat& gray) {
  std::printf("stopped with %d on the belt: %s\n", belt.on_belt(), PickStatusName(r.status));
  for (const PickRejection& j : r.rejections)
    std::printf("  rejection %d: %s\n", static_cast<int>(j.reason), j.message.c_str());
  for (const PlanePose2d& p : belt.poses_on_belt())
    std::printf("  part at %.5f %.5f yaw %.5f\n", p.x_m, p.y_m, p.yaw_rad);
  cv::imwrite("/tmp/belt_drain_" + std::to_string(seed) + ".png", gray);
}
// The belt's engine set-up: the seed's homography, the belt ROI, the L joint's detector and the demo gripper.
struct BeltEngine {
  PickCell cell;
  std::optional<PlanarPartDetector> detector;
  std::unique_ptr<GripperCollisionModel> gripper;
};

std::optional<BeltEngine> MakeBeltEngine() {
  auto tmpl = PartTemplate2d::FromMesh(MakeLPipeJointShape().mesh_O, 0.00025);
  if (!tmpl.ok()) return std::nullopt;
  BeltEngine e;
  e.cell.roi_px = SyntheticConveyorParams{}.belt_px;
  e.cell.H_WI = SeedConveyorHomography();
  auto detector = PlanarPartDetector::Create(*tmpl, PlanarDetectionParamsForPick(e.cell.roi_px, false, 0));
  if (!detector.ok()) return std::nullopt;
  e.detector.emplace(*std::move(detector));
  e.gripper = bench::DemoGripper_T();
  return e;
}

// The engine's 2D pick of one frame, as binpickd runs it (no deadline); `max_tilt_rad` overrides the cell's.
absl::StatusOr<PickResult> PlanBeltPick(const BeltEngine& e, const cv::Mat& gray, std::optional<double> max_tilt_rad) {
  PickRequest request;
  request.scene.gray = &gray;
  request.part.name = "parts/l-joint";
  request.part.grasp_points = bench::DemoGraspPoints();
  request.part.detector = &*e.detector;
  request.gripper.X_GT = bench::DemoX_GT();
  request.gripper.model = e.gripper.get();
  request.cell = e.cell;
  request.cell->max_tilt_rad = max_tilt_rad;
  PickStageClock clock(std::chrono::system_clock::time_point::max());
  return PlanPicks(request, &clock);
}

// binpick-belt-drain 0 0 IMAGE.png [MAX_TILT_DEG]: the detector's verdict and the pick on one saved frame.
int VerdictOnOneFrame(const BeltEngine& e, const char* path, double max_tilt_rad) {
  const cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
  absl::StatusOr<PlanarDetectionResult> r = e.detector->Detect(gray, e.cell.H_WI);
  if (!r.ok()) return 2;
  std::printf("%s: %zu detections, threshold %.1f\n", path, r->detections.size(), r->quality.threshold_level);
  for (const PlanarDetection& d : r->detections)
    std::printf("  detection area %.3f score %.3f\n", d.area_ratio, d.score);
  for (const BlobRejection& j : r->rejections) std::printf("  rejection %s\n", j.message.c_str());
  absl::StatusOr<PickResult> reply = PlanBeltPick(e, gray, max_tilt_rad);
  if (!reply.ok()) return 2;
  std::printf("pick: %s, %zu detections, %zu grasps, %zu rejected\n", PickStatusName(reply->status),
              reply->detections.size(), reply->grasps.size(), reply->rejections.size());
  for (const PickRejection& j : reply->rejections) {
    if (j.reason == PickRejectionReason::kFootprintCollision) std::printf("  %s\n", j.message.c_str());
  }
  return 0;
}

// Drains the belt as binpick-cell's loop would; exit 0 when every part was delivered.
int Drain(const BeltEngine& e, cell::SyntheticBeltSource& belt, int parts, uint32_t seed) {
  int without_grasp = 0, shakes = 0;
  for (int cycle = 0; cycle < 3 * parts + 100; ++cycle) {
    absl::StatusOr<std::optional<cell::SensorFrame>> frame = belt.Next();
    if (!frame.ok() || !frame->has_value()) return 2;
    const cv::Mat gray(480, 640, CV_8UC1, const_cast<char*>((*frame)->data.data()));
    absl::StatusOr<PickResult> reply = PlanBeltPick(e, gray, e.cell.max_tilt_rad);
    if (!reply.ok()) return 2;
    if (!reply->grasps.empty()) {
      without_grasp = 0;
      if (belt.TryGrasp(reply->grasps[0].X_WT)) belt.Release(reply->grasps[0].X_WT);
      continue;
    }
    if (++without_grasp < 2) continue;
    if (reply->status == PickStatus::kNotPickable && !HasUnknownObject(*reply) && shakes < 5) {
      ++shakes;
      if (!belt.Shake().ok()) return 2;
      continue;
    }
    if (belt.on_belt() > 0 || belt.waiting() > 0) PrintStop(belt, *reply, seed, gray);
    break;
  }
  std::printf("seed %u: %d of %d delivered, %d shakes\n", seed, belt.delivered(), parts, shakes);
  return belt.delivered() == parts ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const int parts = argc > 1 ? std::atoi(argv[1]) : 3000;
  const uint32_t seed = argc > 2 ? static_cast<uint32_t>(std::atoi(argv[2])) : 1;
  cv::setNumThreads(1);
  const std::optional<BeltEngine> engine = MakeBeltEngine();
  if (!engine.has_value()) return 2;
  if (argc > 3)
    return VerdictOnOneFrame(*engine, argv[3], argc > 4 ? std::atof(argv[4]) * M_PI / 180.0 : kDefaultMaxTiltRad);
  cell::SyntheticBeltOptions options;
  options.total_parts = parts;
  options.seed = seed;
  absl::StatusOr<std::unique_ptr<cell::SyntheticBeltSource>> belt = cell::SyntheticBeltSource::Create(options);
  if (!belt.ok()) return 2;
  return Drain(*engine, **belt, parts, seed);
}
