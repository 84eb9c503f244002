// binpick-eval-teach: parts taught from scans (issue 21, docs/teach.md) against the same parts taught from their
// CAD, side by side on the strict 3D yardstick of binpick-eval-3d (strict_3d_scoring.h: the same seeded piles,
// PlanPicks for a bin cell, ADD over the CAD's symmetries, one to one), and on the opencv-doc real scans.
//   binpick-eval-teach [N scenes per part, default 20] [instances per scene, default 0 = 10 to 30 in a 600 x 450 bin]
//                      [part: elbow | pipe_elbow | bracket | <workshop tool> | synthetic | real; default: all]
// Synthetic teaching: 4 scans rendered from the CAD with the bin renderer's noise (engine/sim/teach_scan_render.h),
// the part resting on a table seen from 50 deg elevation, turned 120 deg about the vertical between the first three
// scans and turned over for the fourth (EVAL_TEACH_VIEWS=turntable: four turns of 90 deg, never turned over); no
// sensor poses (the scans are aligned by PPF matching + ICP). The teach step sees only the clouds.
// Its frame O is the first scan's sensor frame S1, so X_OC = X_S1C (known from the render) relates it to the CAD
// frame C: used for scoring only. EVAL_TEACH_SCANS=2..4 sets the scan count. The synthetic parts: the elbow, the
// pipe elbow and the first workshop tool (BINPICK_WORKSHOP_TOOLS, EVAL_TEACH_TOOL picks another).
// Real: parasaurolophus_6700.ply (opencv-doc) treated as one scan; the taught model and the model of the file's own
// mesh each look for it in rs1_normals.ply and rs22_proc2.ply (DetectParts, max_instances 1); the two poses are
// compared. Exit code 1 when a teach, a scene or a pick failed.
#include <cstdio>
#include <algorithm>
#include <array>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "engine/cloud/cloud_io.h"
#include "engine/common/file_contents.h"
#include "engine/common/percentile.h"
#include "engine/mesh/mesh_import.h"
#include "engine/recognition3d/part_detector.h"
#include "engine/sim/teach_scan_render.h"
#include "engine/teach/part_teaching.h"
#include "tests/bench/strict_3d_scoring.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

using eval3d::EvalPart;
using eval3d::Tally;

constexpr double kDeg = M_PI / 180.0;
bool g_failed = false;

