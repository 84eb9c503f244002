#include "engine/sim/pile_settling.h"

#include <algorithm>
#include <cmath>

#include "engine/common/stopwatch.h"
#include "engine/mesh/bin_mesh.h"
#include "engine/mesh/embree_scene.h"
#include "engine/sim/contact_search.h"
#include "engine/sim/part_support.h"

namespace binpick {
namespace {

// Centre of mass of a closed mesh of uniform density (signed tetrahedra from the origin), in the mesh's frame; the
// bounding box centre when the mesh encloses no volume.
Eigen::Vector3d CentreOfMass(const TriangleMesh& mesh) {
  double volume = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d& b = mesh.vertices[t[1]];
    const Eigen::Vector3d& c = mesh.vertices[t[2]];
    const double v = a.dot(b.cross(c)) / 6.0;
    volume += v;
    moment += v * (a + b + c) / 4.0;
  }
  if (std::abs(volume) < 1e-15) return mesh.Bounds().center();
  return moment / volume;
}

// Lowers *part straight down by its free distance (DropDistance less the gap) when that exceeds min_drop_m; should
// the sampled contact search have missed an edge-edge contact (the penetration check says so), by half of it, a
// quarter, ... True when it moved.
absl::StatusOr<bool> LowerPart(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                               const EmbreeScene& scene, const std::vector<Obstacle>& obstacles, double gap,
                               double min_drop_m, PlacedPart* part, double* max_drop_m) {
  absl::StatusOr<double> drop = DropDistance(part_mesh_O, samples_O, part->X_BO, part->bounds_B, scene, obstacles);
  if (!drop.ok()) return drop.status();
  if (!std::isfinite(*drop) || *drop - gap <= min_drop_m) return false;  // supported (or below the floor)
  for (double fraction = 1.0; fraction >= 1.0 / 16.0; fraction *= 0.5) {
    const double lower = fraction * (*drop - gap);
    if (lower <= min_drop_m) break;
    Eigen::Isometry3d X_BO = part->X_BO;
    X_BO.translation().z() -= lower;
    const Eigen::AlignedBox3d bounds_B = TransformedBounds(part_mesh_O, X_BO);
    if (bounds_B.min().z() < -1e-9) continue;  // below the floor (numerical safety)
    absl::StatusOr<bool> penetrates = Penetrates(part_mesh_O, samples_O, X_BO, bounds_B, scene, obstacles);
    if (!penetrates.ok()) return penetrates.status();
    if (*penetrates) continue;
    *part = {X_BO, bounds_B};
    *max_drop_m = std::max(*max_drop_m, lower);
    return true;
  }
  return false;
}

// One tipping step: when the part's centre of mass, seen from above, lies outside its support polygon, the part
// turns about the horizontal axis through the nearest point of that polygon (perpendicular to the direction to the
// centre of mass), the centre of mass going down, by tip_step_rad (halved until it enters nothing and stays
// inside the walls; below 1/16 of the step it is wedged and stays). True when it turned.
absl::StatusOr<bool> TipPart(const TriangleMesh& part_mesh_O, const std::vector<Eigen::Vector3d>& samples_O,
                             const Eigen::Vector3d& com_O, const EmbreeScene& scene,
                             const std::vector<Obstacle>& obstacles, const SyntheticBinParams& bin,
                             const SettleParams& settle, PlacedPart* part) {
  const double reach = bin.contact_gap_m + settle.contact_reach_m;
  absl::StatusOr<std::vector<Eigen::Vector3d>> support =
      SupportPoints(part_mesh_O, samples_O, part->X_BO, part->bounds_B, scene, obstacles, reach);
  if (!support.ok()) return support.status();
  if (support->empty()) return false;  // touches nothing below (cannot happen after lowering); leave it
  const Eigen::Vector3d com_B = part->X_BO * com_O;
  const SupportTest test = TestSupport(*support, com_B.head<2>(), settle.stability_margin_m);
  if (test.inside) return false;  // stable
  const Eigen::Vector2d d_xy = (com_B.head<2>() - test.nearest).normalized();
  const Eigen::Vector3d axis_B = Eigen::Vector3d::UnitZ().cross(Eigen::Vector3d(d_xy.x(), d_xy.y(), 0.0));
  const Eigen::Vector3d pivot_B(test.nearest.x(), test.nearest.y(), test.pivot_z);
  const Eigen::Vector3d half_inner(0.5 * bin.bin_inner_size_m.x(), 0.5 * bin.bin_inner_size_m.y(), 0.0);
  for (double angle = settle.tip_step_rad; angle >= settle.tip_step_rad / 16.0; angle *= 0.5) {
    // Positive turn about z x d: a point at +d from the pivot goes down. Lifted by the contact gap: near the pivot
    // the turn closes the gap (between samples it could nick what the part rests on); lowering closes it again.
    const Eigen::Isometry3d turn = Eigen::Translation3d(0.0, 0.0, bin.contact_gap_m) * Eigen::Translation3d(pivot_B) *
                                   Eigen::AngleAxisd(angle, axis_B) * Eigen::Translation3d(-pivot_B);
    const Eigen::Isometry3d X_BO = turn * part->X_BO;
    const Eigen::AlignedBox3d bounds_B = TransformedBounds(part_mesh_O, X_BO);
    if (bounds_B.min().z() < -1e-9 || bounds_B.min().x() < -half_inner.x() || bounds_B.max().x() > half_inner.x() ||
        bounds_B.min().y() < -half_inner.y() || bounds_B.max().y() > half_inner.y()) {
      continue;  // into the floor or a wall: a smaller turn
    }
    absl::StatusOr<bool> penetrates = Penetrates(part_mesh_O, samples_O, X_BO, bounds_B, scene, obstacles);
    if (!penetrates.ok()) return penetrates.status();
    if (*penetrates) continue;
    *part = {X_BO, bounds_B};
    return true;
  }
  return false;
}

// Settles part i of `parts` (B) among the others where they are now: lowered, then (settle.tip) turned about the
// edge of its support it overhangs, lowered again, ... until it rests stably, cannot turn further without entering
// something, or max_tip_steps turns were made. Counts turns and the largest lowering into *result. True when it
// moved.
absl::StatusOr<bool> SettlePart(const TriangleMesh& part_mesh_O, const TriangleMesh& bin_mesh_B,
                                const std::vector<Eigen::Vector3d>& samples_O, const Eigen::Vector3d& com_O,
                                const SyntheticBinParams& bin, const SettleParams& settle, size_t i,
                                std::vector<PlacedPart>* parts_in, SettleResult* result) {
  std::vector<PlacedPart>& parts = *parts_in;
  const double gap = bin.contact_gap_m;
  // Obstacles: the bin and every other part where it is now (id = index + 1).
  std::vector<EmbreeSceneMesh> meshes = {{&bin_mesh_B, Eigen::Isometry3d::Identity(), kBinGeometryId}};
  std::vector<Obstacle> obstacles;
  for (size_t j = 0; j < parts.size(); ++j) {
    if (j == i) continue;
    meshes.push_back({&part_mesh_O, parts[j].X_BO, static_cast<int32_t>(j + 1)});
    obstacles.push_back({&parts[j], static_cast<int32_t>(j + 1)});
  }
  absl::StatusOr<EmbreeScene> scene = EmbreeScene::Build(meshes);
  if (!scene.ok()) return scene.status();
  bool moved_now = false;
  for (int step = 0;; ++step) {
    absl::StatusOr<bool> lowered = LowerPart(part_mesh_O, samples_O, *scene, obstacles, gap, settle.min_drop_m,
                                             &parts[i], &result->max_drop_m);
    if (!lowered.ok()) return lowered.status();
    moved_now |= *lowered;
    if (!settle.tip || step >= settle.max_tip_steps) break;
    absl::StatusOr<bool> tipped = TipPart(part_mesh_O, samples_O, com_O, *scene, obstacles, bin, settle,
                                          &parts[i]);
    if (!tipped.ok()) return tipped.status();
    if (!*tipped) break;
    moved_now = true;
    ++result->tip_steps;
  }
  return moved_now;
}

}  // namespace

