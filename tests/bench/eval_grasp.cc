// Independent safety check of the grasp planner (issue 5): on N seeded synthetic bins (default 500), plan grasps
// from the ground-truth poses, then check every returned grasp with FCL, mesh against mesh: the posed gripper
// (its real mesh, no margin) against every OTHER ground-truth instance and the bin, at the grasp, along the
// approach and along the retreat (where the held part is checked too), at 1 mm steps. Must be 0 collisions.
// Also: how many rejected candidates FCL finds feasible (the cost of the conservative ray test), and the time per
// planning call. FCL is used here only, never in the engine.
//
// Usage: binpick-eval-grasp [num_bins=500] [first_seed=1]
// EVAL_VERBOSE=1 also prints every returned grasp and every rejection of every bin (all digits, no timings), so
// two builds can be diffed grasp by grasp; BINPICK_EVAL_VERBOSE prints the FCL-feasible rejections.
#include <fcl/fcl.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "engine/grasp/grasp_planner.h"
#include "engine/mesh/mesh_import.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/bench/grasp_bench_scene.h"

namespace binpick {
namespace {

using bench::ReadFile;

using FclModel = fcl::BVHModel<fcl::OBBRSSd>;


std::shared_ptr<FclModel> ToFcl(const TriangleMesh& mesh) {
  auto model = std::make_shared<FclModel>();
  std::vector<fcl::Vector3d> vertices(mesh.vertices.begin(), mesh.vertices.end());
  std::vector<fcl::Triangle> triangles;
  for (const auto& t : mesh.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  model->beginModel();
  model->addSubModel(vertices, triangles);
  model->endModel();
  return model;
}

bool Collide(const std::shared_ptr<FclModel>& a, const Eigen::Isometry3d& X_Wa, const std::shared_ptr<FclModel>& b,
             const Eigen::Isometry3d& X_Wb) {
  fcl::CollisionObjectd oa(a, fcl::Transform3d(X_Wa.matrix()));
  fcl::CollisionObjectd ob(b, fcl::Transform3d(X_Wb.matrix()));
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&oa, &ob, request, result);
  return result.isCollision();
}

// A pose with 17 significant digits per entry of its 3 x 4 matrix, row by row.
std::string PoseDigits(const Eigen::Isometry3d& X) {
  std::string out;
  char buffer[32];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buffer, sizeof(buffer), " %.17g", X.matrix()(r, c));
      out += buffer;
    }
  }
  return out;
}

// Every returned grasp and rejection of one bin and the plan's counters (timings left out).
void PrintPlan(int seed, const GraspPlan& plan) {
  const GraspPlanStats& s = plan.stats;
  std::printf("bin %d: %s instances %d/%d candidates %d accepted %d rejected %d filled %lld rays %lld culled %lld "
              "tested %lld\n",
              seed, PickVerdictName(plan.verdict), s.instances_planned, s.instances_given, s.candidates, s.accepted,
              s.rejected, static_cast<long long>(s.filled_points), static_cast<long long>(s.rays_cast),
              static_cast<long long>(s.points_culled), static_cast<long long>(s.points_tested));
  for (const PlannedGrasp& g : plan.grasps) {
    std::printf("  grasp bin %d instance %d point %d variant %d score %.17g tilt %.17g wrist %.17g height %.17g "
                "clearance %.17g X_WT%s\n",
                seed, g.key.instance, g.key.grasp_point, g.key.variant, g.score, g.tilt_rad, g.wrist_yaw_rad,
                g.height_m, g.clearance_m, PoseDigits(g.X_WT).c_str());
  }
  for (const RejectedGrasp& r : plan.rejections) {
    std::printf("  rejected bin %d instance %d point %d variant %d %s (%s) X_WT%s\n", seed, r.key.instance,
                r.key.grasp_point, r.key.variant, GraspRejectionName(r.reason), r.detail.c_str(),
                PoseDigits(r.X_WT).c_str());
  }
}

struct Check {
  bool others_or_bin = false;  // the posed gripper / held part hits another instance or the bin
  bool picked = false;         // the gripper cuts into the picked part itself (at the grasp or on approach)
};

