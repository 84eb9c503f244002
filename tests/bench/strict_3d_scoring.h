#pragma once
// The strict 3D yardstick of binpick-eval-3d, shared with binpick-eval-teach: seeded synthetic piles (random drop
// and settled), each run through engine/pick's PlanPicks as binpickd runs it for a bin cell, scored by ADD over the
// part's own symmetries, one to one (engine/sim/pose_metrics.h). A part may be picked with one model ("picked",
// e.g. taught from scans, in its frame O) and scored with another ("scored", the CAD, frame C) when X_OC relates
// the two frames. Bench code (not the engine); not thread-safe (prints as it goes).

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/recognition3d/part_model.h"
#include "engine/recognition3d/pose_verification.h"
#include "engine/sim/pose_metrics.h"
#include "engine/sim/synthetic_bin.h"

namespace binpick::eval3d {

// One part under evaluation: its mesh (metres), the symmetry its model declares, the voting model PlanPicks uses
// and the strict yardstick with the symmetries found from the mesh.
struct EvalPart {
  std::string name;
  TriangleMesh mesh_O;
  PartSymmetry declared;
  std::shared_ptr<const PartModel> model;
  std::unique_ptr<SymmetricPoseMetric> metric;
};

// Builds part->model (with the declared symmetry) and part->metric (symmetries found from the mesh).
absl::Status PreparePart(EvalPart* part);

// The detections of one PlanPicks call (X_WO, W) and its times.
struct Look {
  std::vector<Eigen::Isometry3d> X_WO;
  double wall_s = 0.0, cpu_s = 0.0;
  bool budget_exhausted = false;  // the detector's time budget cut the search
  double turn_over_s = 0.0;       // the detector's turn-over check (stage detect.turn_over)
  int estimated_support_planes = 0;  // EVAL_NO_CELL=1: the planes the pick estimated (floor first, then walls)
};


// PlanPicks for the bin cell of `scene` (its bin, its sensor pose as the calibration), asking for max_detections
// (EVAL_BUDGET_S sets the detector's time budget). EVAL_NO_CELL=1: without a cell, as `binpick pick --part P
// --cloud scan.ply` sends it (the finite points unorganized in S, no bin, the support planes estimated); the
// detections are re-expressed in W through the scene's X_WS, so they are scored alike.
absl::StatusOr<Look> PlanPicksLook(const EvalPart& part, const SyntheticBinScene& scene, const PointCloud& cloud_S,
                                   const SyntheticBinParams& bin, int max_detections);

// The scene settled under gravity and rendered again (instances' poses and visibility updated).
absl::Status SettleScene(const TriangleMesh& mesh_O, const SyntheticBinParams& bin, SyntheticBinScene* scene);

// One visible instance of a scored look (for comparing two models instance by instance): which scene, which
// instance, how much of it the sensor saw, which of the scored part's axes points up, whether it was found, and the
// picked model's acceptance test at the instance's true pose (VerifyPose on the scene's whole cloud: did the test
// or the search lose it).
struct InstanceOutcome {
  int seed = 0, instance = 0;
  double visible_fraction = 0.0;
  std::string up;  // "+X" ... "-Z": the axis of the scored frame nearest to world up
  bool found = false;
  VerificationResult at_truth;
};

// The figures of one part and one kind of pile, strict and old.
struct Tally {
  int scenes = 0, placed = 0, visible = 0, found = 0, found_old = 0, flat_visible = 0, flat_found = 0;
  int top_returned = 0, top_correct = 0, top_correct_old = 0, all_returned = 0, all_correct = 0, all_correct_old = 0;
  // False answers that are an instance turned over (ADD to it turned by one of the part's turn-overs below the
  // threshold), and the looks the time budget cut.
  int top_turned = 0, all_turned = 0, top_looks = 0, top_cut = 0, all_looks = 0, all_cut = 0;
  int looks_by_planes[7] = {};  // looks by the number of support planes estimated (EVAL_NO_CELL=1; 6 = more)
  std::vector<double> rot_deg, trans_mm, flat_rot_deg, flat_trans_mm, adds_rot_deg, top_wall_ms, top_cpu_ms,
      all_wall_ms, top_turn_over_ms;
  std::vector<InstanceOutcome> outcomes;  // the visible instances of the looks asking for every instance
};

// Scores the top-4 look / the look asking for every instance into `t` (detections X_WO in the scored part's frame).
void ScoreTop4(const EvalPart& part, const Look& top, const SyntheticBinScene& scene, Tally* t);
void ScoreAll(const EvalPart& part, const Look& all, const SyntheticBinScene& scene, int seed, Tally* t);

void PrintTally(const EvalPart& part, const char* pile, const Tally& t);

// Runs num_scenes seeded piles of `scored`'s mesh (EVAL_SEED_BASE, default 2000; instances 0 = 10 to 30 in a
// 600 x 450 bin), random drop into *random and settled into *settled (either may be null: not run), picking with
// `picked` and scoring X_WC = X_WO * X_OC against `scored`. Returns the number of scenes or picks that failed.
int EvalPiles(const EvalPart& picked, const EvalPart& scored, const Eigen::Isometry3d& X_OC, int num_scenes,
              int instances, Tally* random, Tally* settled);

// The workshop-tools CAD meshes (mm), sorted by name (BINPICK_WORKSHOP_TOOLS overrides the folder); *failures
// counts the meshes that did not load.
std::vector<EvalPart> WorkshopTools(int* failures);

}  // namespace binpick::eval3d