absl::StatusOr<SettleResult> SettleInstances(const TriangleMesh& part_mesh_O, const SyntheticBinParams& bin,
                                             std::vector<Eigen::Isometry3d>* X_WO_instances,
                                             const SettleParams& settle) {
  if (X_WO_instances == nullptr) return absl::InvalidArgumentError("settle: X_WO_instances is null");
  if (absl::Status status = ValidateSyntheticBinParams(part_mesh_O, bin); !status.ok()) return status;
  if (!(settle.min_drop_m >= 0.0) || settle.max_passes < 1) {
    return absl::InvalidArgumentError("settle: min_drop_m must be >= 0 and max_passes >= 1");
  }
  const StageClock::time_point start = StageClock::now();
  const Eigen::Isometry3d X_BW = bin.X_WB.inverse();
  std::vector<PlacedPart> parts;
  for (const Eigen::Isometry3d& X_WO : *X_WO_instances) {
    if (!X_WO.matrix().allFinite()) return absl::InvalidArgumentError("settle: an instance pose is not finite");
    const Eigen::Isometry3d X_BO = X_BW * X_WO;
    parts.push_back({X_BO, TransformedBounds(part_mesh_O, X_BO)});
  }
  const TriangleMesh bin_mesh_B = MakeBinMesh(bin.bin_inner_size_m, bin.bin_wall_thickness_m);
  const std::vector<Eigen::Vector3d> samples_O = ContactSamples(part_mesh_O);
  const Eigen::Vector3d com_O = CentreOfMass(part_mesh_O);
  SettleResult result;
  std::vector<bool> moved(parts.size(), false);
  for (int pass = 0; pass < settle.max_passes; ++pass) {
    ++result.passes;
    // Bottom-up: a part is lowered after the parts whose lowest point is lower (ties in index order), so what it
    // falls onto has mostly settled already; another pass catches the rest.
    std::vector<size_t> order(parts.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&parts](size_t a, size_t b) {
      return parts[a].bounds_B.min().z() < parts[b].bounds_B.min().z();
    });
    int moved_this_pass = 0;
    for (size_t i : order) {
      absl::StatusOr<bool> moved_now =
          SettlePart(part_mesh_O, bin_mesh_B, samples_O, com_O, bin, settle, i, &parts, &result);
      if (!moved_now.ok()) return moved_now.status();
      if (*moved_now) {
        moved[i] = true;
        ++moved_this_pass;
      }
    }
    if (moved_this_pass == 0) break;
  }
  result.moved = static_cast<int>(std::count(moved.begin(), moved.end(), true));
  for (size_t i = 0; i < parts.size(); ++i) (*X_WO_instances)[i] = bin.X_WB * parts[i].X_BO;
  result.settle_s = SecondsSince(start);
  return result;
}

}  // namespace binpick
