// Issue 17 item 4: no wall-clock budget changes a 2D answer. The evaluation's images (engine/sim/belt_eval_images.h,
// the first images of every lamp / time-of-day cell, with and without the belt conditions) are planned once on
// an idle machine and once while threads spin on every core (and twice as many more), and the replies, every
// number printed with all its digits, the rejection messages and the debug picture's bytes, must be identical.
// Timings are the only part of a reply left out.
#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "engine/pick/belt_pick_planner.h"
#include "engine/pick/plan_picks.h"
#include "engine/sim/belt_eval_images.h"
#include "tests/engine/pick/pick_test_scenes.h"

namespace binpick {
namespace {

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g ", v);
  return buf;
}

std::string Pose(const Eigen::Isometry3d& X) {
  std::string s;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) s += Num(X.matrix()(r, c));
  }
  return s;
}

// Everything of a reply but its timings.
std::string ReplyText(const PickResult& r) {
  std::string s = std::string(PickStatusName(r.status)) + "\n";
  for (const PickDetection& d : r.detections) {
    s += "det " + Pose(d.X_WO) + Num(d.score) + Num(d.fit_rms_m) + Num(d.yaw_rad) + Num(d.mirrored) + "\n";
  }
  for (const PickGrasp& g : r.grasps) {
    s += "grasp " + std::to_string(g.detection_id) + " " + g.grasp_point + " " + Pose(g.X_WT) + Num(g.score) +
         Num(g.wrist_yaw_rad) + Num(g.tilt_rad);
    for (int i : g.independent_of_detections) s += std::to_string(i) + ",";
    s += "\n";
  }
  for (const PickRejection& j : r.rejections) {
    s += "rej " + std::to_string(static_cast<int>(j.reason)) + " " + std::to_string(j.detection_id) + " " +
         j.grasp_point + " " + j.message;
    if (j.centre_I) s += " " + Num(j.centre_I->x) + Num(j.centre_I->y);
    s += "\n";
  }
  if (r.image_quality) {
    const ImageQuality& q = *r.image_quality;
    s += "quality " + Num(q.mean_level) + Num(q.contrast_levels) + Num(q.noise_levels) + Num(q.threshold_level) +
         Num(q.foreground_fraction) + Num(q.best_agreement) + std::to_string(static_cast<int>(q.verdict)) + "\n";
  }
  s += "png " + std::to_string(r.debug_png.size()) + " " + std::to_string(std::hash<std::string>{}(r.debug_png));
  return s;
}

// The replies to the first `per_cell` evaluation images of every cell.
std::vector<std::string> PlanEvalImages(const std::vector<SyntheticConveyorImage>& images,
                                        const PlanarPartDetector& detector) {
  static const std::vector<GraspPointModel> grasp_points = bench::DemoGraspPoints();
  std::vector<std::string> replies;
  for (const SyntheticConveyorImage& image : images) {
    PickRequest request;
    request.scene.gray = &image.gray;
    request.part.name = "parts/demo-l-joint";
    request.part.grasp_points = grasp_points;
    request.part.detector = &detector;
    request.gripper.X_GT = bench::DemoX_GT();
    request.cell = pick_test::BeltCell();
    request.now_us = 1'000'000'000'000'000ll;
    request.options.debug_png = true;
    PickStageClock clock = pick_test::MinuteClock();
    absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
    replies.push_back(result.ok() ? ReplyText(*result) : result.status().ToString());
  }
  return replies;
}

TEST(BeltLoadDeterminism, RepliesAreIdenticalIdleAndWithEveryCoreBusy) {
  const PlanarPartDetector detector =
      pick_test::LJointDetector(PlanarDetectionParamsForPick(pick_test::BeltCell().roi_px, false, 0));
  std::vector<SyntheticConveyorImage> images;
  const TimeOfDay times[3] = {TimeOfDay::kDay, TimeOfDay::kNoon, TimeOfDay::kNight};
  uint32_t seed = 1;
  for (int lamps = 4; lamps >= 1; --lamps) {
    for (TimeOfDay t : times) {
      for (int k = 0; k < 6; ++k, ++seed) {  // k = 2 and 5: two of the conditions
        absl::StatusOr<SyntheticConveyorImage> image =
            RenderSyntheticConveyorImage(MakeLPipeJointShape(), BeltEvalImageParams(lamps, t, k), seed);
        ASSERT_TRUE(image.ok()) << image.status();
        images.push_back(*std::move(image));
      }
    }
  }
  const std::vector<std::string> idle = PlanEvalImages(images, detector);

  std::atomic<bool> stop{false};
  std::vector<std::thread> hogs;
  const unsigned n_hogs = 3 * std::max(1u, std::thread::hardware_concurrency());
  for (unsigned i = 0; i < n_hogs; ++i) {
    hogs.emplace_back([&stop] {
      volatile double x = 1.0;
      while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
  }
  const std::vector<std::string> loaded = PlanEvalImages(images, detector);
  stop = true;
  for (std::thread& t : hogs) t.join();

  ASSERT_EQ(idle.size(), loaded.size());
  for (size_t i = 0; i < idle.size(); ++i) EXPECT_EQ(idle[i], loaded[i]) << "image " << i;
}

}  // namespace
}  // namespace binpick
