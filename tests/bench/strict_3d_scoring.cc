#include "tests/bench/strict_3d_scoring.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>

#include "engine/common/file_contents.h"
#include "engine/common/percentile.h"
#include "engine/common/stopwatch.h"
#include "engine/mesh/mesh_import.h"
#include "engine/pick/plan_picks.h"
#include "engine/sim/bin_depth_render.h"
#include "engine/sim/instance_visibility.h"
#include "engine/recognition3d/part_symmetry.h"
#include "engine/sim/pile_settling.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick::eval3d {
namespace {

using Clock = StageClock;
using testing_parts::AddS;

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

// Whether X_WO (a false detection) is an instance of `scene` turned over: its ADD to the instance turned by one of
// the part's turn-overs (PartModel::turn_overs_O) is below thr.
bool TurnedOver(const EvalPart& part, const Eigen::Isometry3d& X_WO, const SyntheticBinScene& scene, double thr) {
  for (const SyntheticInstance& inst : scene.instances) {
    for (const Eigen::Isometry3d& X_OO : part.model->turn_overs_O()) {
      if (part.metric->Add(X_WO, inst.X_WO * X_OO, thr) < thr) return true;
    }
  }
  return false;
}

// Counts a look's false detections that are turned-over instances; EVAL_VERBOSE=1 prints each false one (the part
// centre in S, for finding it in the detector's log).
int CountTurnedOver(const EvalPart& part, const std::vector<Eigen::Isometry3d>& X_WO, const OneToOneMatch& m,
                    const SyntheticBinScene& scene, const char* look, double thr) {
  int turned = 0;
  for (size_t d = 0; d < X_WO.size(); ++d) {
    if (m.instance_of_detection[d] >= 0) continue;
    const bool is_turned = TurnedOver(part, X_WO[d], scene, thr);
    turned += is_turned;
    if (!std::getenv("EVAL_VERBOSE")) continue;
    const Eigen::Vector3d c_S = scene.X_WS.inverse() * X_WO[d] * part.model->centre_O().cast<double>();
    PoseError nearest;
    nearest.translation_m = 1e9;
    for (const SyntheticInstance& inst : scene.instances) {
      const PoseError e = part.metric->Error(X_WO[d], inst.X_WO);
      if (e.translation_m < nearest.translation_m) nearest = e;
    }
    std::printf("  %s false detection %zu%s, centre in S %.4f %.4f %.4f; nearest instance %.1f mm, %.1f deg off\n",
                look, d, is_turned ? " (turned over)" : "", c_S.x(), c_S.y(), c_S.z(), 1e3 * nearest.translation_m,
                nearest.rotation_rad * 180.0 / M_PI);
  }
  return turned;
}

// The axis of the part frame (as "+X" ... "-Z") nearest to world up at X_WO.
std::string UpAxis(const Eigen::Isometry3d& X_WO) {
  const Eigen::Vector3d up_O = X_WO.linear().transpose() * Eigen::Vector3d::UnitZ();
  int axis = 0;
  up_O.cwiseAbs().maxCoeff(&axis);
  return std::string(up_O[axis] >= 0.0 ? "+" : "-") + "XYZ"[axis];
}

// The picked model's acceptance test at each outcome's true pose (X_SOpicked = X_SC * X_OC^-1), filled in for the
// outcomes from `first` on.
void VerifyAtTruth(const EvalPart& picked, const Eigen::Isometry3d& X_OC, const SyntheticBinScene& scene,
                   const PointCloud& cloud_S, size_t first, Tally* t) {
  absl::StatusOr<SceneRangeImage> range = SceneRangeImage::Build(cloud_S);
  if (!range.ok()) return;
  for (size_t k = first; k < t->outcomes.size(); ++k) {
    InstanceOutcome& o = t->outcomes[k];
    o.at_truth = VerifyPose(*picked.model, scene.instances[o.instance].X_SO * X_OC.inverse(), *range);
  }
}

std::string Pct(int a, int b) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%d / %d = %.1f%%", a, b, b ? 100.0 * a / b : 0.0);
  return buf;
}

