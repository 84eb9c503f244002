// binpick-eval-3d: accuracy and speed of the 3D pick's recognition on seeded synthetic bins, scored strictly, and on
// the opencv-doc real scans, side by side with OpenCV's cv::ppf_match_3d::PPF3DDetector when it is linked
// (BINPICK_HAVE_OPENCV_PPF defined and opencv_surface_matching linked).
//   binpick-eval-3d [N scenes per part, default 50] [instances per scene, default 0 = 10 to 30 in a 600 x 450 bin;
//                   N > 0: the 400 x 300 bin, 600 x 450 for a part longer than 270 mm]
//                   [part: elbow | pipe_elbow | bracket | shaft | procedural | tools | <workshop tool> | real]
// Every scene is run through engine/pick's PlanPicks as binpickd runs it for a cell: the bin cell (ROI, floor and
// walls from CellBin), the sensor calibration X_WS, the production time budget (2 s, no deadline), no gripper:
//   top-4: max_detections 4 (the first look of a default pick; precision of its answer);
//   all:   max_detections = the instances in the bin (recall; the same code path and budget, more instances asked).
// Each seeded scene is scored twice, side by side: the random drop (uniform orientations, as dropped) and the same
// drop settled under gravity (SettleInstances: parts lowered and tipped onto stable poses) and rendered again.
// The yardstick (engine/sim/pose_metrics.h): a detection is correct when its ADD minimised over the part's own
// symmetries (found from the mesh, engine/sim/part_symmetry.h) is below 10 % of the diameter, matched one to one
// (a second detection of a matched instance is a false positive); recall over instances >= 60 % visible; errors of
// the matched (rotation over the symmetries, centroid translation), for all and for parts lying flat. The old
// figures (ADD-S < 10 % D, any match, duplicates counted correct) are printed beside them.
// Seeds: report seeds 2000 + scene (EVAL_SEED_BASE overrides); the search defaults and the acceptance test were
// tuned on seeds 1000-1004, so the report seeds are held out. Parts: the four procedural ones and the CAD meshes of
// ../shared/data/workshop-tools (BINPICK_WORKSHOP_TOOLS overrides the folder; mm). EVAL_PILE=random|settled runs
// one kind only; EVAL_VERBOSE=1 prints every miss and false detection. Exit code 1 when a scene or a pick failed.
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
#include "engine/sim/part_symmetry.h"
#include "engine/sim/pile_settling.h"
#include "engine/sim/pose_metrics.h"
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

// One part under evaluation: its mesh (metres), the symmetry its model declares, the voting model PlanPicks uses
// and the strict yardstick with the symmetries found from the mesh.
struct EvalPart {
  std::string name;
  TriangleMesh mesh_O;
  PartSymmetry declared;
  std::shared_ptr<const PartModel> model;
  std::unique_ptr<SymmetricPoseMetric> metric;
};

absl::Status PreparePart(EvalPart* part) {
  PartModelParams mp;
  mp.symmetry = part->declared;
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(part->mesh_O, mp);
  if (!model.ok()) return model.status();
  part->model = std::move(*model);
  absl::StatusOr<PartSymmetries> symmetries = FindPartSymmetries(part->mesh_O);
  if (!symmetries.ok()) return symmetries.status();
  part->metric = std::make_unique<SymmetricPoseMetric>(part->mesh_O, std::move(*symmetries));
  return absl::OkStatus();
}

// The detections of one PlanPicks call (X_WO, W) and its times.
struct Look {
  std::vector<Eigen::Isometry3d> X_WO;
  double wall_s = 0.0, cpu_s = 0.0;
};

