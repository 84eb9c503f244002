// The seed 001 experiment redone on synthetic images: 4 lamp levels x day/noon/night x N images (default 100,
// i.e. 1200), L-shaped pipe joint at random position and angle, the seed's calibration. Success = top detection
// within 1 mm and 1 deg of the ground truth in robot coordinates. Prints a Table IV-like table and the engine
// time per image (median, p99; one core). Usage: binpick-eval-2d [images_per_cell] [first_seed]
// EVAL_VERBOSE=1 also prints every detection, rejection and quality figure of every image (all digits, no
// timings), so two builds can be diffed detection by detection.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "engine/recognition2d/planar_part_detector.h"
#include "engine/sim/synthetic_conveyor_image.h"

using namespace binpick;

namespace {

// One image's full result, every number with 17 significant digits (timings left out).
void PrintResult(int lamps, const char* time_of_day, uint32_t seed, const PlanarDetectionResult& res) {
  const ImageQuality& q = res.quality;
  std::printf("image %d lamp(s) %s seed %u: %s mean %.17g contrast %.17g noise %.17g uneven %.17g flattened %d "
              "threshold %.17g noise_aware %d foreground %.17g best %.17g specks %d\n",
              lamps, time_of_day, seed, ImageVerdictName(q.verdict), q.mean_level, q.contrast_levels, q.noise_levels,
              q.illumination_unevenness, q.background_flattened, q.threshold_level, q.noise_aware_threshold,
              q.foreground_fraction, q.best_agreement, res.specks);
  for (const PlanarDetection& d : res.detections) {
    std::printf("  detection W %.17g %.17g %.17g I %.17g %.17g %.17g mirrored %d score %.17g area %.17g rms %.17g "
                "rect %.9g %.9g %.9g %.9g %.9g contour %zu\n",
                d.pose_W.x_m, d.pose_W.y_m, d.pose_W.yaw_rad, d.pose_I.p_I.x, d.pose_I.p_I.y, d.pose_I.angle_rad,
                d.mirrored, d.score, d.area_ratio, d.fit_rms_m, d.rect_I.center.x, d.rect_I.center.y,
                d.rect_I.size.width, d.rect_I.size.height, d.rect_I.angle, d.contour_I.size());
  }
  for (const BlobRejection& r : res.rejections) {
    std::printf("  rejection %s at %.17g %.17g area %.17g iou %.17g: %s\n", BlobRejectionReasonName(r.reason),
                r.centre_I.x, r.centre_I.y, r.area_ratio, r.iou, r.message.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int per_cell = argc > 1 ? std::max(1, std::atoi(argv[1])) : 100;
  const uint32_t first_seed = argc > 2 ? static_cast<uint32_t>(std::atoi(argv[2])) : 1;
  cv::setNumThreads(1);
  const char* verbose_env = std::getenv("EVAL_VERBOSE");
  const bool verbose = verbose_env != nullptr && std::string(verbose_env) == "1";
  const PlanarShape shape = MakeLPipeJointShape();
  auto tmpl = PartTemplate2d::FromMesh(shape.mesh_O, 0.00025);
  if (!tmpl.ok()) { std::fprintf(stderr, "%s\n", tmpl.status().ToString().c_str()); return 1; }
  PlanarDetectionParams params;
  params.roi_px = SyntheticConveyorParams{}.belt_px;
  auto detector = PlanarPartDetector::Create(*tmpl, params);
  if (!detector.ok()) { std::fprintf(stderr, "%s\n", detector.status().ToString().c_str()); return 1; }
  const cv::Matx33d H_WI = SeedConveyorHomography();
  const TimeOfDay times[3] = {TimeOfDay::kDay, TimeOfDay::kNoon, TimeOfDay::kNight};
  int success[5][3] = {};
  std::vector<double> times_s, pos_err_mm, yaw_err_deg;
  int total_ok = 0, total = 0;
  uint32_t seed = first_seed;
  for (int lamps = 4; lamps >= 1; --lamps) {
    for (int t = 0; t < 3; ++t) {
      for (int k = 0; k < per_cell; ++k, ++seed) {
        SyntheticConveyorParams sp;
        sp.lamps = lamps;
        sp.time_of_day = times[t];
        auto img = RenderSyntheticConveyorImage(shape, sp, seed);
        if (!img.ok()) { std::fprintf(stderr, "%s\n", img.status().ToString().c_str()); return 1; }
        auto res = detector->Detect(img->gray, H_WI);
        if (!res.ok()) { std::fprintf(stderr, "%s\n", res.status().ToString().c_str()); return 1; }
        if (verbose) PrintResult(lamps, TimeOfDayName(times[t]), seed, *res);
        times_s.push_back(res->timings.total_s);
        ++total;
        bool ok = false;
        if (!res->detections.empty()) {
          const PlanarDetection& d = res->detections[0];
          const SyntheticPartTruth& g = img->parts[0];
          const double e_mm = 1e3 * std::hypot(d.pose_W.x_m - g.pose_W.x_m, d.pose_W.y_m - g.pose_W.y_m);
          const double e_deg = std::abs(WrapAngle(d.pose_W.yaw_rad - g.pose_W.yaw_rad)) * 180.0 / M_PI;
          pos_err_mm.push_back(e_mm);
          yaw_err_deg.push_back(e_deg);
          ok = e_mm <= 1.0 && e_deg <= 1.0;
          if (!ok) std::printf("miss: %d lamp(s) %s seed %u: %.3f mm %.3f deg\n", lamps, TimeOfDayName(times[t]), seed, e_mm, e_deg);
        } else {
          std::printf("miss: %d lamp(s) %s seed %u: no detection (%s)\n", lamps, TimeOfDayName(times[t]), seed,
                      ImageVerdictName(res->quality.verdict));
        }
        success[lamps][t] += ok;
        total_ok += ok;
      }
    }
  }
  const auto pct = [&](int n) { return 100.0 * n / per_cell; };
  std::printf("\nTABLE IV (synthetic): success rate, %d images per cell, success = within 1 mm and 1 deg\n", per_cell);
  std::printf("lamps     day      noon     night    average\n");
  for (int lamps = 4; lamps >= 1; --lamps) {
    const int sum = success[lamps][0] + success[lamps][1] + success[lamps][2];
    std::printf("%d       %6.1f%%  %6.1f%%  %6.1f%%  %6.1f%%\n", lamps, pct(success[lamps][0]), pct(success[lamps][1]),
                pct(success[lamps][2]), 100.0 * sum / (3 * per_cell));
  }
  std::printf("overall %d / %d = %.2f%%\n", total_ok, total, 100.0 * total_ok / total);
  const auto quantile = [](std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
  };
  std::printf("engine time per 640x480 image (one core): median %.3f ms, p99 %.3f ms, max %.3f ms\n",
              1e3 * quantile(times_s, 0.5), 1e3 * quantile(times_s, 0.99), 1e3 * quantile(times_s, 1.0));
  std::printf("pose error of the top detection: median %.3f mm / %.3f deg, p99 %.3f mm / %.3f deg\n",
              quantile(pos_err_mm, 0.5), quantile(yaw_err_deg, 0.5), quantile(pos_err_mm, 0.99),
              quantile(yaw_err_deg, 0.99));
  return 0;
}