// Both looks of one scene, picked with `picked`, scored against `scored` (X_WC = X_WO * X_OC), into `t`.
absl::Status EvalScene(const EvalPart& picked, const EvalPart& scored, const Eigen::Isometry3d& X_OC,
                       const SyntheticBinScene& scene, const SyntheticBinParams& bp, Tally* t) {
  absl::StatusOr<PointCloud> cloud = SyntheticSceneCloud_S(scene);
  if (!cloud.ok()) return cloud.status();
  ++t->scenes;
  t->placed += scene.instances.size();
  absl::StatusOr<Look> top = PlanPicksLook(picked, scene, *cloud, bp, 4);
  absl::StatusOr<Look> all = PlanPicksLook(picked, scene, *cloud, bp, static_cast<int>(scene.instances.size()));
  if (!top.ok() || !all.ok()) return (top.ok() ? all : top).status();
  for (Look* look : {&*top, &*all}) {
    for (Eigen::Isometry3d& X : look->X_WO) X = X * X_OC;
  }
  ScoreTop4(scored, *top, scene, t);
  const size_t first = t->outcomes.size();
  ScoreAll(scored, *all, scene, static_cast<int>(bp.seed), t);
  VerifyAtTruth(picked, X_OC, scene, *cloud, first, t);
  return absl::OkStatus();
}

int Report(const SyntheticBinParams& bp, const char* what, const absl::Status& s) {
  if (s.ok()) return 0;
  std::printf("seed %u: %s%s\n", bp.seed, what, std::string(s.message()).c_str());
  return 1;
}

}  // namespace

void ScoreTop4(const EvalPart& part, const Look& top, const SyntheticBinScene& scene, Tally* t) {
  const double thr = 0.1 * part.model->diameter_m();
  const OneToOneMatch m = MatchOneToOne(AddMatrix(part, top.X_WO, scene, thr), scene.instances.size(), thr);
  const std::vector<int> old = OldMatches(part, top.X_WO, scene, thr);
  t->top_returned += top.X_WO.size();
  for (size_t d = 0; d < top.X_WO.size(); ++d) {
    t->top_correct += m.instance_of_detection[d] >= 0;
    t->top_correct_old += old[d] >= 0;
  }
  t->top_turned += CountTurnedOver(part, top.X_WO, m, scene, "top-4", thr);
  ++t->top_looks;
  t->top_cut += top.budget_exhausted;
  t->top_wall_ms.push_back(1e3 * top.wall_s);
  t->top_turn_over_ms.push_back(1e3 * top.turn_over_s);
  t->top_cpu_ms.push_back(1e3 * top.cpu_s);
}

void ScoreAll(const EvalPart& part, const Look& all, const SyntheticBinScene& scene, int seed, Tally* t) {
  const double thr = 0.1 * part.model->diameter_m();
  const OneToOneMatch m = MatchOneToOne(AddMatrix(part, all.X_WO, scene, thr), scene.instances.size(), thr);
  const std::vector<int> old = OldMatches(part, all.X_WO, scene, thr);
  std::vector<uint8_t> old_matched(scene.instances.size(), 0);
  t->all_returned += all.X_WO.size();
  t->all_turned += CountTurnedOver(part, all.X_WO, m, scene, "all", thr);
  ++t->all_looks;
  t->all_cut += all.budget_exhausted;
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
    InstanceOutcome outcome;
    outcome.seed = seed;
    outcome.instance = static_cast<int>(i);
    outcome.visible_fraction = inst.visible_fraction;
    outcome.up = UpAxis(inst.X_WO);
    outcome.found = d >= 0;
    t->outcomes.push_back(std::move(outcome));
    if (d < 0 && std::getenv("EVAL_VERBOSE")) {
      std::printf("  seed %d: missed instance %zu (visible %.2f, %s)\n", seed, i, inst.visible_fraction,
                  flat ? "flat" : "not flat");
    }
  }
  t->all_wall_ms.push_back(1e3 * all.wall_s);
}