// PlanPicks for the bin cell of `scene` (its bin, its sensor pose as the calibration), asking for max_detections.
absl::StatusOr<Look> PlanPicksLook(const EvalPart& part, const SyntheticBinScene& scene, const PointCloud& cloud_S,
                                   const SyntheticBinParams& bin, int max_detections) {
  PickRequest request;
  request.scene.cloud = &cloud_S;
  request.scene.camera = scene.camera;
  request.part.name = "parts/" + part.name;
  request.part.model = part.model.get();
  request.part.mesh_O = &part.mesh_O;
  PickCell cell;
  cell.bin = CellBin(scene.X_WB, bin.bin_inner_size_m, bin.bin_wall_thickness_m);
  cell.sensor_to_world = SensorToWorldMapping(scene.X_WS);
  request.cell = cell;
  request.options.max_detections = max_detections;
  PickStageClock clock(std::chrono::system_clock::time_point::max());
  const std::clock_t c0 = std::clock();
  const auto t0 = Clock::now();
  absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
  Look look;
  look.wall_s = SecondsSince(t0);
  look.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  if (!result.ok()) return result.status();
  for (const PickDetection& d : result->detections) look.X_WO.push_back(d.X_WO);
  return look;
}

// The scene settled under gravity and rendered again (instances' poses and visibility updated).
absl::Status SettleScene(const TriangleMesh& mesh_O, const SyntheticBinParams& bin, SyntheticBinScene* scene) {
  std::vector<Eigen::Isometry3d> X_WO;
  for (const SyntheticInstance& inst : scene->instances) X_WO.push_back(inst.X_WO);
  absl::StatusOr<SettleResult> settled = SettleInstances(mesh_O, bin, &X_WO);
  if (!settled.ok()) return settled.status();
  if (absl::Status s = RenderBinDepth(mesh_O, scene->bin_mesh_W, X_WO, scene->camera, scene->X_WS, bin,
                                      bin.seed * 7919u + 17u, &scene->depth_m, &scene->instance_id);
      !s.ok()) {
    return s;
  }
  absl::StatusOr<std::vector<InstanceVisibility>> vis =
      MeasureInstanceVisibility(mesh_O, X_WO, scene->instance_id, scene->camera, scene->X_WS);
  if (!vis.ok()) return vis.status();
  for (size_t i = 0; i < X_WO.size(); ++i) {
    SyntheticInstance& inst = scene->instances[i];
    inst.X_WO = X_WO[i];
    inst.X_SO = scene->X_WS.inverse() * X_WO[i];
    inst.visible_pixels = (*vis)[i].visible_pixels;
    inst.silhouette_pixels = (*vis)[i].silhouette_pixels;
    inst.visible_fraction = (*vis)[i].visible_fraction;
  }
  return absl::OkStatus();
}

// The figures of one part and one kind of pile, strict and old.
struct Tally {
  int scenes = 0, placed = 0, visible = 0, found = 0, found_old = 0, flat_visible = 0, flat_found = 0;
  int top_returned = 0, top_correct = 0, top_correct_old = 0, all_returned = 0, all_correct = 0, all_correct_old = 0;
  std::vector<double> rot_deg, trans_mm, flat_rot_deg, flat_trans_mm, adds_rot_deg, top_wall_ms, top_cpu_ms,
      all_wall_ms;
};

// ADD over the symmetries of every detection against every instance (pruned at the threshold).
std::vector<std::vector<double>> AddMatrix(const EvalPart& part, const std::vector<Eigen::Isometry3d>& X_WO_found,
                                           const SyntheticBinScene& scene, double thr) {
  std::vector<std::vector<double>> add(X_WO_found.size());
  for (size_t d = 0; d < X_WO_found.size(); ++d) {
    for (const SyntheticInstance& inst : scene.instances) add[d].push_back(part.metric->Add(X_WO_found[d], inst.X_WO, thr));
  }
  return add;
}

// The old yardstick: per detection the instance of least ADD-S (-1 when none is below thr).
std::vector<int> OldMatches(const EvalPart& part, const std::vector<Eigen::Isometry3d>& X_WO_found,
                            const SyntheticBinScene& scene, double thr) {
  std::vector<int> out;
  for (const Eigen::Isometry3d& X : X_WO_found) {
    double best = thr;
    int best_i = -1;
    for (size_t i = 0; i < scene.instances.size(); ++i) {
      const double a = AddS(*part.model, X, scene.instances[i].X_WO);
      if (a < best) best = a, best_i = static_cast<int>(i);
    }
    out.push_back(best_i);
  }
  return out;
}