// Exact check of one grasp X_WT of instance `picked` along the planner's paths (at 1 mm steps).
Check CheckGrasp(const Eigen::Isometry3d& X_WT, int picked, const SyntheticBinScene& scene,
                 const std::shared_ptr<FclModel>& gripper_T, const std::shared_ptr<FclModel>& part_O,
                 const std::shared_ptr<FclModel>& bin_W, const RemovalSimulationParams& removal,
                 const Eigen::Vector3d& up_W) {
  RemovalSimulationParams fine = removal;
  fine.step_m = 0.001;
  std::vector<Eigen::Isometry3d> gripper_poses = ApproachPoses(X_WT, fine);
  gripper_poses.push_back(X_WT);
  Check check;
  auto against_others = [&](const std::shared_ptr<FclModel>& body, const Eigen::Isometry3d& X_W) {
    if (Collide(body, X_W, bin_W, Eigen::Isometry3d::Identity())) return true;
    for (size_t j = 0; j < scene.instances.size(); ++j) {
      if (static_cast<int>(j) != picked && Collide(body, X_W, part_O, scene.instances[j].X_WO)) return true;
    }
    return false;
  };
  const Eigen::Isometry3d& X_WO = scene.instances[picked].X_WO;
  for (const Eigen::Isometry3d& X : gripper_poses) {
    if (!check.others_or_bin && against_others(gripper_T, X)) check.others_or_bin = true;
    if (!check.picked && Collide(gripper_T, X, part_O, X_WO)) check.picked = true;
  }
  for (const Eigen::Vector3d& offset_W : RetreatOffsets_W(up_W, fine)) {
    if (check.others_or_bin) break;
    const Eigen::Isometry3d lift = Eigen::Isometry3d(Eigen::Translation3d(offset_W));
    if (against_others(gripper_T, lift * X_WT) || against_others(part_O, lift * X_WO)) check.others_or_bin = true;
  }
  return check;
}

