// The seed 001 experiment redone on synthetic images, with issue 17's belt conditions: 4 lamp levels x day/noon/
// night x N images (default 100, i.e. 1200); in every cell every third image also shows a touching pair (0..2 mm
// apart or in contact), an overlapping pair, debris, a part cut by the border or a touching pair with debris
// (engine/sim/belt_eval_images.h); the other images are the seed experiment's, bit for bit. The L-shaped pipe
// joint at random position and angle, the seed's calibration, the demo part's grasp points.
//
// Every image goes through the engine's 2D pick (PlanBeltPicks). Figures:
// - Table IV: the seed experiment's part (the one placed apart, in every image) found within 1 mm and 1 deg.
// - Pickable parts (in full view, on and under nothing, and with at least one grasp within the tilt limit whose
//   footprint, the demo gripper's, is clear of the other parts at their true poses) picked: a grasp offered on a
//   detection within 1 mm / 1 deg of it; per condition.
// - Bad grasps: offered on a part that is overlapped or cut, on a detection that matches no part within
//   1 mm / 1 deg, or whose footprint covers another part at its true pose; and NO_PARTS replies (every image has
//   a part in view).
// - The seed's method side by side on the same images: Otsu threshold, blobs of the part's area, minAreaRect
//   and the corner rule (the one empty corner of the L's bounding square gives the quadrant).
// - Engine time per 640x480 image (the detector's total, one core): median, p99, max; also for the condition
//   images alone.
// Usage: binpick-eval-2d [images_per_cell] [first_seed]. EVAL_VERBOSE=1 prints every reply (no timings).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/common/percentile.h"
#include "engine/grasp/grasp_candidates.h"
#include "engine/pick/belt_grasp_filter.h"
#include "engine/pick/belt_gripper_footprint.h"
#include "engine/pick/belt_neighbour_filter.h"
#include "engine/pick/belt_pick_planner.h"
#include "engine/pick/plan_picks.h"
#include "engine/pick/planar_pose.h"
#include "engine/recognition2d/planar_part_detector.h"
#include "engine/sim/belt_eval_images.h"
#include "engine/sim/synthetic_conveyor_image.h"
#include "tests/bench/grasp_bench_scene.h"

using namespace binpick;