void ScoreTop4(const EvalPart& part, const Look& top, const SyntheticBinScene& scene, Tally* t) {
  const double thr = 0.1 * part.model->diameter_m();
  const OneToOneMatch m = MatchOneToOne(AddMatrix(part, top.X_WO, scene, thr), scene.instances.size(), thr);
  const std::vector<int> old = OldMatches(part, top.X_WO, scene, thr);
  t->top_returned += top.X_WO.size();
  for (size_t d = 0; d < top.X_WO.size(); ++d) {
    t->top_correct += m.instance_of_detection[d] >= 0;
    t->top_correct_old += old[d] >= 0;
  }
  t->top_wall_ms.push_back(1e3 * top.wall_s);
  t->top_cpu_ms.push_back(1e3 * top.cpu_s);
}

void ScoreAll(const EvalPart& part, const Look& all, const SyntheticBinScene& scene, int seed, Tally* t) {
  const double thr = 0.1 * part.model->diameter_m();
  const OneToOneMatch m = MatchOneToOne(AddMatrix(part, all.X_WO, scene, thr), scene.instances.size(), thr);
  const std::vector<int> old = OldMatches(part, all.X_WO, scene, thr);
  std::vector<uint8_t> old_matched(scene.instances.size(), 0);
  t->all_returned += all.X_WO.size();
  for (size_t d = 0; d < all.X_WO.size(); ++d) {
    t->all_correct += m.instance_of_detection[d] >= 0;
    t->all_correct_old += old[d] >= 0;
    if (old[d] >= 0) old_matched[old[d]] = 1;
    if (m.instance_of_detection[d] < 0 && std::getenv("EVAL_VERBOSE")) {
      std::printf("  seed %d: false detection %zu (old yardstick: %s)\n", seed, d, old[d] >= 0 ? "correct" : "false");
    }
  }
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const SyntheticInstance& inst = scene.instances[i];
    const bool flat = part.metric->LiesFlat(inst.X_WO);
    const int d = m.detection_of_instance[i];
    if (d >= 0) {
      const PoseError e = part.metric->Error(all.X_WO[d], inst.X_WO);
      (flat ? t->flat_rot_deg : t->rot_deg).push_back(e.rotation_rad * 180.0 / M_PI);
      (flat ? t->flat_trans_mm : t->trans_mm).push_back(e.translation_m * 1e3);
    }
    if (inst.visible_fraction < 0.6) continue;
    ++t->visible;
    t->flat_visible += flat;
    t->found += d >= 0;
    t->flat_found += flat && d >= 0;
    t->found_old += old_matched[i];
    if (d < 0 && std::getenv("EVAL_VERBOSE")) {
      std::printf("  seed %d: missed instance %zu (visible %.2f, %s)\n", seed, i, inst.visible_fraction,
                  flat ? "flat" : "not flat");
    }
  }
  t->all_wall_ms.push_back(1e3 * all.wall_s);
}

std::string Pct(int a, int b) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%d / %d = %.1f%%", a, b, b ? 100.0 * a / b : 0.0);
  return buf;
}

