// binpick-eval-3d: accuracy and speed of the 3D recognizer (engine/recognition3d) on seeded synthetic bins and on
// the opencv-doc real scan, side by side with OpenCV's cv::ppf_match_3d::PPF3DDetector when it is linked
// (BINPICK_HAVE_OPENCV_PPF defined and opencv_surface_matching linked).
//   binpick-eval-3d [N scenes per part, default 50] [instances per scene, default 0 = 10 to 30 in a larger bin]
//                   [part: elbow | pipe_elbow | bracket | shaft | real]
// Synthetic: recall at ADD-S < 10% of the diameter among instances with visible fraction >= 60% (search for all),
// precision of the top 4 and time to the top 4 (max_instances = 4), rotation/translation errors of matches.
// EVAL_VERBOSE=1 prints every detection, miss and false detection. Search parameters for side-by-side runs:
// EVAL_PEAKS (voting.peaks_per_reference), EVAL_RATIO (voting.secondary_peak_ratio), EVAL_NORIVAL (no local
// competition), EVAL_RIVALS (max_rivals), EVAL_RIVAL_MARGIN (rival_quick_margin), EVAL_MINREF (min_cluster_references), EVAL_SPACING
// (voting.reference_spacing_rel), EVAL_VPR (verifications_per_round), EVAL_NODISTINCT (distinct_hypotheses off),
// EVAL_REPLACE (replace_score_ratio, 0 = never), EVAL_P2P (icp.point_to_point_weight), EVAL_ICP_IT (icp.iterations_per_level), EVAL_COMMON (voting.common_pair_stride), EVAL_FLAT=1 (parts
// resting on a face within 3 deg, as in a settled pile, instead of uniform orientations); EVAL_TOP4_ONLY=1 skips the search for all (recall), for profiling; EVAL_PEAKS=5 EVAL_RATIO=0.7 EVAL_NORIVAL=1 EVAL_NODISTINCT=1
// EVAL_REPLACE=0 is the search before the free-space ranking of peaks and the local competition (commit 299392c);
// EVAL_NODISTINCT=1 EVAL_REPLACE=0 the search of commit 39d1d10.
// EVAL_BUDGET_S overrides every call's time_budget_s (a large value makes the detections independent of the machine's
// load, for before/after diffs); EVAL_POSES=1 prints every detection's pose and figures as exact hex floats.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "engine/cloud/cloud_io.h"
#include "engine/common/percentile.h"
#include "engine/common/stopwatch.h"
#include "engine/mesh/mesh_import.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/recognition3d/point_grid.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/engine/recognition3d/test_parts.h"

#if defined(BINPICK_HAVE_OPENCV_PPF)
#include <opencv2/surface_matching.hpp>
#include <opencv2/surface_matching/ppf_helpers.hpp>
#endif

namespace binpick {
namespace {

using Clock = StageClock;

using testing_parts::AddS;

struct PartCase {
  std::string name;
  TriangleMesh mesh;
  PartSymmetry symmetry;
};


// The search parameters the environment overrides (see the header comment).
void Tune(DetectionParams& p) {
  if (const char* e = std::getenv("EVAL_PEAKS")) p.voting.peaks_per_reference = std::atoi(e);
  if (const char* e = std::getenv("EVAL_RATIO")) p.voting.secondary_peak_ratio = std::atof(e);
  if (const char* e = std::getenv("EVAL_MINREF")) p.min_cluster_references = std::atoi(e);
  if (const char* e = std::getenv("EVAL_SPACING")) p.voting.reference_spacing_rel = std::atof(e);
  if (const char* e = std::getenv("EVAL_VPR")) p.verifications_per_round = std::atoi(e);
  if (std::getenv("EVAL_NORIVAL")) p.rival_below_inlier_fraction = 0.0;
  if (const char* e = std::getenv("EVAL_RIVALS")) p.max_rivals = std::atoi(e);
  if (const char* e = std::getenv("EVAL_RIVAL_MARGIN")) p.rival_quick_margin = std::atof(e);
  if (std::getenv("EVAL_NODISTINCT")) p.distinct_hypotheses = false;
  if (const char* e = std::getenv("EVAL_REPLACE")) p.replace_score_ratio = std::atof(e);
  if (const char* e = std::getenv("EVAL_P2P")) p.icp.point_to_point_weight = std::atof(e);
  if (const char* e = std::getenv("EVAL_ICP_IT")) p.icp.iterations_per_level = std::atoi(e);
  if (const char* e = std::getenv("EVAL_COMMON")) p.voting.common_pair_stride = std::atoi(e);
  if (const char* e = std::getenv("EVAL_BUDGET_S")) p.time_budget_s = std::atof(e);
}

// EVAL_POSES=1: every detection of one call, pose X_SO and figures as exact hex floats (for bit-for-bit diffs).
void PrintPoses(const std::string& what, const DetectionResult& r) {
  if (!std::getenv("EVAL_POSES")) return;
  std::printf("  %s: %zu detections, budget exhausted %d\n", what.c_str(), r.detections.size(),
              r.budget_exhausted ? 1 : 0);
  for (size_t k = 0; k < r.detections.size(); ++k) {
    const Detection& d = r.detections[k];
    std::printf("  %s pose %zu:", what.c_str(), k);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 4; ++j) std::printf(" %a", d.X_SO.matrix()(i, j));
    }
    std::printf(" inl %a vis %a p %a score %a expl %d votes %a rms %a\n", d.inlier_fraction, d.visible_fraction,
                d.p_value, d.score, d.explained_points, d.votes, d.icp_rms_m);
  }
}