namespace {

constexpr double kRad2Deg = 180.0 / M_PI;

double PosErrMm(const PlanePose2d& a, const PlanePose2d& b) { return 1e3 * std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }
double YawErrDeg(const PlanePose2d& a, const PlanePose2d& b) {
  return std::abs(WrapAngle(a.yaw_rad - b.yaw_rad)) * kRad2Deg;
}
bool Within(const PlanePose2d& a, const PlanePose2d& b, double mm, double deg) {
  return PosErrMm(a, b) <= mm && YawErrDeg(a, b) <= deg;
}

PlanePose2d PoseOf(const PickDetection& d) {
  return PlanePose2d{d.X_WO.translation().x(), d.X_WO.translation().y(), d.yaw_rad};
}

// The seed's method on one image: Otsu on the ROI, outer contours, blobs of 0.8..1.25 of the part's area,
// minAreaRect in W, the yaw's quadrant from the one empty corner of the bounding square (the L fills three of its
// corners: O + R(yaw) (+d, +d) is the empty one). Poses in W.
std::vector<PlanePose2d> SeedMethodPoses(const cv::Mat& gray, const cv::Rect& roi, const cv::Matx33d& H_WI,
                                         double part_area_m2) {
  cv::Mat binary;
  cv::threshold(gray(roi), binary, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(binary, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  const cv::Matx33d H_IW = H_WI.inv();
  std::vector<PlanePose2d> poses;
  for (const auto& contour : contours) {
    std::vector<cv::Point2f> src, ring_W;
    for (const cv::Point& p : contour) src.emplace_back(p.x + roi.x, p.y + roi.y);
    cv::perspectiveTransform(src, ring_W, H_WI);
    const double ratio = std::abs(cv::contourArea(ring_W)) / part_area_m2;
    if (ratio < 0.8 || ratio > 1.25) continue;
    const cv::RotatedRect rect = cv::minAreaRect(ring_W);
    const double half = 0.25 * (rect.size.width + rect.size.height);
    int empty = -1, empties = 0;
    for (int k = 0; k < 4; ++k) {
      const double a = rect.angle * M_PI / 180.0 + k * M_PI / 2 + M_PI / 4;
      const cv::Point2d c_W(rect.center.x + 0.85 * half * std::sqrt(2.0) * std::cos(a),
                            rect.center.y + 0.85 * half * std::sqrt(2.0) * std::sin(a));
      std::vector<cv::Point2d> in{c_W}, out;
      cv::perspectiveTransform(in, out, H_IW);
      const cv::Point q(cvRound(out[0].x) - roi.x, cvRound(out[0].y) - roi.y);
      if (q.x < 0 || q.y < 0 || q.x >= binary.cols || q.y >= binary.rows || binary.at<uchar>(q) == 0) {
        empty = k;
        ++empties;
      }
    }
    if (empties != 1) continue;  // the table has no row for it: no pick point
    poses.push_back({rect.center.x, rect.center.y, WrapAngle(rect.angle * M_PI / 180.0 + empty * M_PI / 2)});
  }
  return poses;
}

// The true parts' silhouettes in the ROI (px), for the footprint checks of the ground truth.
cv::Mat TruthMask(const SyntheticConveyorImage& img, const cv::Rect& roi, const cv::Matx33d& H_WI) {
  cv::Mat mask = cv::Mat::zeros(roi.size(), CV_8UC1);
  const cv::Matx33d H_IW = H_WI.inv();
  for (const SyntheticPartTruth& t : img.parts) {
    std::vector<cv::Point2d> ring_I;
    cv::perspectiveTransform(t.outline_W, ring_I, H_IW);
    std::vector<cv::Point> ring;
    for (const cv::Point2d& p : ring_I) ring.emplace_back(cvRound(p.x) - roi.x, cvRound(p.y) - roi.y);
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{ring}, cv::Scalar(255));
  }
  return mask;
}

// What the ground truth says about grasps, geometrically: the gripper's footprint at X_WT (its polygon on the belt
// plane, engine/pick/belt_gripper_footprint.h) against the other parts' true outlines. A grasp is truly clear when
// it keeps the engine's stated clearance (kNeighbourClearanceM) from every other part, and a collision when it
// reaches one (gap 0). The mask (the true silhouettes, ROI px) is for the dumps only.
struct TruthCheck {
  const SyntheticConveyorImage* img;
  cv::Mat mask;
  cv::Rect roi;
  cv::Matx33d H_WI;
  const std::vector<cv::Point2d>* footprint_T;
  const std::vector<cv::Point2d>* outline_O;  // the detector's template outline, for the engine's own estimate
  // The footprint's distance to the nearest other part's true outline (metres; 1e9 without other parts).
  double GapM(int t, const Eigen::Isometry3d& X_WT) const {
    const std::vector<cv::Point2d> footprint_W = FootprintW(*footprint_T, X_WT);
    double gap_m = 1e9;
    for (size_t o = 0; o < img->parts.size(); ++o) {
      if (static_cast<int>(o) != t) gap_m = std::min(gap_m, FootprintGapM(footprint_W, img->parts[o].outline_W));
    }
    return gap_m;
  }
  // The engine's estimate of the same: the footprint against the other detections' posed outlines (metres).
  double EstimatedGapM(const PickResult& reply, int d, const Eigen::Isometry3d& X_WT) const {
    const std::vector<cv::Point2d> footprint_W = FootprintW(*footprint_T, X_WT);
    double gap_m = 1e9;
    for (size_t j = 0; j < reply.detections.size(); ++j) {
      if (static_cast<int>(j) == d) continue;
      const PickDetection& o = reply.detections[j];
      const double c = std::cos(o.yaw_rad), s = std::sin(o.yaw_rad);
      std::vector<cv::Point2d> outline_W;
      for (const cv::Point2d& p : *outline_O) {
        const double y = o.mirrored ? -p.y : p.y;
        outline_W.emplace_back(o.X_WO.translation().x() + c * p.x - s * y, o.X_WO.translation().y() + s * p.x + c * y);
      }
      gap_m = std::min(gap_m, FootprintGapM(footprint_W, outline_W));
    }
    return gap_m;
  }
  bool Clear(int t, const Eigen::Isometry3d& X_WT) const { return GapM(t, X_WT) >= kNeighbourClearanceM; }
  bool Hits(int t, const Eigen::Isometry3d& X_WT) const { return GapM(t, X_WT) <= 0.0; }
};

// The largest true gap of the grasps on truth part t within the tilt limit (metres; -1 when none is within it).
double BestTrueGapM(const TruthCheck& check, int t, const std::vector<GraspPointModel>& grasp_points) {
  const SyntheticPartTruth& truth = check.img->parts[t];
  const Eigen::Isometry3d X_WO = PlanarPose(truth.pose_W, 0.0, truth.mirrored);
  double best_m = -1.0;
  for (const GraspCandidate& c : RankGraspCandidates({{X_WO, 1.0}}, grasp_points, bench::DemoX_GT())) {
    if (ApproachTiltRad(c.X_WT) <= kDefaultMaxTiltRad + 1e-9) best_m = std::max(best_m, check.GapM(t, c.X_WT));
  }
  return best_m;
}

// Pickable by the truth: in full view, on and under nothing, and one grasp within the tilt limit keeps the
// engine's clearance from every other part.
bool TruthPickable(const TruthCheck& check, int t, const std::vector<GraspPointModel>& grasp_points) {
  return check.img->parts[t].pickable() && BestTrueGapM(check, t, grasp_points) >= kNeighbourClearanceM;
}

struct Tally {
  int pickable = 0, picked = 0, seed_picked = 0;
  int images = 0, no_parts = 0, bad_grasps = 0, seed_on_unpickable = 0;
  int no_parts_with_part = 0;  // NO_PARTS although a part (whole or cut) is in view
  int tight_grasps = 0;        // offered, not bad, but nearer another part than the engine's clearance
  double min_tight_gap_m = 1e9;
  std::vector<double> pair_pos_err_mm, pair_yaw_err_deg;  // detections of the parts of touching pairs
  // Grasps offered or refused for their footprint, on detections within 1 mm / 1 deg of a part, 0-5 mm from
  // another part (true gap, not touching it): the engine's clearance estimate (the footprint against the other
  // detections' posed outlines) minus the true gap, mm; < 0: the estimate errs on the safe side.
  std::vector<double> clearance_err_mm;
  std::vector<double> times_s, cpu_s;
};

// CPU time of this thread, seconds (the engine's own work, whatever else runs on the machine).
double ThreadCpuS() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Index of the truth part a pose matches (within 5 mm / 5 deg), or -1.
int MatchTruth(const std::vector<SyntheticPartTruth>& truth, const PlanePose2d& pose) {
  for (size_t i = 0; i < truth.size(); ++i) {
    if (Within(pose, truth[i].pose_W, 5.0, 5.0)) return static_cast<int>(i);
  }
  return -1;
}

void PrintReply(uint32_t seed, const char* condition, const PickResult& r, bool all_rejections = false) {
  std::printf("image seed %u %s: %s\n", seed, condition, PickStatusName(r.status));
  for (const PickDetection& d : r.detections) {
    std::printf("  detection %.17g %.17g %.17g score %.17g\n", d.X_WO.translation().x(), d.X_WO.translation().y(),
                d.yaw_rad, d.score);
  }
  for (const PickGrasp& g : r.grasps) std::printf("  grasp %d %s\n", g.detection_id, g.grasp_point.c_str());
  for (const PickRejection& j : r.rejections) {
    if (j.detection_id < 0 || all_rejections) {
      std::printf("  rejection %d %s\n", static_cast<int>(j.reason), j.message.c_str());
    }
  }
}

// One offered grasp against the truth: a bad grasp (on a part that is overlapped or cut, on a detection that
// matches no part within 1 mm / 1 deg, or whose footprint reaches another part: a collision) is counted and
// printed; a grasp that is not bad but comes nearer another part than the engine's clearance (its pose error ate
// into the margin) is counted as tight.
void ScoreGrasp(uint32_t image_seed, const PickResult& reply, const PickGrasp& g, const TruthCheck& check,
                Tally* tally) {
  const std::vector<SyntheticPartTruth>& parts = check.img->parts;
  const PlanePose2d p = PoseOf(reply.detections[g.detection_id]);
  const int t = MatchTruth(parts, p);
  const double gap_m = t >= 0 ? check.GapM(t, g.X_WT) : -1.0;
  const bool good = t >= 0 && parts[t].pickable() && Within(p, parts[t].pose_W, 1.0, 1.0) && gap_m > 0.0;
  if (good) {
    tally->tight_grasps += gap_m < kNeighbourClearanceM;
    if (gap_m < kNeighbourClearanceM) tally->min_tight_gap_m = std::min(tally->min_tight_gap_m, gap_m);
    return;
  }
  ++tally->bad_grasps;
  std::printf("bad grasp: seed %u %s on detection %d (truth %d%s%s, %.2f mm %.2f deg, true gap %.3f mm)\n", image_seed,
              g.grasp_point.c_str(), g.detection_id, t, t >= 0 && parts[t].overlapped ? " overlapped" : "",
              t >= 0 && parts[t].cut_by_border ? " cut" : "", t >= 0 ? PosErrMm(p, parts[t].pose_W) : -1.0,
              t >= 0 ? YawErrDeg(p, parts[t].pose_W) : -1.0, 1e3 * gap_m);
}

// The clearance estimate's error (Tally::clearance_err_mm) of the grasp at X_WT on detection d.
void AddClearanceError(const PickResult& reply, int d, const Eigen::Isometry3d& X_WT, const TruthCheck& check,
                       Tally* tally) {
  const PlanePose2d p = PoseOf(reply.detections[d]);
  const int t = MatchTruth(check.img->parts, p);
  if (t < 0 || !Within(p, check.img->parts[t].pose_W, 1.0, 1.0)) return;
  const double true_gap_m = check.GapM(t, X_WT);
  if (!(true_gap_m > 0.0 && true_gap_m < 5e-3)) return;
  tally->clearance_err_mm.push_back(1e3 * (check.EstimatedGapM(reply, d, X_WT) - true_gap_m));
}

// Scores one image's reply and the seed method's poses against the truth.
void ScoreImage(uint32_t image_seed, const PickResult& reply, const std::vector<PlanePose2d>& seed_poses,
                const TruthCheck& check, const std::vector<GraspPointModel>& grasp_points, Tally* tally) {
  const std::vector<SyntheticPartTruth>& parts = check.img->parts;
  ++tally->images;
  tally->no_parts += reply.status == PickStatus::kNoParts;
  if (!parts.empty() && reply.status == PickStatus::kNoParts) {
    ++tally->no_parts_with_part;
    std::printf("NO_PARTS with a part in view: seed %u\n", image_seed);
  }
  for (const PickGrasp& g : reply.grasps) ScoreGrasp(image_seed, reply, g, check, tally);
  for (const PickGrasp& g : reply.grasps) AddClearanceError(reply, g.detection_id, g.X_WT, check, tally);
  for (const PickRejection& j : reply.rejections) {
    if (j.reason == PickRejectionReason::kFootprintCollision && j.detection_id >= 0 && j.X_WT) {
      AddClearanceError(reply, j.detection_id, *j.X_WT, check, tally);
    }
  }
  for (const PlanePose2d& p : seed_poses) {
    const int t = MatchTruth(parts, p);
    tally->seed_on_unpickable += t >= 0 && !parts[t].pickable();
  }
  for (size_t i = 0; i < parts.size(); ++i) {
    const SyntheticPartTruth& truth = parts[i];
    if (!TruthPickable(check, static_cast<int>(i), grasp_points)) continue;
    ++tally->pickable;
    bool picked = false, seed = false;
    for (const PickGrasp& g : reply.grasps) picked |= Within(PoseOf(reply.detections[g.detection_id]), truth.pose_W, 1.0, 1.0);
    for (const PlanePose2d& p : seed_poses) seed |= Within(p, truth.pose_W, 1.0, 1.0);
    if (!picked) {
      std::printf("not picked: seed %u part %zu (its clearest grasp's true gap %.3f mm; reply %s)\n", image_seed, i,
                  1e3 * BestTrueGapM(check, static_cast<int>(i), grasp_points), PickStatusName(reply.status));
    }
    tally->picked += picked;
    tally->seed_picked += seed;
  }
  for (const SyntheticPartTruth& truth : parts) {
    if (truth.neighbour < 0 || truth.overlapped) continue;
    for (const PickDetection& d : reply.detections) {
      if (!Within(PoseOf(d), truth.pose_W, 5.0, 5.0)) continue;
      tally->pair_pos_err_mm.push_back(PosErrMm(PoseOf(d), truth.pose_W));
      tally->pair_yaw_err_deg.push_back(YawErrDeg(PoseOf(d), truth.pose_W));
    }
  }
}

// EVAL_DUMP_DIR=dir EVAL_SEEDS=a,b,..: for those seeds, the detector's own view of the image (its blobs, fits,
// threshold) on stdout and, in dir, the image, the foreground mask and the truth outlines (seed_*.png).
void DumpImage(uint32_t seed, const SyntheticConveyorImage& img, const PickResult& reply, const PlanarPartDetector& detector,
               const cv::Matx33d& H_WI, const cv::Mat& truth_mask) {
  const char* dir = std::getenv("EVAL_DUMP_DIR");
  const char* seeds = std::getenv("EVAL_SEEDS");
  if (dir == nullptr || seeds == nullptr) return;
  const std::string list = std::string(",") + seeds + ",";
  if (list.find("," + std::to_string(seed) + ",") == std::string::npos) return;
  absl::StatusOr<PlanarDetectionResult> r = detector.Detect(img.gray, H_WI);
  PrintReply(seed, "dump", reply, true);
  if (!r.ok()) return;
  const ImageQuality& q = r->quality;
  std::printf("dump seed %u: threshold %.2f noise-aware %d flattened %d contrast %.1f noise %.2f specks %d debris %d\n",
              seed, q.threshold_level, q.noise_aware_threshold, q.background_flattened, q.contrast_levels,
              q.noise_levels, r->specks, r->debris_px);
  for (size_t i = 0; i < img.parts.size(); ++i) {
    const SyntheticPartTruth& t = img.parts[i];
    std::vector<cv::Point2d> ring_I;
    cv::perspectiveTransform(t.outline_W, ring_I, H_WI.inv());
    std::vector<cv::Point> ring;
    for (const cv::Point2d& p : ring_I) ring.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::Mat one = cv::Mat::zeros(img.gray.size(), CV_8UC1);
    cv::fillPoly(one, std::vector<std::vector<cv::Point>>{ring}, cv::Scalar(255));
    cv::erode(one, one, cv::Mat(), cv::Point(-1, -1), 2);
    std::vector<uchar> levels;
    for (int v = 0; v < one.rows; ++v) for (int u = 0; u < one.cols; ++u) if (one.at<uchar>(v, u)) levels.push_back(img.gray.at<uchar>(v, u));
    std::sort(levels.begin(), levels.end());
    std::printf("  truth %zu: %.5f %.5f %.3f deg%s%s median level %d\n", i, t.pose_W.x_m, t.pose_W.y_m,
                t.pose_W.yaw_rad * kRad2Deg, t.overlapped ? " overlapped" : "", t.cut_by_border ? " cut" : "",
                levels.empty() ? -1 : levels[levels.size() / 2]);
  }
  for (const PlanarDetection& d : r->detections) {
    const int t = MatchTruth(img.parts, d.pose_W);
    std::printf("  detection blob %d: %.5f %.5f %.3f deg score %.3f area %.3f rms %.3f mm support %.3f%s -> truth %d "
                "%.2f mm %.2f deg\n", d.blob_id, d.pose_W.x_m, d.pose_W.y_m, d.pose_W.yaw_rad * kRad2Deg, d.score,
                d.area_ratio, d.fit_rms_m * 1e3, d.outline_support, d.overlapped ? " overlapped" : "", t,
                t >= 0 ? PosErrMm(d.pose_W, img.parts[t].pose_W) : -1.0,
                t >= 0 ? YawErrDeg(d.pose_W, img.parts[t].pose_W) : -1.0);
  }
  for (const BlobRejection& j : r->rejections) {
    std::printf("  rejection %s at %.0f %.0f: %s\n", BlobRejectionReasonName(j.reason), j.centre_I.x, j.centre_I.y,
                j.message.c_str());
  }
  const std::string base = std::string(dir) + "/seed_" + std::to_string(seed);
  cv::Mat colour;
  cv::cvtColor(img.gray(r->roi_px), colour, cv::COLOR_GRAY2BGR);
  colour.setTo(cv::Scalar(0, 0, 255), r->foreground_roi & (truth_mask == 0));  // foreground beyond the truth: red
  colour.setTo(cv::Scalar(255, 0, 0), truth_mask & (r->foreground_roi == 0));  // truth not foreground: blue
  cv::imwrite(base + "_gray.png", img.gray);
  cv::imwrite(base + "_mask_vs_truth.png", colour);
}

// What every image of the run shares: the part, its detector and grasps, the gripper and the cell.
struct EvalSetup {
  PlanarShape shape;
  std::optional<PartTemplate2d> tmpl;
  std::optional<PlanarPartDetector> detector;
  std::vector<GraspPointModel> grasp_points;
  std::unique_ptr<GripperCollisionModel> gripper;
  std::vector<cv::Point2d> footprint_T;
  PickCell cell;
  bool verbose = false;
};

// The figures of the whole run: per row of the condition table, Table IV, pose errors, stage timings.
struct EvalFigures {
  std::map<std::string, Tally> rows;  // "none", "touching", ..., and "touching alone", ...
  std::vector<std::string> order;     // of the rows, as first met
  int success[5][3] = {};
  int table4_images = 0;
  std::vector<double> pos_err_mm, yaw_err_deg;
  std::map<std::string, std::vector<double>> stage_s[2];  // the pick's stages (wall), [0] plain images, [1] the rest
};

absl::StatusOr<EvalSetup> MakeSetup() {
  EvalSetup setup;
  setup.shape = MakeLPipeJointShape();
  absl::StatusOr<PartTemplate2d> tmpl = PartTemplate2d::FromMesh(setup.shape.mesh_O, 0.00025);
  if (!tmpl.ok()) return tmpl.status();
  setup.tmpl = *std::move(tmpl);
  setup.cell.roi_px = SyntheticConveyorParams{}.belt_px;
  setup.cell.H_WI = SeedConveyorHomography();
  absl::StatusOr<PlanarPartDetector> detector =
      PlanarPartDetector::Create(*setup.tmpl, PlanarDetectionParamsForPick(setup.cell.roi_px, false, 0));
  if (!detector.ok()) return detector.status();
  setup.detector = *std::move(detector);
  setup.grasp_points = bench::DemoGraspPoints();
  setup.gripper = bench::DemoGripper_T();
  setup.footprint_T = BeltGripperFootprintT(setup.gripper->collision_mesh_B(), kBeltFootprintSlabM);
  const char* verbose_env = std::getenv("EVAL_VERBOSE");
  setup.verbose = verbose_env != nullptr && std::string(verbose_env) == "1";
  return setup;
}

// Renders image `seed` with `params`, picks it as binpickd would (the CPU time of this thread measured), scores it
// into the row `label` and returns the reply (with the image in *img).
absl::StatusOr<PickResult> EvalImage(const EvalSetup& setup, const SyntheticConveyorParams& params, uint32_t seed,
                                     const std::string& label, bool plain, EvalFigures* figures,
                                     SyntheticConveyorImage* img) {
  absl::StatusOr<SyntheticConveyorImage> rendered = RenderSyntheticConveyorImage(setup.shape, params, seed);
  if (!rendered.ok()) return rendered.status();
  *img = *std::move(rendered);
  PickRequest request;
  request.scene.gray = &img->gray;
  request.part.name = "parts/demo-l-joint";
  request.part.grasp_points = setup.grasp_points;
  request.part.detector = &*setup.detector;
  request.gripper.X_GT = bench::DemoX_GT();
  request.gripper.model = setup.gripper.get();
  request.cell = setup.cell;
  PickStageClock clock(std::chrono::system_clock::time_point::max());
  const double cpu0 = ThreadCpuS();
  absl::StatusOr<PickResult> reply = PlanPicks(request, &clock);
  const double cpu_s = ThreadCpuS() - cpu0;
  if (!reply.ok()) return reply.status();
  if (setup.verbose) PrintReply(seed, label.c_str(), *reply);
  double detect_s = 0;
  for (const PickStageTiming& st : clock.timings()) {
    detect_s += st.stage == "detect" ? st.seconds : 0.0;
    figures->stage_s[plain ? 0 : 1][st.stage].push_back(st.seconds);
  }
  if (figures->rows.count(label) == 0) figures->order.push_back(label);
  Tally& tally = figures->rows[label];
  tally.times_s.push_back(detect_s);
  tally.cpu_s.push_back(cpu_s);
  const PickCell& cell = setup.cell;
  const std::vector<PlanePose2d> seed_poses = SeedMethodPoses(img->gray, cell.roi_px, cell.H_WI, setup.tmpl->area_m2());
  const TruthCheck check{&*img, TruthMask(*img, cell.roi_px, cell.H_WI), cell.roi_px, cell.H_WI, &setup.footprint_T,
                         &setup.detector->outline_O()};
  ScoreImage(seed, *reply, seed_poses, check, setup.grasp_points, &tally);
  DumpImage(seed, *img, *reply, *setup.detector, cell.H_WI, check.mask);
  return reply;
}

// Table IV: the seed experiment's part (placed apart, index 0) found within 1 mm / 1 deg.
void ScoreTable4(const SyntheticConveyorImage& img, const PickResult& reply, int lamps, int t, uint32_t seed,
                 const char* condition, EvalFigures* figures) {
  const SyntheticPartTruth& g = img.parts[0];
  double best_mm = 1e9, best_deg = 1e9;
  for (const PickDetection& d : reply.detections) {
    if (PosErrMm(PoseOf(d), g.pose_W) < best_mm) {
      best_mm = PosErrMm(PoseOf(d), g.pose_W);
      best_deg = YawErrDeg(PoseOf(d), g.pose_W);
    }
  }
  const bool ok = best_mm <= 1.0 && best_deg <= 1.0;
  if (best_mm < 1e9) {
    figures->pos_err_mm.push_back(best_mm);
    figures->yaw_err_deg.push_back(best_deg);
  }
  const TimeOfDay times[3] = {TimeOfDay::kDay, TimeOfDay::kNoon, TimeOfDay::kNight};
  if (!ok) {
    std::printf("miss: %d lamp(s) %s seed %u (%s): %.3f mm %.3f deg, %s\n", lamps, TimeOfDayName(times[t]), seed,
                condition, best_mm, best_deg, PickStatusName(reply.status));
  }
  figures->success[lamps][t] += ok;
}

void PrintTable4(const EvalFigures& f, int per_cell) {
  int total_ok = 0;
  std::printf("\nTABLE IV (synthetic): the seed experiment's part within 1 mm and 1 deg, %d images per cell\n", per_cell);
  std::printf("lamps     day      noon     night    average\n");
  for (int lamps = 4; lamps >= 1; --lamps) {
    const int sum = f.success[lamps][0] + f.success[lamps][1] + f.success[lamps][2];
    total_ok += sum;
    std::printf("%d       %6.1f%%  %6.1f%%  %6.1f%%  %6.1f%%\n", lamps, 100.0 * f.success[lamps][0] / per_cell,
                100.0 * f.success[lamps][1] / per_cell, 100.0 * f.success[lamps][2] / per_cell,
                100.0 * sum / (3 * per_cell));
  }
  std::printf("overall %d / %d = %.2f%%\n", total_ok, 12 * per_cell, 100.0 * total_ok / (12 * per_cell));
}

void PrintRow(const char* name, const Tally& t) {
  std::printf("%-22s %6d  %8d  %6d (%6.2f%%)  %6d (%6.2f%%)  %8d  %14d  %10d  %12d  %24d  %16.3f  %18.3f\n", name,
              t.images, t.pickable, t.picked, 100.0 * t.picked / std::max(1, t.pickable), t.seed_picked,
              100.0 * t.seed_picked / std::max(1, t.pickable), t.no_parts, t.no_parts_with_part, t.bad_grasps,
              t.tight_grasps, t.seed_on_unpickable, 1e3 * Percentile(t.times_s, 0.5), 1e3 * Percentile(t.cpu_s, 0.5));
}

void Accumulate(const Tally& t, Tally* sum) {
  sum->images += t.images;
  sum->pickable += t.pickable;
  sum->picked += t.picked;
  sum->seed_picked += t.seed_picked;
  sum->no_parts += t.no_parts;
  sum->no_parts_with_part += t.no_parts_with_part;
  sum->bad_grasps += t.bad_grasps;
  sum->tight_grasps += t.tight_grasps;
  sum->min_tight_gap_m = std::min(sum->min_tight_gap_m, t.min_tight_gap_m);
  sum->seed_on_unpickable += t.seed_on_unpickable;
  sum->times_s.insert(sum->times_s.end(), t.times_s.begin(), t.times_s.end());
  sum->cpu_s.insert(sum->cpu_s.end(), t.cpu_s.begin(), t.cpu_s.end());
  sum->pair_pos_err_mm.insert(sum->pair_pos_err_mm.end(), t.pair_pos_err_mm.begin(), t.pair_pos_err_mm.end());
  sum->pair_yaw_err_deg.insert(sum->pair_yaw_err_deg.end(), t.pair_yaw_err_deg.begin(), t.pair_yaw_err_deg.end());
  sum->clearance_err_mm.insert(sum->clearance_err_mm.end(), t.clearance_err_mm.begin(), t.clearance_err_mm.end());
}

void PrintConditionTable(const EvalFigures& f) {
  std::printf("\ncondition                images  pickable  picked (engine)   picked (seed method)  NO_PARTS  "
              "NO_PARTS w/ part  bad grasps  tight grasps  seed poses on unpickable  detect median ms  "
              "pick CPU median ms\n");
  Tally grid, alone;
  for (const std::string& name : f.order) {
    const Tally& t = f.rows.at(name);
    PrintRow(name.c_str(), t);
    Accumulate(t, name.find(" alone") == std::string::npos ? &grid : &alone);
  }
  PrintRow("all (seed grid)", grid);
  if (alone.images > 0) {
    PrintRow("all (conditions alone)", alone);
    Tally both = grid;
    Accumulate(alone, &both);
    PrintRow("all", both);
    grid = both;
  }
  std::printf("tight grasps (offered, not colliding, nearer another part than %.1f mm): %d, the nearest %.3f mm\n",
              1e3 * kNeighbourClearanceM, grid.tight_grasps, grid.tight_grasps > 0 ? 1e3 * grid.min_tight_gap_m : 0.0);
  std::printf("engine time per 640x480 image (detector, one core): median %.3f ms, p99 %.3f ms, max %.3f ms\n",
              1e3 * Percentile(grid.times_s, 0.5), 1e3 * Percentile(grid.times_s, 0.99),
              1e3 * Percentile(grid.times_s, 1.0));
  std::printf("CPU time of the whole 2D pick per image (this thread): median %.3f ms, p99 %.3f ms, max %.3f ms\n",
              1e3 * Percentile(grid.cpu_s, 0.5), 1e3 * Percentile(grid.cpu_s, 0.99), 1e3 * Percentile(grid.cpu_s, 1.0));
  for (int plain = 0; plain < 2; ++plain) {
    std::printf("stage medians (wall ms), %s:", plain == 0 ? "plain images" : "condition images");
    for (const auto& [stage, v] : f.stage_s[plain]) std::printf(" %s %.3f", stage.c_str(), 1e3 * Percentile(v, 0.5));
    std::printf("\n");
  }
  std::printf("pose error of the detected parts of touching pairs (%zu): median %.3f mm / %.3f deg, p90 %.3f mm / "
              "%.3f deg, max %.3f mm / %.3f deg\n", grid.pair_pos_err_mm.size(), Percentile(grid.pair_pos_err_mm, 0.5),
              Percentile(grid.pair_yaw_err_deg, 0.5), Percentile(grid.pair_pos_err_mm, 0.9),
              Percentile(grid.pair_yaw_err_deg, 0.9), Percentile(grid.pair_pos_err_mm, 1.0),
              Percentile(grid.pair_yaw_err_deg, 1.0));
  std::printf("clearance estimate minus true gap of the %zu grasps (offered or refused for their footprint) 0-5 mm "
              "from another part: median %.3f mm, p5 %.3f mm, p95 %.3f mm, min %.3f mm, max %.3f mm\n",
              grid.clearance_err_mm.size(), Percentile(grid.clearance_err_mm, 0.5),
              Percentile(grid.clearance_err_mm, 0.05), Percentile(grid.clearance_err_mm, 0.95),
              Percentile(grid.clearance_err_mm, 0.0), Percentile(grid.clearance_err_mm, 1.0));
  std::printf("pose error of the seed experiment's part: median %.3f mm / %.3f deg, p99 %.3f mm / %.3f deg\n",
              Percentile(f.pos_err_mm, 0.5), Percentile(f.yaw_err_deg, 0.5), Percentile(f.pos_err_mm, 0.99),
              Percentile(f.yaw_err_deg, 0.99));
}

}  // namespace

int main(int argc, char** argv) {
  const int per_cell = argc > 1 ? std::max(1, std::atoi(argv[1])) : 100;
  const uint32_t first_seed = argc > 2 ? static_cast<uint32_t>(std::atoi(argv[2])) : 1;
  cv::setNumThreads(1);
  absl::StatusOr<EvalSetup> setup = MakeSetup();
  if (!setup.ok()) { std::fprintf(stderr, "%s\n", setup.status().ToString().c_str()); return 1; }
  const TimeOfDay times[3] = {TimeOfDay::kDay, TimeOfDay::kNoon, TimeOfDay::kNight};
  EvalFigures figures;
  uint32_t seed = first_seed, alone_seed = kBeltEvalAloneSeedBase + first_seed;
  for (int lamps = 4; lamps >= 1; --lamps) {
    for (int t = 0; t < 3; ++t) {
      for (int k = 0; k < per_cell; ++k, ++seed) {
        const BeltEvalCondition condition = BeltEvalConditionOf(k);
        SyntheticConveyorImage img;
        absl::StatusOr<PickResult> reply =
            EvalImage(*setup, BeltEvalImageParams(lamps, times[t], k), seed, BeltEvalConditionName(condition),
                      condition == BeltEvalCondition::kNone, &figures, &img);
        if (!reply.ok()) { std::fprintf(stderr, "%s\n", reply.status().ToString().c_str()); return 1; }
        ScoreTable4(img, *reply, lamps, t, seed, BeltEvalConditionName(condition), &figures);
      }
      // The conditions alone (no part placed apart): every fifth image's worth, seeds of their own.
      for (int j = 0; j < per_cell / 5; ++j, ++alone_seed) {
        const BeltEvalCondition condition = BeltEvalAloneConditionOf(j);
        SyntheticConveyorImage img;
        const std::string label = std::string(BeltEvalConditionName(condition)) + " alone";
        absl::StatusOr<PickResult> reply = EvalImage(*setup, BeltEvalAloneImageParams(lamps, times[t], j), alone_seed,
                                                     label, false, &figures, &img);
        if (!reply.ok()) { std::fprintf(stderr, "%s\n", reply.status().ToString().c_str()); return 1; }
      }
    }
  }
  PrintTable4(figures, per_cell);
  PrintConditionTable(figures);
  return 0;
}