// n scans: the part turned on the table by 360/n deg about the vertical between scans (a turntable), seen from
// 50 deg elevation; with `flip`, the last of them shows it turned over (180 deg about the table's X axis).
std::vector<TeachScanView> TeachViews(int n, bool flip) {
  std::vector<TeachScanView> views;
  const int turns = flip ? n - 1 : n;
  for (int k = 0; k < n; ++k) {
    TeachScanView v;
    v.R_WO = Eigen::AngleAxisd(k * 360.0 / std::max(1, turns) * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    if (flip && k == n - 1) v.R_WO = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    v.elevation_rad = 50.0 * kDeg;
    v.azimuth_rad = 30.0 * kDeg;
    views.push_back(v);
  }
  return views;
}

// Each scan's placement against the truth: its sensor's position and turn, and the error at the part (its
// bounding-box centre c, as that scan saw it, placed into O by the taught and by the true X_OS).
void PrintTaught(const TaughtPart& t, const SyntheticTeachScans& truth, const Eigen::Isometry3d& X_OC,
                 const Eigen::Vector3d& c_C) {
  for (size_t k = 0; k < t.scans.size(); ++k) {
    const Eigen::Isometry3d X_OS = X_OC * truth.X_WO[k].inverse() * truth.X_WS[k];
    const double mm = (t.scans[k].X_OS.translation() - X_OS.translation()).norm() * 1e3;
    const double deg = Eigen::AngleAxisd(t.scans[k].X_OS.linear().transpose() * X_OS.linear()).angle() / kDeg;
    const Eigen::Vector3d c_S = X_OS.inverse() * X_OC * c_C;
    std::printf("  scan %zu: %lld part points, overlap %.0f %% (co-visible %.0f %% of its points, %.1f %% of those), "
                "free-space violation %.1f %%, sensor pose error %.2f mm %.2f deg, at the part %.2f mm%s\n", k + 1,
                static_cast<long long>(t.scans[k].part_points), 100.0 * t.scans[k].overlap,
                100.0 * t.scans[k].covisible_share, 100.0 * t.scans[k].covisible_overlap,
                100.0 * t.scans[k].free_space_violation, mm, deg,
                1e3 * (t.scans[k].X_OS * c_S - X_OS * c_S).norm(), t.scans[k].support_contact ? " (support contact)" : "");
  }
  std::printf("  merged %zu points, %zu triangles; surface distance median %.3f p95 %.3f mm; seen %.1f %%; "
              "symmetry %s; teach %.2f s\n", t.merged_O.size(), t.mesh_O.triangles.size(), t.fidelity.median_m * 1e3,
              t.fidelity.p95_m * 1e3, 100.0 * t.coverage.seen_share, t.symmetry.description.c_str(), t.seconds);
  const std::array<double, 6>& side = t.coverage.side_seen_share;
  std::printf("  seen by side of O: +X %.0f %%, -X %.0f %%, +Y %.0f %%, -Y %.0f %%, +Z %.0f %%, -Z %.0f %%\n",
              100.0 * side[0], 100.0 * side[1], 100.0 * side[2], 100.0 * side[3], 100.0 * side[4], 100.0 * side[5]);
  for (const std::string& w : t.warnings) std::printf("  warning: %s\n", w.c_str());
}

// The teach run of `cad`: the rendered scans (ground truth kept for scoring only) and what TeachPartFromScans made
// of them; X_OC relates the taught frame O (the first scan's sensor frame) to the CAD frame C.
struct TeachRun {
  SyntheticTeachScans rendered;
  TaughtPart taught;
  Eigen::Isometry3d X_OC = Eigen::Isometry3d::Identity();
};

std::vector<TeachScan> ScansOf(const SyntheticTeachScans& rendered, bool with_true_poses) {
  std::vector<TeachScan> scans;
  for (size_t k = 0; k < rendered.clouds_S.size(); ++k) {
    TeachScan s{rendered.clouds_S[k], std::nullopt, "s" + std::to_string(k + 1)};
    // The sensor in scan 1's world as if the part had stayed as it lay for scan 1: X_W1Sk = X_W1O * X_OWk * X_WkSk.
    if (with_true_poses) s.X_WS = rendered.X_WO[0] * rendered.X_WO[k].inverse() * rendered.X_WS[k];
    scans.push_back(std::move(s));
  }
  return scans;
}

// The teach parameters, with EVAL_TEACH_POISSON_DEPTH, EVAL_TEACH_POINT_WEIGHT, EVAL_TEACH_RESAMPLE_MM,
// EVAL_TEACH_TRIM_MM, EVAL_TEACH_OUTLIER_SIGMA and EVAL_TEACH_ATTACH_GAPS to try others; EVAL_TEACH_NO_CONTACT=1 aligns without the support
// contact, EVAL_TEACH_NO_JOINT=1 without the joint pass; EVAL_TEACH_REFINE_GAIN / _RISE set when a known sensor
// pose gives way to ICP's (1e-9 / 1: as before session 11, whenever the overlap rises).
// EVAL_TEACH_MIN_COVISIBLE / _SHARE set the co-visible overlap a pose without sensor poses needs (0 / 0: any pose
// the free-space check allows).
TeachParams EvalTeachParams() {
  TeachParams params;
  if (const char* v = std::getenv("EVAL_TEACH_POISSON_DEPTH")) params.surface.depth = std::atoi(v);
  if (const char* v = std::getenv("EVAL_TEACH_POINT_WEIGHT")) params.surface.point_weight = std::atof(v);
  if (const char* v = std::getenv("EVAL_TEACH_RESAMPLE_MM")) params.resample_m = 1e-3 * std::atof(v);
  if (const char* v = std::getenv("EVAL_TEACH_TRIM_MM")) params.surface.trim_distance_m = 1e-3 * std::atof(v);
  if (const char* v = std::getenv("EVAL_TEACH_OUTLIER_SIGMA")) params.outlier_stddev = std::atof(v);
  if (const char* v = std::getenv("EVAL_TEACH_ATTACH_GAPS")) params.segmentation.attach_gaps = std::atof(v);
  params.alignment.use_support_contact = std::getenv("EVAL_TEACH_NO_CONTACT") == nullptr;
  params.joint_refinement = std::getenv("EVAL_TEACH_NO_JOINT") == nullptr;
  if (const char* v = std::getenv("EVAL_TEACH_REFINE_GAIN")) params.alignment.min_refine_gain = std::atof(v);
  if (const char* v = std::getenv("EVAL_TEACH_REFINE_RISE")) params.alignment.max_refine_free_space_rise = std::atof(v);
  if (const char* v = std::getenv("EVAL_TEACH_MIN_COVISIBLE")) params.alignment.min_covisible_overlap = std::atof(v);
  if (const char* v = std::getenv("EVAL_TEACH_MIN_COVISIBLE_SHARE")) params.alignment.min_covisible_share = std::atof(v);
  return params;
}

// Teaches `cad` from its rendered scans (the CAD stays hidden from TeachPartFromScans).
absl::StatusOr<TeachRun> TeachFromScans(const EvalPart& cad) {
  const int n = std::getenv("EVAL_TEACH_SCANS") ? std::atoi(std::getenv("EVAL_TEACH_SCANS")) : 4;
  const bool flip = !std::getenv("EVAL_TEACH_VIEWS") || std::string(std::getenv("EVAL_TEACH_VIEWS")) != "turntable";
  absl::StatusOr<SyntheticTeachScans> rendered = RenderTeachScans(cad.mesh_O, TeachViews(n, flip), PinholeCamera{}, {}, 11);
  if (!rendered.ok()) return rendered.status();
  TeachRun run;
  run.rendered = std::move(*rendered);
  // EVAL_TEACH_POSES=1: the scans come with their true sensor poses (a turntable or robot that knows them); O is
  // then scan 1's world frame.
  const bool posed = std::getenv("EVAL_TEACH_POSES") != nullptr;
  absl::StatusOr<TaughtPart> taught = TeachPartFromScans(ScansOf(run.rendered, posed), EvalTeachParams());
  if (!taught.ok()) return taught.status();
  run.taught = std::move(*taught);
  run.X_OC = posed ? run.rendered.X_WO[0] : run.rendered.X_WS[0].inverse() * run.rendered.X_WO[0];
  const Eigen::AlignedBox3d box = cad.mesh_O.Bounds();
  PrintTaught(run.taught, run.rendered, run.X_OC, box.center());
  return run;
}

// How far the model's refine points (its surface as ICP and the acceptance test see it) lie from the CAD surface,
// grouped by the CAD axis their normal points along most (in C): a side the scans saw badly shows here.
void PrintDistanceToCadBySide(const PartModel& model, const Eigen::Isometry3d& X_OC, const TriangleMesh& cad_C) {
  const char* names[6] = {"+X", "-X", "+Y", "-Y", "+Z", "-Z"};
  PointCloud sides[6];
  const Eigen::Isometry3f X_CO = X_OC.inverse().cast<float>();
  for (size_t i = 0; i < model.refine_points_O().size(); ++i) {
    const Eigen::Vector3f n = X_CO.linear() * model.refine_normals_O()[i];
    int axis = 0;
    n.cwiseAbs().maxCoeff(&axis);
    const int side = 2 * axis + (n[axis] < 0.0f ? 1 : 0);
    sides[side].points.push_back(X_CO * model.refine_points_O()[i]);
    sides[side].normals.push_back(n);
  }
  std::printf("  model surface to the CAD by side (refine points, along their normals):");
  for (int k = 0; k < 6; ++k) {
    const absl::StatusOr<SurfaceFidelity> f = MeasureSurfaceFidelity(sides[k], cad_C, 0.01);
    if (f.ok()) std::printf(" %s %lld pts median %.2f p95 %.2f mm;", names[k], static_cast<long long>(f->points),
                            f->median_m * 1e3, f->p95_m * 1e3);
  }
  std::printf("\n");
}

// A model to evaluate: its mesh in its frame O and X_OC to the CAD frame.
struct Variant {
  std::string name;
  TriangleMesh mesh_O;
  Eigen::Isometry3d X_OC = Eigen::Isometry3d::Identity();
};

absl::StatusOr<EvalPart> ModelOf(const std::string& name, TriangleMesh mesh_O) {
  EvalPart part;
  part.name = name;
  part.mesh_O = std::move(mesh_O);
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(part.mesh_O);
  if (!model.ok()) return model.status();
  part.model = std::move(*model);
  return part;
}

// The CAD's own dense surface samples (about the teach resampling step) with exact normals: a perfect scan.
absl::StatusOr<PointCloud> CadSamples(const EvalPart& cad) {
  PartModelParams mp;
  mp.refine_step_rel = 0.0015 / cad.model->diameter_m();
  absl::StatusOr<std::shared_ptr<const PartModel>> dense = PartModel::Build(cad.mesh_O, mp);
  if (!dense.ok()) return dense.status();
  PointCloud cloud;
  cloud.points = (*dense)->refine_points_O();
  cloud.normals = (*dense)->refine_normals_O();
  return cloud;
}

// EVAL_TEACH_ABLATE=1: one ingredient of the taught model at a time, to find what costs recall (docs/teach.md):
// the CAD surface cut to what the scans saw (coverage), Poisson of perfect CAD samples (the reconstruction), the
// scans taught with their true sensor poses (the alignment), the taught surface before trimming.
std::vector<Variant> AblationVariants(const EvalPart& cad, const TeachRun& run) {
  std::vector<Variant> out;
  double share = 0.0;
  const PointCloud merged_C = TransformCloud(run.taught.merged_O, run.X_OC.inverse());
  out.push_back({"CAD cut to the seen part", TrimToSeenSurface(cad.mesh_O, merged_C, 0.004, &share),
                 Eigen::Isometry3d::Identity()});
  std::printf("  CAD cut to the seen part: %.1f %% of its area removed\n", 100.0 * share);
  absl::StatusOr<PointCloud> samples = CadSamples(cad);
  absl::StatusOr<TriangleMesh> poisson =
      samples.ok() ? ReconstructSurface(*samples, SurfaceReconstructionParams{}) : samples.status();
  if (poisson.ok()) out.push_back({"Poisson of CAD samples", std::move(*poisson), Eigen::Isometry3d::Identity()});
  absl::StatusOr<TaughtPart> posed = TeachPartFromScans(ScansOf(run.rendered, true));
  if (posed.ok()) out.push_back({"taught, true sensor poses", posed->mesh_O, run.rendered.X_WO[0]});
  TeachParams untrimmed;
  untrimmed.surface.trim_distance_m = 0.0;
  absl::StatusOr<TaughtPart> closed = TeachPartFromScans(ScansOf(run.rendered, false), untrimmed);
  if (closed.ok()) out.push_back({"taught, not trimmed", closed->mesh_O, run.X_OC});
  for (const absl::Status& s : {poisson.status(), posed.status(), closed.status()}) {
    if (!s.ok()) std::printf("  ablation variant failed: %s\n", std::string(s.message()).c_str());
  }
  return out;
}

void PrintComparison(const EvalPart& cad, const Tally& c, const Tally& t, const char* pile) {
  const auto pct = [](int a, int b) { return b ? 100.0 * a / b : 0.0; };
  std::printf("| %s | %s | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f |\n",
              cad.name.c_str(), pile, pct(c.found, c.visible), pct(t.found, t.visible),
              pct(c.top_correct, c.top_returned), pct(t.top_correct, t.top_returned),
              Percentile(c.rot_deg, 0.5), Percentile(t.rot_deg, 0.5), Percentile(c.trans_mm, 0.5),
              Percentile(t.trans_mm, 0.5), Percentile(c.flat_rot_deg, 0.5), Percentile(t.flat_rot_deg, 0.5),
              Percentile(c.flat_trans_mm, 0.5), Percentile(t.flat_trans_mm, 0.5));
}

std::string TestFigures(const VerificationResult& v) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "inliers %.3f, visible %.2f, p %.1e, boundary %.2f, %s", v.inlier_fraction,
                v.visible_fraction, v.p_value, v.boundary_continuation, v.accepted ? "accepted" : "REJECTED");
  return buf;
}