void EvalSynthetic(const PartCase& part, int num_scenes, int instances) {
  PartModelParams mp;
  mp.symmetry = part.symmetry;
  auto model_or = PartModel::Build(part.mesh, mp);
  if (!model_or.ok()) {
    std::printf("%s: model build failed: %s\n", part.name.c_str(), std::string(model_or.status().message()).c_str());
    return;
  }
  const PartModel& model = **model_or;
  std::printf("\n== %s: diameter %.1f mm, %zu voting points, %lld pairs, model %.1f MB, built in %.3f s\n",
              part.name.c_str(), model.diameter_m() * 1e3, model.points_O().size(),
              static_cast<long long>(model.num_pairs()), model.memory_bytes() / 1e6, model.build_seconds());
  {
    // Feature table occupancy: how concentrated the pairs are (flat faces put many pairs in few cells).
    std::vector<int64_t> counts;
    for (int64_t k = 0; k < model.num_keys(); ++k) {
      const int64_t c = model.EntriesEnd(k) - model.EntriesBegin(k);
      if (c > 0) counts.push_back(c);
    }
    std::sort(counts.rbegin(), counts.rend());
    int64_t top = 0;
    for (size_t i = 0; i < counts.size() / 100; ++i) top += counts[i];
    std::printf("  feature cells used %zu of %lld, largest %lld pairs, the largest 1%% hold %.1f%% of the pairs\n",
                counts.size(), static_cast<long long>(model.num_keys()),
                static_cast<long long>(counts.empty() ? 0 : counts[0]), 100.0 * top / std::max<int64_t>(1, model.num_pairs()));
  }
  const double thr = 0.1 * model.diameter_m();
  int instances_dropped = 0, instances_placed = 0;
  std::vector<double> inliers_correct, inliers_false;
  int gt_visible = 0, found_visible = 0, top_returned = 0, top_correct = 0, all_returned = 0, all_correct = 0;
  std::vector<double> cpu_top4, t_top4, t_first, t_all, rot_err_deg, trans_err_mm, adds_rel;
  for (int s = 0; s < num_scenes; ++s) {
    SyntheticBinParams bp;
    bp.seed = 1000 + s;
    // instances > 0: that many in every scene; 0: 10 to 30, varying with the scene (the range), in a
    // 600 x 450 mm bin that holds them.
    bp.num_instances = instances > 0 ? instances : 10 + (s * 7) % 21;
    if (instances <= 0) bp.bin_inner_size_m = Eigen::Vector3d(0.60, 0.45, 0.25);
    if (std::getenv("EVAL_FLAT")) bp.settle_tilt_max_rad = 0.05;  // resting on a face, as in a settled pile
    instances_dropped += static_cast<int>(bp.num_instances);
    auto scene = MakeSyntheticBinScene(part.mesh, bp);
    if (!scene.ok()) {
      std::printf("scene %d: %s\n", s, std::string(scene.status().message()).c_str());
      continue;
    }
    auto cloud = SyntheticSceneCloud_S(*scene);
    if (!cloud.ok()) continue;
    instances_placed += static_cast<int>(scene->instances.size());
    // Top 4 (what a picking cell asks for).
    // The cell's bin ROI: the search runs inside the bin, 5 mm clear of the walls, floor included.
    const Eigen::AlignedBox3d roi_S =
        testing_parts::BinInteriorRoi_S(scene->X_WS, scene->X_WB, bp.bin_inner_size_m, 0.005, -0.005);
    DetectionParams dp;
    dp.roi_S = roi_S;
    dp.bin_planes_S = BinPlanes_S(scene->X_WS.inverse() * scene->X_WB, bp.bin_inner_size_m);
    dp.max_instances = 4;
    Tune(dp);
    const std::clock_t c0 = std::clock();
    auto top = DetectParts(model, *cloud, dp);
    cpu_top4.push_back(static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    if (!top.ok()) {
      std::printf("scene %d: %s\n", s, std::string(top.status().message()).c_str());
      continue;
    }
    t_top4.push_back(top->total_s);
    if (top->first_detection_s >= 0) t_first.push_back(top->first_detection_s);
    for (const Detection& d : top->detections) {
      ++top_returned;
      double best = 1e9;
      for (const auto& inst : scene->instances) best = std::min(best, AddS(model, d.X_SO, inst.X_SO));
      top_correct += best < thr;
      if (std::getenv("EVAL_VERBOSE")) {
        std::printf("  scene %d det: adds %.3f D inl %.3f vis %.3f expl %d p %.1e votes %.0f score %.3f t %.0f ms\n", s,
                    best / model.diameter_m(), d.inlier_fraction, d.visible_fraction, d.explained_points, d.p_value,
                    d.votes, d.score, d.found_after_s * 1e3);
      }
    }
    const auto print_stages = [&](const char* what, const DetectionResult& r) {
      if (!std::getenv("EVAL_VERBOSE")) return;
      std::printf("  scene %d %s: %zu found, prepared %lld refs %d/%d hyps %d tested %d rejected test %d overlap %d "
                  "roi %d replaced %d bin pts %lld budget %d; prep %.0f range %.0f rank %.0f vote %.0f clus %.0f icp %.0f ver %.0f total %.0f ms\n",
                  s, what, r.detections.size(), static_cast<long long>(r.prepared_points), r.references_voted,
                  r.references_available, r.hypotheses, r.clusters_tested, r.rejected_by_test, r.rejected_by_overlap,
                  r.rejected_by_roi, r.replaced, static_cast<long long>(r.bin_points), r.budget_exhausted ? 1 : 0, r.prepare_s * 1e3, r.range_image_s * 1e3, r.ranking_s * 1e3, r.voting_s * 1e3,
                  r.clustering_s * 1e3, r.refine_s * 1e3, r.verify_s * 1e3, r.total_s * 1e3);
    };
    print_stages("top-4", *top);
    PrintPoses(part.name + " scene " + std::to_string(s) + " top-4", *top);
    if (std::getenv("EVAL_TOP4_ONLY")) continue;  // profiling the top-4 call
    // All instances (recall).
    DetectionParams da;
    da.time_budget_s = 10.0;
    Tune(da);
    da.roi_S = roi_S;
    da.bin_planes_S = dp.bin_planes_S;
    da.max_instances = static_cast<int>(scene->instances.size());
    auto all = DetectParts(model, *cloud, da);
    if (!all.ok()) continue;
    print_stages("all", *all);
    PrintPoses(part.name + " scene " + std::to_string(s) + " all", *all);
    t_all.push_back(all->total_s);
    std::vector<uint8_t> matched(scene->instances.size(), 0);
    std::optional<SceneRangeImage> range;
    for (const Detection& d : all->detections) {
      ++all_returned;
      double best = 1e9;
      int best_i = -1;
      for (size_t i = 0; i < scene->instances.size(); ++i) {
        const double a = AddS(model, d.X_SO, scene->instances[i].X_SO);
        if (a < best) best = a, best_i = static_cast<int>(i);
      }
      if (best >= thr && std::getenv("EVAL_VERBOSE")) {
        if (!range) range = *SceneRangeImage::Build(*cloud);
        const VerificationResult v = VerifyPose(model, d.X_SO, *range);
        const Eigen::Vector3d c = d.X_SO * model.centre_O().cast<double>();
        // How the false pose relates to the instance it lies on (in O): tells a flip from a slide.
        const Eigen::Isometry3d rel = scene->instances[best_i].X_SO.inverse() * d.X_SO;
        const Eigen::AngleAxisd aa(rel.linear());
        std::printf("  scene %d false pose = instance %d turned %.1f deg about (%.2f %.2f %.2f)_O, moved (%.1f %.1f "
                    "%.1f) mm in O\n", s, best_i, aa.angle() * 180 / M_PI, aa.axis().x(), aa.axis().y(), aa.axis().z(),
                    rel.translation().x() * 1e3, rel.translation().y() * 1e3, rel.translation().z() * 1e3);
        std::printf("  scene %d FALSE detection at (%.0f %.0f %.0f) mm: nearest instance ADD-S %.2f D, inliers %.3f "
                    "visible %.3f n %d p %.1e boundary %.2f of %d px\n", s, c.x() * 1e3, c.y() * 1e3,
                    c.z() * 1e3, best / model.diameter_m(), v.inlier_fraction, v.visible_fraction,
                    v.explained + v.contradicted, v.p_value, v.boundary_continuation, v.boundary_pixels);
      }
      (best < thr ? inliers_correct : inliers_false).push_back(d.inlier_fraction);
      if (best < thr && best_i >= 0) {
        all_correct++;
        if (!matched[best_i]) {
          matched[best_i] = 1;
          const auto& gt = scene->instances[best_i].X_SO;
          const PoseDistance pd = SymmetricPoseDistance(d.X_SO, gt, model.symmetry());
          rot_err_deg.push_back(pd.rotation_rad * 180.0 / M_PI);
          trans_err_mm.push_back((d.X_SO * model.centre_O().cast<double>() - gt * model.centre_O().cast<double>())
                                     .norm() * 1e3);
          adds_rel.push_back(best / model.diameter_m());
        }
      }
    }
    for (size_t i = 0; i < scene->instances.size(); ++i) {
      if (scene->instances[i].visible_fraction >= 0.6) {
        ++gt_visible;
        found_visible += matched[i];
        if (!matched[i] && std::getenv("EVAL_VERBOSE")) {
          // Would the acceptance test take the true pose? Tells a search miss from a test miss.
          if (!range) range = *SceneRangeImage::Build(*cloud);
          VerificationParams vp;
          const VerificationResult v = VerifyPose(model, scene->instances[i].X_SO, *range, vp);
          const Eigen::Vector3d c = scene->instances[i].X_SO * model.centre_O().cast<double>();
          std::printf("  scene %d missed instance %zu at (%.0f %.0f %.0f) mm: visible %.2f; true pose under the test: "
                      "inliers %.3f visible %.3f n %d p %.1e %s\n", s, i, c.x() * 1e3, c.y() * 1e3, c.z() * 1e3,
                      scene->instances[i].visible_fraction, v.inlier_fraction, v.visible_fraction,
                      v.explained + v.contradicted, v.p_value, v.accepted ? "accepted" : "REJECTED");
        }
      }
    }
  }
  std::printf("%s: %d scenes, %d instances asked, %d placed (%.1f per scene)\n", part.name.c_str(), num_scenes,
              instances_dropped, instances_placed, static_cast<double>(instances_placed) / std::max(1, num_scenes));
  std::printf("  recall (ADD-S < 10%% D, visible >= 60%%): %d / %d = %.1f%%\n", found_visible, gt_visible,
              gt_visible ? 100.0 * found_visible / gt_visible : 0.0);
  std::printf("  precision top-4: %d / %d = %.1f%%   precision all: %d / %d = %.1f%%\n", top_correct, top_returned,
              top_returned ? 100.0 * top_correct / top_returned : 0.0, all_correct, all_returned,
              all_returned ? 100.0 * all_correct / all_returned : 0.0);
  std::printf("  time to top 4: median %.0f ms, p90 %.0f ms; first part: median %.0f ms; all: median %.0f ms\n",
              1e3 * Percentile(t_top4, 0.5), 1e3 * Percentile(t_top4, 0.9), 1e3 * Percentile(t_first, 0.5),
              1e3 * Percentile(t_all, 0.5));
  std::printf("  CPU time to top 4 (this process, robust to a loaded machine): median %.0f ms, p90 %.0f ms\n",
              1e3 * Percentile(cpu_top4, 0.5), 1e3 * Percentile(cpu_top4, 0.9));
  std::printf("  inlier fraction of correct detections: p1 %.3f p5 %.3f p10 %.3f median %.3f; of false ones: max %.3f\n",
              Percentile(inliers_correct, 0.01), Percentile(inliers_correct, 0.05), Percentile(inliers_correct, 0.10),
              Percentile(inliers_correct, 0.5), inliers_false.empty() ? 0.0 : Percentile(inliers_false, 1.0));
  std::printf("  matched errors: rotation median %.2f deg (p90 %.2f), translation median %.2f mm (p90 %.2f), "
              "ADD-S median %.2f%% D\n",
              Percentile(rot_err_deg, 0.5), Percentile(rot_err_deg, 0.9), Percentile(trans_err_mm, 0.5),
              Percentile(trans_err_mm, 0.9), 100.0 * Percentile(adds_rel, 0.5));
}

void EvalRealScan(const std::string& scan_file) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/surface_matching/data/";
  std::ifstream f(dir + "parasaurolophus_6700.ply", std::ios::binary);
  if (!f) {
    std::printf("\nopencv-doc scans not installed: skipping the real scan\n");
    return;
  }
  std::stringstream ss;
  ss << f.rdbuf();
  auto mesh = ImportMesh(ss.str(), MeshFileFormat::kPly, 1e-3);
  auto scene = LoadCloudFile(dir + scan_file, 1e-3);
  if (!mesh.ok() || !scene.ok()) {
    std::printf("real scan: load failed\n");
    return;
  }
  auto t = Clock::now();
  auto model = PartModel::Build(*mesh);
  const double build_s = SecondsSince(t);
  if (!model.ok()) return;
  DetectionParams dp;
  dp.max_instances = 1;
  if (const char* e = std::getenv("EVAL_BUDGET_S")) dp.time_budget_s = std::atof(e);
  t = Clock::now();
  auto ours = DetectParts(**model, scene->cloud, dp);
  const double match_s = SecondsSince(t);
  if (!ours.ok()) {
    std::printf("real scan: %s\n", std::string(ours.status().message()).c_str());
    return;
  }
  std::printf("\n== opencv-doc %s (%zu points), parasaurolophus (diameter %.1f mm)\n", scan_file.c_str(), scene->cloud.size(),
              (*model)->diameter_m() * 1e3);
  std::printf("binpick: model build %.3f s (%.1f MB, %lld pairs); detect+refine+verify %.3f s "
              "(prepare %.3f, range image %.3f, voting %.3f, refine %.3f, verify %.3f), %zu found; %d references, "
              "%d clusters tested, %d rejected by the test\n",
              build_s, (*model)->memory_bytes() / 1e6, static_cast<long long>((*model)->num_pairs()), match_s,
              ours->prepare_s, ours->range_image_s, ours->voting_s, ours->refine_s, ours->verify_s,
              ours->detections.size(), ours->references_voted, ours->clusters_tested, ours->rejected_by_test);
  PrintPoses(scan_file, *ours);
  for (const Detection& d : ours->detections) {
    const Eigen::Vector3d p = d.X_SO.translation();
    const Eigen::Quaterniond q(d.X_SO.linear());
    std::printf("  X_SO p=(%.4f %.4f %.4f) m q=(%.4f %.4f %.4f %.4f) inliers %.3f visible %.3f p=%.2e rms %.2f mm\n",
                p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), d.inlier_fraction, d.visible_fraction, d.p_value,
                d.icp_rms_m * 1e3);
  }
