// binpick-eval-3d: accuracy and speed of the 3D pick's recognition on seeded synthetic bins, scored strictly, and on
// the opencv-doc real scans, side by side with OpenCV's cv::ppf_match_3d::PPF3DDetector when it is linked
// (BINPICK_HAVE_OPENCV_PPF defined and opencv_surface_matching linked).
//   binpick-eval-3d [N scenes per part, default 50] [instances per scene, default 0 = 10 to 30 in a 600 x 450 bin;
//                   N > 0: the 400 x 300 bin, 600 x 450 for a part longer than 270 mm]
//                   [part: elbow | pipe_elbow | bracket | shaft | procedural | l_pipe_joint | tools | <workshop tool> |
//                    real]
// Every scene is run through engine/pick's PlanPicks as binpickd runs it for a cell: the bin cell (ROI, floor and
// walls from CellBin), the sensor calibration X_WS, the production time budget (2 s, no deadline), no gripper:
//   top-4: max_detections 4 (the first look of a default pick; precision of its answer);
//   all:   max_detections = the instances in the bin (recall; the same code path and budget, more instances asked).
// Each seeded scene is scored twice, side by side: the random drop (uniform orientations, as dropped) and the same
// drop settled under gravity (SettleInstances: parts lowered and tipped onto stable poses) and rendered again.
// The yardstick (engine/sim/pose_metrics.h): a detection is correct when its ADD minimised over the part's own
// symmetries (found from the mesh, engine/recognition3d/part_symmetry.h) is below 10 % of the diameter, matched one to one
// (a second detection of a matched instance is a false positive); recall over instances >= 60 % visible; errors of
// the matched (rotation over the symmetries, centroid translation), for all and for parts lying flat. The old
// figures (ADD-S < 10 % D, any match, duplicates counted correct) are printed beside them.
// Seeds: report seeds 2000 + scene (EVAL_SEED_BASE overrides); the search defaults and the acceptance test were
// tuned on seeds 1000-1004, so the report seeds are held out. Parts: the four procedural ones and the CAD meshes of
// ../shared/data/workshop-tools (BINPICK_WORKSHOP_TOOLS overrides the folder; mm). EVAL_PILE=random|settled runs
// one kind only; EVAL_VERBOSE=1 prints every miss and false detection; EVAL_TURN_OVER_CHECK=1 runs the detector's
// turn-over check (off by default, engine/recognition3d/turn_over_check.h); EVAL_BUDGET_S=S sets the
// detector's budget by hand (a loaded machine cuts the 2 s one). Exit code 1 when a scene or a pick failed.
// The real scans: DetectParts with max_instances 1 (EVAL_BUDGET_S sets its budget, EVAL_POSES=1 prints the poses).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "engine/cloud/cloud_io.h"
#include "engine/common/file_contents.h"
#include "engine/common/percentile.h"
#include "engine/common/stopwatch.h"
#include "engine/mesh/mesh_import.h"
#include "engine/pick/plan_picks.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/recognition3d/point_grid.h"
#include "engine/sim/bin_depth_render.h"
#include "engine/sim/instance_visibility.h"
#include "engine/recognition3d/part_symmetry.h"
#include "engine/sim/pile_settling.h"
#include "engine/sim/pose_metrics.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/bench/strict_3d_scoring.h"
#include "tests/engine/recognition3d/test_parts.h"

#if defined(BINPICK_HAVE_OPENCV_PPF)
#include <opencv2/surface_matching.hpp>
#include <opencv2/surface_matching/ppf_helpers.hpp>
#endif

namespace binpick {
namespace {

using Clock = StageClock;

using testing_parts::AddS;

bool g_failed = false;  // a scene or a pick failed: exit code 1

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

using eval3d::EvalPart;
using eval3d::Tally;

void EvalSynthetic(EvalPart& part, int num_scenes, int instances) {
  if (absl::Status s = eval3d::PreparePart(&part); !s.ok()) {
    std::printf("%s: %s\n", part.name.c_str(), std::string(s.message()).c_str());
    g_failed = true;
    return;
  }
  std::printf("\n== %s: diameter %.1f mm, %zu voting points, symmetries found: %s (%zu elements)\n",
              part.name.c_str(), part.model->diameter_m() * 1e3, part.model->points_O().size(),
              part.metric->symmetries().description.c_str(), part.metric->symmetries().elements.size());
  const char* pile = std::getenv("EVAL_PILE");
  const bool random = !pile || std::string(pile) == "random", settled = !pile || std::string(pile) == "settled";
  Tally t_random, t_settled;
  g_failed |= eval3d::EvalPiles(part, part, Eigen::Isometry3d::Identity(), num_scenes, instances,
                                random ? &t_random : nullptr, settled ? &t_settled : nullptr) > 0;
  if (random) eval3d::PrintTally(part, "random drop", t_random);
  if (settled) eval3d::PrintTally(part, "settled", t_settled);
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
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // line by line: a long run shows each part as it finishes
  const int n = argc > 1 ? std::atoi(argv[1]) : 50;
  const int instances = argc > 2 ? std::atoi(argv[2]) : 0;
  using namespace binpick;
  const std::string only = argc > 3 ? argv[3] : "";
  std::vector<EvalPart> parts;
  const auto add = [&](std::string name, TriangleMesh mesh, PartSymmetry declared) {
    EvalPart p;
    p.name = std::move(name);
    p.mesh_O = std::move(mesh);
    p.declared = std::move(declared);
    parts.push_back(std::move(p));
  };
  add("elbow", testing_parts::Elbow(), {});
  add("pipe_elbow", testing_parts::PipeElbow(), {});
  add("bracket", testing_parts::BracketWithHoles(), {});
  add("shaft", testing_parts::Shaft(), testing_parts::ShaftSymmetry());
  const size_t procedural = parts.size();
  // The demo's L pipe joint (data/demo, mm): the part of the demo, the cell figures and the eye-in-hand run.
  if (absl::StatusOr<std::string> obj = ReadFileContents(std::string(BINPICK_SOURCE_DIR) + "/data/demo/l_pipe_joint.obj");
      obj.ok() && (only == "l_pipe_joint" || only.empty())) {
    if (absl::StatusOr<TriangleMesh> mesh = ImportMesh(*obj, MeshFileFormat::kObj, 1e-3); mesh.ok()) {
      add("l_pipe_joint", *std::move(mesh), {});
    }
  }
  const size_t tools_begin = parts.size();
  if (only.empty() || (only != "procedural" && only != "real" && only != "elbow" && only != "pipe_elbow" &&
                       only != "bracket" && only != "shaft" && only != "l_pipe_joint")) {
    int failures = 0;
    for (EvalPart& p : eval3d::WorkshopTools(&failures)) parts.push_back(std::move(p));
    g_failed |= failures > 0;
  }
  std::printf("| part | pile | recall strict | recall old ADD-S | top-4 precision strict | top-4 old | rot p50 / p90 deg |"
              " trans p50 / p90 mm | flat rot p50 / p90 | flat trans p50 / p90 |  (table rows follow each part)\n");
  for (size_t k = 0; k < parts.size(); ++k) {
    const bool selected = only.empty() || only == parts[k].name || (only == "procedural" && k < procedural) ||
                          (only == "tools" && k >= tools_begin);
    if (selected) EvalSynthetic(parts[k], n, instances);
  }
  if (only.empty() || only == "real") {
    for (const char* scan : {"rs1_normals.ply", "rs22_proc2.ply"}) EvalRealScan(scan);
  }
  return g_failed ? 1 : 0;
}
