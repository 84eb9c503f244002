// binpick-eval-isa-poses: how much the 3D pick's answers move between Embree's instruction sets (issue 16). Embree
// picks SSE4.2, AVX2 or AVX-512 at run time (BINPICK_EMBREE_ISA forces one), and the depth images the simulation
// renders, hence every search on them, depend on its hit distances. Run the pick on the same seeded demo bins once
// per instruction set, then compare:
//   BINPICK_EMBREE_ISA=sse4.2 build/bin/binpick-eval-isa-poses 20 > sse42.txt
//   BINPICK_EMBREE_ISA=avx2   build/bin/binpick-eval-isa-poses 20 > avx2.txt
//   BINPICK_EMBREE_ISA=avx512 build/bin/binpick-eval-isa-poses 20 > avx512.txt
//   build/bin/binpick-eval-isa-poses diff sse42.txt avx512.txt
// A run prints, per bin (the demo part, 8-20 parts dropped into the demo bin, seeds 1..N, the demo cell and
// gripper, PlanPicks as binpickd runs it): a hash of the rendered depth image, the status, and every detection's
// X_WO and every grasp's X_WT (full float precision). `diff` pairs the lines and prints the largest translation
// (mm) and rotation (deg) difference of detections and grasps, and the bins whose depth, status or counts differ.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "engine/pick/plan_picks.h"
#include "engine/sim/synthetic_bin.h"
#include "tests/bench/grasp_bench_scene.h"

namespace binpick {
namespace {

uint64_t DepthHash(const cv::Mat& depth) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a over the bytes
  for (int v = 0; v < depth.rows; ++v) {
    const auto* row = depth.ptr<unsigned char>(v);
    for (size_t b = 0; b < depth.cols * depth.elemSize(); ++b) h = (h ^ row[b]) * 1099511628211ull;
  }
  return h;
}

void PrintPose(const char* kind, int seed, int index, const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  std::printf("%s %d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", kind, seed, index, X.translation().x(),
              X.translation().y(), X.translation().z(), q.w(), q.x(), q.y(), q.z());
}

int Run(int bins) {
  const TriangleMesh part_O = bench::DemoPartMesh_O();
  const auto model = PartModel::Build(part_O, PartModelParams());
  if (!model.ok()) return std::fprintf(stderr, "%s\n", model.status().ToString().c_str()), 1;
  const std::unique_ptr<GripperCollisionModel> gripper = bench::DemoGripper_T();
  for (int seed = 1; seed <= bins; ++seed) {
    SyntheticBinParams params;  // the demo bin
    params.seed = static_cast<uint32_t>(seed);
    params.num_instances = 8 + (seed * 7) % 13;
    absl::StatusOr<SyntheticBinScene> scene = MakeSyntheticBinScene(part_O, params);
    if (!scene.ok()) return std::fprintf(stderr, "%s\n", scene.status().ToString().c_str()), 1;
    absl::StatusOr<PointCloud> cloud_S = SyntheticSceneCloud_S(*scene);
    if (!cloud_S.ok()) return std::fprintf(stderr, "%s\n", cloud_S.status().ToString().c_str()), 1;
    PickRequest request;
    request.scene.cloud = &*cloud_S;
    request.part.name = "parts/demo-l-joint";
    request.part.model = model->get();
    request.part.mesh_O = &part_O;
    request.part.grasp_points = bench::DemoGraspPoints();
    request.gripper.model = gripper.get();
    request.gripper.X_GT = bench::DemoX_GT();
    PickCell cell;
    cell.bin.emplace(scene->X_WB, params.bin_inner_size_m, params.bin_wall_thickness_m);
    cell.max_tilt_rad = 60.0 * M_PI / 180.0;
    cell.sensor_to_world = SensorToWorldMapping(scene->X_WS);
    request.cell = cell;
    PickStageClock clock(std::chrono::system_clock::now() + std::chrono::minutes(1));
    absl::StatusOr<PickResult> result = PlanPicks(request, &clock);
    if (!result.ok()) return std::fprintf(stderr, "%s\n", result.status().ToString().c_str()), 1;
    std::printf("bin %d %016llx %s %zu %zu\n", seed, static_cast<unsigned long long>(DepthHash(scene->depth_m)),
                PickStatusName(result->status), result->detections.size(), result->grasps.size());
    for (size_t i = 0; i < result->detections.size(); ++i) PrintPose("det", seed, i, result->detections[i].X_WO);
    for (size_t i = 0; i < result->grasps.size(); ++i) PrintPose("grasp", seed, i, result->grasps[i].X_WT);
    std::fflush(stdout);
  }
  return 0;
}

struct Lines {
  std::map<std::string, std::string> bins;                        // "seed" -> hash status counts
  std::map<std::string, std::vector<double>> poses;               // "det seed i" -> x y z qw qx qy qz
};

Lines Read(const char* path) {
  Lines out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string kind, seed, index;
    s >> kind >> seed;
    if (kind == "bin") {
      std::getline(s, out.bins[seed]);
      continue;
    }
    s >> index;
    std::vector<double> v(7);
    for (double& x : v) s >> x;
    out.poses[absl::StrCat(kind, " ", seed, " ", index)] = v;
  }
  return out;
}