void PrintTally(const EvalPart& part, const char* pile, const Tally& t) {
  std::printf("%s, %s: %d scenes, %d parts placed (%.1f per scene)\n", part.name.c_str(), pile, t.scenes, t.placed,
              static_cast<double>(t.placed) / std::max(1, t.scenes));
  std::printf("  recall (visible >= 60%%):   strict %s   old ADD-S %s\n", Pct(t.found, t.visible).c_str(),
              Pct(t.found_old, t.visible).c_str());
  std::printf("  recall of flat parts:      strict %s\n", Pct(t.flat_found, t.flat_visible).c_str());
  std::printf("  precision top-4:           strict %s   old ADD-S %s\n", Pct(t.top_correct, t.top_returned).c_str(),
              Pct(t.top_correct_old, t.top_returned).c_str());
  std::printf("  precision all:             strict %s   old ADD-S %s\n", Pct(t.all_correct, t.all_returned).c_str(),
              Pct(t.all_correct_old, t.all_returned).c_str());
  std::printf("  errors, not flat (%zu): rotation p50 %.2f p90 %.2f deg, translation p50 %.2f p90 %.2f mm\n",
              t.rot_deg.size(), Percentile(t.rot_deg, 0.5), Percentile(t.rot_deg, 0.9), Percentile(t.trans_mm, 0.5),
              Percentile(t.trans_mm, 0.9));
  std::printf("  errors, flat (%zu):     rotation p50 %.2f p90 %.2f deg, translation p50 %.2f p90 %.2f mm\n",
              t.flat_rot_deg.size(), Percentile(t.flat_rot_deg, 0.5), Percentile(t.flat_rot_deg, 0.9),
              Percentile(t.flat_trans_mm, 0.5), Percentile(t.flat_trans_mm, 0.9));
  std::printf("  PlanPicks top-4: wall median %.0f p90 %.0f ms, CPU median %.0f p90 %.0f ms; all: wall median %.0f ms\n",
              Percentile(t.top_wall_ms, 0.5), Percentile(t.top_wall_ms, 0.9), Percentile(t.top_cpu_ms, 0.5),
              Percentile(t.top_cpu_ms, 0.9), Percentile(t.all_wall_ms, 0.5));
  std::printf("| %s | %s | %s | %s | %s | %s | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f |\n",
              part.name.c_str(), pile, Pct(t.found, t.visible).c_str(), Pct(t.found_old, t.visible).c_str(),
              Pct(t.top_correct, t.top_returned).c_str(), Pct(t.top_correct_old, t.top_returned).c_str(),
              Percentile(t.rot_deg, 0.5), Percentile(t.rot_deg, 0.9), Percentile(t.trans_mm, 0.5),
              Percentile(t.trans_mm, 0.9), Percentile(t.flat_rot_deg, 0.5), Percentile(t.flat_rot_deg, 0.9),
              Percentile(t.flat_trans_mm, 0.5), Percentile(t.flat_trans_mm, 0.9));
}

// Both looks of one scene, scored into `t`.
void EvalScene(const EvalPart& part, const SyntheticBinScene& scene, const SyntheticBinParams& bp, Tally* t) {
  absl::StatusOr<PointCloud> cloud = SyntheticSceneCloud_S(scene);
  if (!cloud.ok()) {
    std::printf("seed %u: %s\n", bp.seed, std::string(cloud.status().message()).c_str());
    g_failed = true;
    return;
  }
  ++t->scenes;
  t->placed += scene.instances.size();
  absl::StatusOr<Look> top = PlanPicksLook(part, scene, *cloud, bp, 4);
  absl::StatusOr<Look> all = PlanPicksLook(part, scene, *cloud, bp, static_cast<int>(scene.instances.size()));
  if (!top.ok() || !all.ok()) {
    std::printf("seed %u: PlanPicks: %s\n", bp.seed, std::string((top.ok() ? all : top).status().message()).c_str());
    g_failed = true;
    return;
  }
  ScoreTop4(part, *top, scene, t);
  ScoreAll(part, *all, scene, static_cast<int>(bp.seed), t);
}