int Run(int num_bins, int first_seed) {
  const std::string root = bench::SourceRoot();
  auto part_mesh = ImportMesh(ReadFile(root + "/data/demo/l_pipe_joint.obj"), MeshFileFormat::kObj, 1e-3);
  auto gripper_mesh = ImportMesh(ReadFile(root + "/data/demo/parallel_gripper.obj"), MeshFileFormat::kObj, 1e-3);
  if (!part_mesh.ok() || !gripper_mesh.ok()) {
    std::fprintf(stderr, "cannot load the demo meshes under %s/data/demo\n", root.c_str());
    return 2;
  }
  std::vector<GraspPointModel> grasp_points = bench::DemoGraspPoints();
  // The L pipe joint maps onto itself under (x, y, z) -> (y, x, 20 mm - z): the synthetic drop leaves parts upside
  // down as often as not, so the eval adds each grasp point's twin on the bottom face, X_OG' = X_OF * X_OG.
  const size_t num_top = grasp_points.size();
  for (size_t g = 0; g < num_top; ++g) {
    GraspPointModel twin = grasp_points[g];
    twin.name += "_bottom";
    // Rotation by pi about the axis (1, 1, 0) / sqrt 2 through (0, 0, 10 mm).
    const Eigen::Isometry3d X_OF = Eigen::Translation3d(0.0, 0.0, 0.010) *
                                   Eigen::AngleAxisd(M_PI, Eigen::Vector3d(1, 1, 0).normalized()) *
                                   Eigen::Translation3d(0.0, 0.0, -0.010);
    twin.X_OG = X_OF * grasp_points[g].X_OG;
    grasp_points.push_back(twin);
  }
  // The demo gripper (M = T): fingers along X_T with a 40 mm gap, TCP between the tips; the contact zone is the gap.
  GripperCollisionModelParams gripper_params;
  gripper_params.contact_zones_B = {
      Eigen::AlignedBox3d(Eigen::Vector3d(-0.0199, -0.016, -0.050), Eigen::Vector3d(0.0199, 0.016, 0.002))};
  auto gripper = GripperCollisionModel::Build(*gripper_mesh, Eigen::Isometry3d::Identity(), gripper_params);
  if (!gripper.ok()) {
    std::fprintf(stderr, "%s\n", std::string(gripper.status().message()).c_str());
    return 2;
  }
  const auto fcl_gripper = ToFcl(*gripper_mesh);
  const auto fcl_part = ToFcl(*part_mesh);

  GraspPlannerParams params;  // defaults: 50 mm approach, 100 mm retreat, 5 mm steps, 3 mm margin
  params.max_tilt_rad = 60.0 * M_PI / 180.0;  // the drop leaves parts at any orientation; a 6-axis arm can tilt
  // The TCP goes 10 mm below the grasp point (+Z_G into the part): the fingers straddle the 20 mm thick arm.
  const Eigen::Isometry3d X_GT = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.010));

  int64_t bins = 0, instances = 0, returned = 0, fcl_collisions = 0, fcl_picked = 0, candidates = 0;
  int64_t rejected_geometric = 0, given_up = 0, rays = 0, points = 0;
  std::vector<int64_t> rejected_by_reason(static_cast<int>(GraspRejection::kNotPlanned) + 1, 0);
  std::vector<int64_t> given_up_by_reason(rejected_by_reason.size(), 0);
  int no_pickable = 0, bin_empty = 0;
  int64_t given_up_slots = 0;  // (instance, grasp point) with an FCL-feasible variant but no returned grasp
  std::vector<double> plan_ms;
  double prepare_s = 0.0, grasp_test_s = 0.0, removal_s = 0.0;
  const bool verbose = std::getenv("BINPICK_EVAL_VERBOSE") != nullptr;
  const char* dump_env = std::getenv("EVAL_VERBOSE");
  const bool dump = dump_env != nullptr && std::string(dump_env) == "1";
  const auto wall_start = std::chrono::steady_clock::now();
  for (int b = 0; b < num_bins; ++b) {
    SyntheticBinParams scene_params;
    scene_params.seed = static_cast<uint32_t>(first_seed + b);
    scene_params.num_instances = 3 + b % 4;
    scene_params.bin_inner_size_m = Eigen::Vector3d(0.24, 0.18, 0.10);
    scene_params.X_WS = DefaultBinSensorPose(scene_params.X_WB, 0.7);
    auto scene = MakeSyntheticBinScene(*part_mesh, scene_params);
    if (!scene.ok()) {
      std::fprintf(stderr, "seed %d: %s\n", first_seed + b, std::string(scene.status().message()).c_str());
      return 2;
    }
    auto cloud_S = SyntheticSceneCloud_S(*scene);
    if (!cloud_S.ok()) return 2;
    const PointCloud cloud_W = TransformCloud(*cloud_S, scene->X_WS);
    GraspPlannerInput input;
    for (const SyntheticInstance& inst : scene->instances) input.instances.push_back({inst.X_WO, 1.0});
    input.part_mesh_O = &*part_mesh;
    input.grasp_points = grasp_points;
    input.X_GT = X_GT;
    input.gripper_T = &*gripper;
    input.cloud_W = &cloud_W;
    input.p_WS = scene->X_WS.translation();
    input.bin_mesh_W = &scene->bin_mesh_W;
    const auto t0 = std::chrono::steady_clock::now();
    auto plan = PlanGrasps(input, params);
    plan_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (!plan.ok()) {
      std::fprintf(stderr, "seed %d: %s\n", first_seed + b, std::string(plan.status().message()).c_str());
      return 2;
    }
    if (dump) PrintPlan(first_seed + b, *plan);
    ++bins;
    prepare_s += plan->stats.prepare_s;
    grasp_test_s += plan->stats.grasp_test_s;
    removal_s += plan->stats.removal_s;
    instances += static_cast<int64_t>(scene->instances.size());
    candidates += plan->stats.candidates;
    rays += plan->stats.rays_cast;
    points += plan->stats.cloud_points;
    no_pickable += plan->verdict == PickVerdict::kNoPickablePart;
    bin_empty += plan->verdict == PickVerdict::kBinEmpty;
    const auto fcl_bin = ToFcl(scene->bin_mesh_W);
    const Eigen::Vector3d up_W = -input.down_W;
    for (const PlannedGrasp& grasp : plan->grasps) {
      ++returned;
      const Check check = CheckGrasp(grasp.X_WT, grasp.key.instance, *scene, fcl_gripper, fcl_part, fcl_bin,
                                     params.removal, up_W);
      if (check.others_or_bin) {
        ++fcl_collisions;
        std::printf("COLLISION seed %d instance %d grasp %d variant %d\n", first_seed + b, grasp.key.instance,
                    grasp.key.grasp_point, grasp.key.variant);
      }
      fcl_picked += check.picked;
    }
    std::set<std::pair<int, int>> returned_slots, feasible_rejected_slots;
    for (const PlannedGrasp& grasp : plan->grasps) returned_slots.emplace(grasp.key.instance, grasp.key.grasp_point);
    for (const RejectedGrasp& rejection : plan->rejections) {
      ++rejected_by_reason[static_cast<int>(rejection.reason)];
      if (rejection.reason != GraspRejection::kCloudCollision && rejection.reason != GraspRejection::kBinCollision &&
          rejection.reason != GraspRejection::kApproachPath && rejection.reason != GraspRejection::kRetreatPath) {
        continue;
      }
      ++rejected_geometric;
      const Check check = CheckGrasp(rejection.X_WT, rejection.key.instance, *scene, fcl_gripper, fcl_part, fcl_bin,
                                     params.removal, up_W);
      if (!check.others_or_bin && !check.picked) {
        ++given_up;
        if (!returned_slots.count({rejection.key.instance, rejection.key.grasp_point})) {
          feasible_rejected_slots.emplace(rejection.key.instance, rejection.key.grasp_point);
        }
        ++given_up_by_reason[static_cast<int>(rejection.reason)];
        if (verbose) {
          std::printf("given up: seed %d instance %d grasp %d variant %d %s: %s\n", first_seed + b,
                      rejection.key.instance, rejection.key.grasp_point, rejection.key.variant,
                      GraspRejectionName(rejection.reason), rejection.detail.c_str());
        }
      }
    }
    given_up_slots += static_cast<int64_t>(feasible_rejected_slots.size());
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  std::sort(plan_ms.begin(), plan_ms.end());
  double sum = 0.0;
  for (double t : plan_ms) sum += t;
  auto pct = [&](double q) { return plan_ms[std::min(plan_ms.size() - 1, static_cast<size_t>(q * plan_ms.size()))]; };
  std::printf("bins %lld (seeds %d..%d), instances %lld, candidates (with symmetric variants) %lld, mean cloud %lld pts\n",
              static_cast<long long>(bins), first_seed, first_seed + num_bins - 1, static_cast<long long>(instances),
              static_cast<long long>(candidates), static_cast<long long>(points / std::max<int64_t>(1, bins)));
  std::printf("returned grasps %lld; FCL collisions with other instances or the bin (grasp, approach, retreat): %lld\n",
              static_cast<long long>(returned), static_cast<long long>(fcl_collisions));
  std::printf("returned grasps whose gripper cuts into the picked part itself: %lld\n",
              static_cast<long long>(fcl_picked));
  std::printf("verdicts: no pickable part %d, bin empty %d\n", no_pickable, bin_empty);
  std::printf("rejections:");
  for (size_t r = 1; r < rejected_by_reason.size(); ++r) {
    std::printf(" %s %lld", GraspRejectionName(static_cast<GraspRejection>(r)),
                static_cast<long long>(rejected_by_reason[r]));
  }
  std::printf("\ncost of safety: %lld of %lld geometric rejections are FCL-feasible (%.1f%%):", static_cast<long long>(given_up),
              static_cast<long long>(rejected_geometric), 100.0 * given_up / std::max<int64_t>(1, rejected_geometric));
  for (size_t r = 1; r < given_up_by_reason.size(); ++r) {
    if (given_up_by_reason[r] > 0) {
      std::printf(" %s %lld", GraspRejectionName(static_cast<GraspRejection>(r)),
                  static_cast<long long>(given_up_by_reason[r]));
    }
  }
  const int64_t feasible_slots = returned + given_up_slots;
  std::printf("\n(instance, grasp point) pairs with an FCL-feasible variant: %lld; returned %lld: the ray test keeps "
              "%.1f%% of the feasible grasps\n",
              static_cast<long long>(feasible_slots), static_cast<long long>(returned),
              100.0 * returned / std::max<int64_t>(1, feasible_slots));
  std::printf("PlanGrasps per call: mean %.2f ms, p50 %.2f, p95 %.2f, max %.2f ms; rays cast per call %lld\n",
              sum / plan_ms.size(), pct(0.5), pct(0.95), plan_ms.back(),
              static_cast<long long>(rays / std::max<int64_t>(1, bins)));
  std::printf("  of which prepare (rays, index, labels, bin) %.2f ms, grasp tests %.2f ms, removal %.2f ms\n",
              1e3 * prepare_s / bins, 1e3 * grasp_test_s / bins, 1e3 * removal_s / bins);
  std::printf("wall %.1f s (scene synthesis and FCL checks included)\n", wall_s);
  return fcl_collisions == 0 ? 0 : 1;
}

}  // namespace
}  // namespace binpick

int main(int argc, char** argv) {
  const int num_bins = argc > 1 ? std::atoi(argv[1]) : 500;
  const int first_seed = argc > 2 ? std::atoi(argv[2]) : 1;
  if (num_bins <= 0) {
    std::fprintf(stderr, "usage: %s [num_bins=500] [first_seed=1]\n", argv[0]);
    return 2;
  }
  return binpick::Run(num_bins, first_seed);
}