int Diff(const char* a_path, const char* b_path) {
  const Lines a = Read(a_path), b = Read(b_path);
  int bins_differing = 0;
  for (const auto& [seed, line] : a.bins) {
    const auto it = b.bins.find(seed);
    if (it == b.bins.end() || it->second != line) {
      ++bins_differing;
      std::printf("bin %s differs:%s | %s\n", seed.c_str(), line.c_str(), it == b.bins.end() ? "" : it->second.c_str());
    }
  }
  // Each pose is paired with the nearest pose of the same kind and bin in the other run (the order of equal-score
  // answers may differ); farther than 5 mm is a different answer (another part or grasp), not a moved one.
  std::map<std::string, std::pair<double, double>> worst;  // kind -> (mm, deg) over the paired poses
  std::map<std::string, int> different;
  int paired = 0, unpaired = 0;
  for (const auto& [key, p] : a.poses) {
    const std::string kind_seed = key.substr(0, key.rfind(' ') + 1);
    double best_mm = std::numeric_limits<double>::infinity(), best_deg = 0.0;
    for (auto it = b.poses.lower_bound(kind_seed); it != b.poses.end() && it->first.rfind(kind_seed, 0) == 0; ++it) {
      const std::vector<double>& q = it->second;
      const double mm = 1e3 * std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                        (p[2] - q[2]) * (p[2] - q[2]));
      const double dot = std::min(1.0, std::abs(p[3] * q[3] + p[4] * q[4] + p[5] * q[5] + p[6] * q[6]));
      if (mm < best_mm) best_mm = mm, best_deg = 2.0 * std::acos(dot) * 180.0 / M_PI;
    }
    const std::string kind = key.substr(0, key.find(' '));
    if (best_mm > 5.0) {
      ++unpaired;
      ++different[kind];
      continue;
    }
    ++paired;
    auto& w = worst[kind];
    w.first = std::max(w.first, best_mm);
    w.second = std::max(w.second, best_deg);
  }
  for (const auto& [kind, n] : different) std::printf("%s: %d without a pose within 5 mm in the other run\n", kind.c_str(), n);
  std::printf("%zu bins, %d differ in depth, status or counts; %d poses paired, %d unpaired\n", a.bins.size(),
              bins_differing, paired, unpaired);
  for (const auto& [kind, w] : worst) std::printf("%s: max %.6f mm, %.6f deg\n", kind.c_str(), w.first, w.second);
  return 0;
}

}  // namespace
}  // namespace binpick

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "diff") == 0) return binpick::Diff(argv[2], argv[3]);
  return binpick::Run(argc > 1 ? std::atoi(argv[1]) : 20);
}