void EvalSynthetic(EvalPart& part, int num_scenes, int instances) {
  if (absl::Status s = PreparePart(&part); !s.ok()) {
    std::printf("%s: %s\n", part.name.c_str(), std::string(s.message()).c_str());
    g_failed = true;
    return;
  }
  std::printf("\n== %s: diameter %.1f mm, %zu voting points, symmetries found: %s (%zu elements)\n",
              part.name.c_str(), part.model->diameter_m() * 1e3, part.model->points_O().size(),
              part.metric->symmetries().description.c_str(), part.metric->symmetries().elements.size());
  const char* pile = std::getenv("EVAL_PILE");
  const bool random = !pile || std::string(pile) == "random", settled = !pile || std::string(pile) == "settled";
  const int seed_base = std::getenv("EVAL_SEED_BASE") ? std::atoi(std::getenv("EVAL_SEED_BASE")) : 2000;
  Tally t_random, t_settled;
  for (int s = 0; s < num_scenes; ++s) {
    SyntheticBinParams bp;
    bp.seed = static_cast<uint32_t>(seed_base + s);
    bp.num_instances = instances > 0 ? instances : 10 + (s * 7) % 21;
    // The larger bin also for a part that does not fit the default 400 x 300 mm floor (the longer tools).
    if (instances <= 0 || part.mesh_O.BoundsDiagonal() >= 0.9 * 0.30) {
      bp.bin_inner_size_m = Eigen::Vector3d(0.60, 0.45, 0.25);
    }
    absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(part.mesh_O, bp);
    if (!scene.ok()) {
      std::printf("seed %u: %s\n", bp.seed, std::string(scene.status().message()).c_str());
      g_failed = true;
      continue;
    }
    if (random) EvalScene(part, *scene, bp, &t_random);
    if (!settled) continue;
    if (absl::Status st = SettleScene(part.mesh_O, bp, &*scene); !st.ok()) {
      std::printf("seed %u: settling: %s\n", bp.seed, std::string(st.message()).c_str());
      g_failed = true;
      continue;
    }
    EvalScene(part, *scene, bp, &t_settled);
  }
  if (random) PrintTally(part, "random drop", t_random);
  if (settled) PrintTally(part, "settled", t_settled);
}

// The workshop-tools CAD meshes (mm), sorted by name; none when the folder is missing.
std::vector<EvalPart> WorkshopTools() {
  const char* env = std::getenv("BINPICK_WORKSHOP_TOOLS");
  const std::filesystem::path dir = env ? env : std::string(BINPICK_SOURCE_DIR) + "/../shared/data/workshop-tools";
  std::vector<std::filesystem::path> meshes;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (std::filesystem::exists(entry.path() / "mesh.ply")) meshes.push_back(entry.path());
  }
  std::sort(meshes.begin(), meshes.end());
  std::vector<EvalPart> parts;
  for (const auto& m : meshes) {
    absl::StatusOr<std::string> bytes = ReadFileContents((m / "mesh.ply").string());
    absl::StatusOr<TriangleMesh> mesh =
        bytes.ok() ? ImportMesh(*bytes, MeshFileFormat::kPly, 1e-3) : absl::StatusOr<TriangleMesh>(bytes.status());
    if (!mesh.ok()) {
      std::printf("%s: %s\n", m.string().c_str(), std::string(mesh.status().message()).c_str());
      g_failed = true;
      continue;
    }
    EvalPart p;
    p.name = m.filename().string();
    p.mesh_O = std::move(*mesh);
    parts.push_back(std::move(p));
  }
  if (meshes.empty()) std::printf("no workshop tools in %s\n", dir.string().c_str());
  return parts;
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
    p.declared = declared;
    parts.push_back(std::move(p));
  };
  add("elbow", testing_parts::Elbow(), {});
  add("pipe_elbow", testing_parts::PipeElbow(), {});
  add("bracket", testing_parts::BracketWithHoles(), {});
  add("shaft", testing_parts::Shaft(), testing_parts::ShaftSymmetry());
  const size_t procedural = parts.size();
  if (only.empty() || (only != "procedural" && only != "real" && only != "elbow" && only != "pipe_elbow" &&
                       only != "bracket" && only != "shaft")) {
    for (EvalPart& p : WorkshopTools()) parts.push_back(std::move(p));
  }
  std::printf("| part | pile | recall strict | recall old ADD-S | top-4 precision strict | top-4 old | rot p50 / p90 deg |"
              " trans p50 / p90 mm | flat rot p50 / p90 | flat trans p50 / p90 |  (table rows follow each part)\n");
  for (size_t k = 0; k < parts.size(); ++k) {
    const bool selected = only.empty() || only == parts[k].name || (only == "procedural" && k < procedural) ||
                          (only == "tools" && k >= procedural);
    if (selected) EvalSynthetic(parts[k], n, instances);
  }
  if (only.empty() || only == "real") {
    for (const char* scan : {"rs1_normals.ply", "rs22_proc2.ply"}) EvalRealScan(scan);
  }
  return g_failed ? 1 : 0;
}