// The instances one model finds and the other does not (the same seeded scenes, instance by instance): for each
// that the CAD finds and the taught model misses, its visibility, which CAD axis points up and both models'
// acceptance tests at its true pose (a true pose the taught model's test rejects = the surface's visibility
// prediction or its points; accepted = the search did not reach it).
void PrintInstanceDiff(const Tally& cad, const Tally& taught, const char* pile) {
  std::map<std::pair<int, int>, const eval3d::InstanceOutcome*> by_cad;
  for (const eval3d::InstanceOutcome& o : cad.outcomes) by_cad[{o.seed, o.instance}] = &o;
  int lost = 0, gained = 0, lost_rejected = 0;
  std::map<std::string, int> lost_by_up, visible_by_up;
  for (const eval3d::InstanceOutcome& o : taught.outcomes) {
    const auto it = by_cad.find({o.seed, o.instance});
    if (it == by_cad.end()) continue;
    ++visible_by_up[o.up];
    gained += o.found && !it->second->found;
    if (o.found || !it->second->found) continue;
    ++lost, ++lost_by_up[o.up], lost_rejected += !o.at_truth.accepted;
    std::printf("  %s: seed %d instance %d (visible %.2f, CAD %s up) found by CAD only; at its true pose taught: %s;"
                " CAD: %s\n", pile, o.seed, o.instance, o.visible_fraction, o.up.c_str(),
                TestFigures(o.at_truth).c_str(), TestFigures(it->second->at_truth).c_str());
  }
  std::string ups;
  for (const auto& [up, n] : visible_by_up) ups += " " + up + " " + std::to_string(lost_by_up[up]) + "/" + std::to_string(n);
  std::printf("  %s: found by CAD only %d (the taught test rejects the true pose of %d), by taught only %d; lost / "
              "visible by the CAD axis up:%s\n", pile, lost, lost_rejected, gained, ups.c_str());
}