#if defined(BINPICK_HAVE_OPENCV_PPF)
  cv::Mat pc = cv::ppf_match_3d::loadPLYSimple((dir + "parasaurolophus_6700.ply").c_str(), 1);
  cv::Mat pc_scene = cv::ppf_match_3d::loadPLYSimple((dir + scan_file).c_str(), 1);
  // Trained once for both scans (about 40 s).
  static double cv_train_s = 0.0;
  static cv::ppf_match_3d::PPF3DDetector* trained = nullptr;
  if (trained == nullptr) {
    t = Clock::now();
    trained = new cv::ppf_match_3d::PPF3DDetector(0.025, 0.05);
    trained->trainModel(pc);
    cv_train_s = SecondsSince(t);
  }
  cv::ppf_match_3d::PPF3DDetector& detector = *trained;
  t = Clock::now();
  std::vector<cv::ppf_match_3d::Pose3DPtr> results;
  detector.match(pc_scene, results, 1.0 / 40.0, 0.05);
  const double cv_match_s = SecondsSince(t);
  t = Clock::now();
  std::vector<cv::ppf_match_3d::Pose3DPtr> sub(results.begin(), results.begin() + std::min<size_t>(2, results.size()));
  cv::ppf_match_3d::ICP icp(100, 0.005f, 2.5f, 8);
  icp.registerModelToScene(pc, pc_scene, sub);
  const double cv_icp_s = SecondsSince(t);
  std::printf("OpenCV PPF3DDetector: train %.3f s, match %.3f s, ICP %.3f s, %zu poses\n", cv_train_s, cv_match_s,
              cv_icp_s, results.size());
  std::printf("ratios binpick/OpenCV: model build %.4f (goal <= 1/40 = 0.025), match+refine %.4f (goal <= 0.05)\n",
              build_s / cv_train_s, match_s / (cv_match_s + cv_icp_s));
  auto range = SceneRangeImage::Build(scene->cloud);
  for (size_t k = 0; k < sub.size(); ++k) {
    Eigen::Isometry3d X_SO_cv = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) X_SO_cv.linear()(r, c) = sub[k]->pose(r, c);
      X_SO_cv.translation()(r) = sub[k]->pose(r, 3) * 1e-3;
    }
    // OpenCV's pose maps the model file's coordinates; ours maps the same coordinates (the mesh is the same file).
    const VerificationResult v_cv = VerifyPose(**model, X_SO_cv, *range);
    std::printf("OpenCV pose %zu (after its ICP) under our test: inliers %.3f visible %.3f p=%.2e boundary continued "
                "%.2f (%d px), its residual %.3f\n", k, v_cv.inlier_fraction, v_cv.visible_fraction, v_cv.p_value,
                v_cv.boundary_continuation, v_cv.boundary_pixels, sub[k]->residual);
    if (!ours->detections.empty()) {
      const PoseDistance pd = SymmetricPoseDistance(ours->detections[0].X_SO, X_SO_cv, (*model)->symmetry());
      const Eigen::Vector3d c = (*model)->centre_O().cast<double>();
      std::printf("  binpick vs OpenCV pose %zu: rotation %.2f deg, part centre %.2f mm, ADD %.2f mm\n", k,
                  pd.rotation_rad * 180 / M_PI, (ours->detections[0].X_SO * c - X_SO_cv * c).norm() * 1e3,
                  testing_parts::AddS(**model, ours->detections[0].X_SO, X_SO_cv) * 1e3);
    }
  }
#else
  std::printf("OpenCV PPF3DDetector: not linked (define BINPICK_HAVE_OPENCV_PPF and link opencv_surface_matching)\n");
#endif
}

}  // namespace
}  // namespace binpick

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 50;
  const int instances = argc > 2 ? std::atoi(argv[2]) : 0;
  using namespace binpick;
  const std::string only = argc > 3 ? argv[3] : "";
  std::vector<PartCase> parts = {{"elbow", testing_parts::Elbow(), {}},
                                 {"pipe_elbow", testing_parts::PipeElbow(), {}},
                                 {"bracket", testing_parts::BracketWithHoles(), {}},
                                 {"shaft", testing_parts::Shaft(), testing_parts::ShaftSymmetry()}};
  for (const auto& p : parts) {
    if (only.empty() || only == p.name) EvalSynthetic(p, n, instances);
  }
  if (only.empty() || only == "real") {
    for (const char* scan : {"rs1_normals.ply", "rs22_proc2.ply"}) EvalRealScan(scan);
  }
  return 0;
}