absl::Status PreparePart(EvalPart* part) {
  PartModelParams mp;
  mp.symmetry = part->declared;
  mp.find_turn_overs = true;  // for the turn-over check (EVAL_TURN_OVER_CHECK) and the count of turned-over answers
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(part->mesh_O, mp);
  if (!model.ok()) return model.status();
  part->model = std::move(*model);
  absl::StatusOr<PartSymmetries> symmetries = FindPartSymmetries(part->mesh_O);
  if (!symmetries.ok()) return symmetries.status();
  part->metric = std::make_unique<SymmetricPoseMetric>(part->mesh_O, std::move(*symmetries));
  return absl::OkStatus();
}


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
  // By hand, for figures the machine's load does not cut: EVAL_BUDGET_S sets the detector's budget (default:
  // production's, BinDetectionBudgetS).
  if (const char* budget = std::getenv("EVAL_BUDGET_S")) request.options.detection_budget_s = std::atof(budget);
  const char* check = std::getenv("EVAL_TURN_OVER_CHECK");  // off by default, as in production; "1" switches it on
  request.options.check_turn_overs = check != nullptr && std::string(check) == "1";
  PickStageClock clock(std::chrono::system_clock::time_point::max());
  const std::clock_t c0 = std::clock();
  const auto t0 = Clock::now();
  absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
  Look look;
  look.wall_s = SecondsSince(t0);
  look.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  if (!result.ok()) return result.status();
  look.budget_exhausted = result->budget_exhausted;
  for (const PickStageTiming& t : clock.timings()) {
    if (t.stage == "detect.turn_over") look.turn_over_s += t.seconds;
  }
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
  std::printf("  false answers turned over:  top-4 %d, all %d; looks the budget cut: top-4 %d of %d, all %d of %d%s\n",
              t.top_turned, t.all_turned, t.top_cut, t.top_looks, t.all_cut, t.all_looks,
              t.all_cut > 0 ? " (recall is that of a cut search)" : "");
  std::printf("  turn-over check in the top-4 look: wall median %.1f p90 %.1f ms\n", Percentile(t.top_turn_over_ms, 0.5),
              Percentile(t.top_turn_over_ms, 0.9));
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

int EvalPiles(const EvalPart& picked, const EvalPart& scored, const Eigen::Isometry3d& X_OC, int num_scenes,
              int instances, Tally* random, Tally* settled) {
  const int seed_base = std::getenv("EVAL_SEED_BASE") ? std::atoi(std::getenv("EVAL_SEED_BASE")) : 2000;
  int failures = 0;
  for (int s = 0; s < num_scenes; ++s) {
    SyntheticBinParams bp;
    bp.seed = static_cast<uint32_t>(seed_base + s);
    bp.num_instances = instances > 0 ? instances : 10 + (s * 7) % 21;
    // The larger bin also for a part that does not fit the default 400 x 300 mm floor (the longer tools).
    if (instances <= 0 || scored.mesh_O.BoundsDiagonal() >= 0.9 * 0.30) {
      bp.bin_inner_size_m = Eigen::Vector3d(0.60, 0.45, 0.25);
    }
    absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(scored.mesh_O, bp);
    if (!scene.ok()) {
      failures += Report(bp, "", scene.status());
      continue;
    }
    if (random) failures += Report(bp, "PlanPicks: ", EvalScene(picked, scored, X_OC, *scene, bp, random));
    if (!settled) continue;
    if (absl::Status st = SettleScene(scored.mesh_O, bp, &*scene); !st.ok()) {
      failures += Report(bp, "settling: ", st);
      continue;
    }
    failures += Report(bp, "PlanPicks: ", EvalScene(picked, scored, X_OC, *scene, bp, settled));
  }
  return failures;
}

// The workshop-tools CAD meshes (mm), sorted by name; none when the folder is missing.
std::vector<EvalPart> WorkshopTools(int* failures) {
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
      ++*failures;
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

}  // namespace binpick::eval3d