void PrintHeader() {
  std::printf("| part | pile | recall CAD | recall taught | top-4 precision CAD | taught | rot p50 deg CAD / taught |"
              " trans p50 mm CAD / taught | flat rot p50 | flat trans p50 |\n");
}

void EvalPart3d(EvalPart& cad, int num_scenes, int instances) {
  std::printf("\n== %s\n", cad.name.c_str());
  absl::StatusOr<TeachRun> run = TeachFromScans(cad);
  absl::Status s = eval3d::PreparePart(&cad);
  std::vector<Variant> variants;
  if (run.ok()) variants.push_back({"taught", run->taught.mesh_O, run->X_OC});
  if (run.ok() && s.ok() && std::getenv("EVAL_TEACH_ABLATE")) {
    for (Variant& v : AblationVariants(cad, *run)) variants.push_back(std::move(v));
  }
  if (!s.ok() || !run.ok()) {
    std::printf("%s: %s\n", cad.name.c_str(), std::string((s.ok() ? run.status() : s).message()).c_str());
    g_failed = true;
    return;
  }
  Tally cad_random, cad_settled;
  g_failed |= eval3d::EvalPiles(cad, cad, Eigen::Isometry3d::Identity(), num_scenes, instances, &cad_random,
                                &cad_settled) > 0;
  eval3d::PrintTally(cad, "random drop, CAD", cad_random);
  eval3d::PrintTally(cad, "settled, CAD", cad_settled);
  std::vector<std::string> rows;
  for (Variant& v : variants) {
    absl::StatusOr<EvalPart> model = ModelOf(cad.name + " (" + v.name + ")", std::move(v.mesh_O));
    if (!model.ok()) {
      std::printf("%s: %s\n", v.name.c_str(), std::string(model.status().message()).c_str());
      g_failed = true;
      continue;
    }
    std::printf("%s: model diameter %.1f mm (CAD %.1f), %zu refine points (CAD %zu)\n", v.name.c_str(),
                1e3 * model->model->diameter_m(), 1e3 * cad.model->diameter_m(), model->model->refine_points_O().size(),
                cad.model->refine_points_O().size());
    PrintDistanceToCadBySide(*model->model, v.X_OC, cad.mesh_O);
    PrintDistanceToCadBySide(*cad.model, Eigen::Isometry3d::Identity(), cad.mesh_O);
    Tally random, settled;
    g_failed |= eval3d::EvalPiles(*model, cad, v.X_OC, num_scenes, instances, &random, &settled) > 0;
    eval3d::PrintTally(cad, ("random drop, " + v.name).c_str(), random);
    eval3d::PrintTally(cad, ("settled, " + v.name).c_str(), settled);
    std::printf("%s:\n", v.name.c_str());
    PrintHeader();
    PrintComparison(cad, cad_random, random, "random drop");
    PrintComparison(cad, cad_settled, settled, "settled");
    PrintInstanceDiff(cad_random, random, "random drop");
    PrintInstanceDiff(cad_settled, settled, "settled");
  }
}

absl::StatusOr<DetectionResult> FindOnce(const PartModel& model, const PointCloud& scene_S) {
  DetectionParams dp;
  dp.max_instances = 1;
  return DetectParts(model, scene_S, dp);
}

void EvalRealScans() {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/surface_matching/data/";
  absl::StatusOr<std::string> bytes = ReadFileContents(dir + "parasaurolophus_6700.ply");
  if (!bytes.ok()) {
    std::printf("\nopencv-doc scans not installed: skipping the real scans\n");
    return;
  }
  absl::StatusOr<TriangleMesh> mesh = ImportMesh(*bytes, MeshFileFormat::kPly, 1e-3);
  absl::StatusOr<LoadedCloud> as_scan = LoadCloudFile(dir + "parasaurolophus_6700.ply", 1e-3);
  if (!mesh.ok() || !as_scan.ok()) {
    std::printf("real: load failed\n");
    g_failed = true;
    return;
  }
  absl::StatusOr<TaughtPart> taught =
      TeachPartFromScans({{as_scan->cloud, std::nullopt, "parasaurolophus_6700.ply"}}, EvalTeachParams());
  absl::StatusOr<std::shared_ptr<const PartModel>> cad = PartModel::Build(*mesh);
  absl::StatusOr<std::shared_ptr<const PartModel>> model =
      taught.ok() ? PartModel::Build(taught->mesh_O) : absl::StatusOr<std::shared_ptr<const PartModel>>(taught.status());
  if (!cad.ok() || !model.ok()) {
    std::printf("real: teach failed: %s\n", std::string((cad.ok() ? model : cad).status().message()).c_str());
    g_failed = true;
    return;
  }
  std::printf("\n== opencv-doc parasaurolophus taught from its model file as one scan: %zu points -> %zu triangles, "
              "surface distance median %.3f p95 %.3f mm, seen %.1f %%, %.2f s\n", as_scan->cloud.size(),
              taught->mesh_O.triangles.size(), taught->fidelity.median_m * 1e3, taught->fidelity.p95_m * 1e3,
              100.0 * taught->coverage.seen_share, taught->seconds);
  const TaughtScan& ts = taught->scans[0];
  std::printf("  scan: %lld points, %lld prepared, %lld on %d support plane(s), %d cluster(s), part %lld points "
              "(%d cluster(s) of %lld points kept with the largest); merged %zu points\n",
              static_cast<long long>(ts.input_points), static_cast<long long>(ts.prepared_points),
              static_cast<long long>(ts.support_points), ts.support_planes, ts.clusters,
              static_cast<long long>(ts.part_points), ts.attached_clusters, static_cast<long long>(ts.attached_points),
              taught->merged_O.size());
  for (const std::string& w : taught->warnings) std::printf("  warning: %s\n", w.c_str());
  for (const char* file : {"rs1_normals.ply", "rs22_proc2.ply"}) {
    absl::StatusOr<LoadedCloud> scene = LoadCloudFile(dir + file, 1e-3);
    if (!scene.ok()) continue;
    absl::StatusOr<DetectionResult> a = FindOnce(**cad, scene->cloud), b = FindOnce(**model, scene->cloud);
    if (!a.ok() || !b.ok() || a->detections.empty() || b->detections.empty()) {
      std::printf("  %s: mesh model %zu found, taught model %zu found\n", file, a.ok() ? a->detections.size() : 0,
                  b.ok() ? b->detections.size() : 0);
      g_failed = true;
      continue;
    }
    // O of the taught part = the file's frame = the mesh's frame: the poses compare directly.
    const PoseDistance d = SymmetricPoseDistance(a->detections[0].X_SO, b->detections[0].X_SO, PartSymmetry{});
    std::printf("  %s: found by both; taught vs mesh model pose: %.2f mm, %.2f deg; inliers %.3f vs %.3f, "
                "p %.1e vs %.1e\n", file, d.translation_m * 1e3, d.rotation_rad / kDeg, b->detections[0].inlier_fraction,
                a->detections[0].inlier_fraction, b->detections[0].p_value, a->detections[0].p_value);
  }
}

}  // namespace
}  // namespace binpick

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  using namespace binpick;
  const int n = argc > 1 ? std::atoi(argv[1]) : 20;
  const int instances = argc > 2 ? std::atoi(argv[2]) : 0;
  const std::string only = argc > 3 ? argv[3] : "";
  std::vector<EvalPart> parts(2);
  parts[0].name = "elbow", parts[0].mesh_O = testing_parts::Elbow();
  parts[1].name = "pipe_elbow", parts[1].mesh_O = testing_parts::PipeElbow();
  if (only == "bracket") parts.push_back({"bracket", testing_parts::BracketWithHoles(), {}, nullptr, nullptr});
  int failures = 0;
  std::vector<EvalPart> tools = eval3d::WorkshopTools(&failures);
  g_failed |= failures > 0;
  const char* tool = std::getenv("EVAL_TEACH_TOOL");
  bool tool_added = false;
  for (EvalPart& t : tools) {
    const bool wanted = tool ? t.name == tool : (t.name == only || (!tool_added && (only.empty() || only == "synthetic")));
    if (!wanted) continue;
    parts.push_back(std::move(t));
    tool_added = true;
  }
  for (EvalPart& p : parts) {
    if (only.empty() || only == "synthetic" || only == p.name) EvalPart3d(p, n, instances);
  }
  if (only.empty() || only == "real") EvalRealScans();
  return g_failed ? 1 : 0;
}
