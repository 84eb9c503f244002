#include "engine/sim/bin_drop.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include "engine/mesh/bin_mesh.h"
#include "engine/mesh/embree_scene.h"
#include "engine/sim/contact_search.h"
#include "engine/sim/drop_orientation.h"

namespace binpick {
namespace {

// One drop attempt into the pile whose top is at pile_top (B): a random orientation, a random x/y keeping the
// rotated bounds inside the walls, a start above the pile, then lowered by the drop distance (downward rays from
// the moving part's samples against the static scene, upward rays from the samples of placed parts under it
// against the moving part). No value when the orientation does not fit between the walls, or the part would stick
// out above the walls or enter a placed part.
absl::StatusOr<std::optional<PlacedPart>> DropCandidate(const TriangleMesh& part_mesh_O,
                                                        const std::vector<Eigen::Vector3d>& samples_O,
                                                        const EmbreeScene& static_scene,
                                                        const std::vector<Obstacle>& obstacles, double pile_top,
                                                        const SyntheticBinParams& p, std::mt19937& rng,
                                                        std::uniform_real_distribution<double>& unit) {
  const Eigen::Vector3d half_inner(0.5 * p.bin_inner_size_m.x(), 0.5 * p.bin_inner_size_m.y(), 0.0);
  const double gap = p.contact_gap_m;
  Eigen::Isometry3d X_BO = Eigen::Isometry3d::Identity();
  X_BO.linear() = p.settle_tilt_max_rad >= 0.0 ? SettledRotation(part_mesh_O, p.settle_tilt_max_rad, rng)
                                               : UniformRandomRotation(rng);
  const Eigen::AlignedBox3d rotated = TransformedBounds(part_mesh_O, X_BO);
  const double x_lo = -half_inner.x() - rotated.min().x() + gap, x_hi = half_inner.x() - rotated.max().x() - gap;
  const double y_lo = -half_inner.y() - rotated.min().y() + gap, y_hi = half_inner.y() - rotated.max().y() - gap;
  if (x_lo > x_hi || y_lo > y_hi) return std::nullopt;  // this orientation does not fit between the walls
  const double x = x_lo + unit(rng) * (x_hi - x_lo);
  const double y = y_lo + unit(rng) * (y_hi - y_lo);
  const double z = pile_top + 2.0 * gap + 1e-3 - rotated.min().z();
  X_BO.translation() = Eigen::Vector3d(x, y, z);
  const Eigen::AlignedBox3d start_bounds = TransformedBounds(part_mesh_O, X_BO);
  absl::StatusOr<double> drop = DropDistance(part_mesh_O, samples_O, X_BO, start_bounds, static_scene, obstacles);
  if (!drop.ok()) return drop.status();
  if (!std::isfinite(*drop)) return std::nullopt;  // cannot happen above the floor; be safe
  X_BO.translation().z() -= std::max(0.0, *drop - gap);
  const Eigen::AlignedBox3d final_bounds = TransformedBounds(part_mesh_O, X_BO);
  if (final_bounds.max().z() > p.bin_inner_size_m.z()) return std::nullopt;  // sticks out above the walls
  if (final_bounds.min().z() < -1e-9) return std::nullopt;                  // below the floor (numerical safety)
  absl::StatusOr<bool> penetrates = Penetrates(part_mesh_O, samples_O, X_BO, final_bounds, static_scene, obstacles);
  if (!penetrates.ok()) return penetrates.status();
  if (*penetrates) return std::nullopt;
  return PlacedPart{X_BO, final_bounds};
}

// Sequential drop in B. Returns the placed parts in drop order.
absl::StatusOr<std::vector<PlacedPart>> DropParts(const TriangleMesh& part_mesh_O, const TriangleMesh& bin_mesh_B,
                                                  const SyntheticBinParams& p) {
  const std::vector<Eigen::Vector3d> samples_O = ContactSamples(part_mesh_O);
  std::mt19937 rng(p.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<PlacedPart> placed;
  for (int instance = 0; instance < p.num_instances; ++instance) {
    // Static scene: bin + every placed part (id = index + 1).
    std::vector<EmbreeSceneMesh> static_meshes = {{&bin_mesh_B, Eigen::Isometry3d::Identity(), kBinGeometryId}};
    std::vector<Obstacle> obstacles;
    for (size_t i = 0; i < placed.size(); ++i) {
      static_meshes.push_back({&part_mesh_O, placed[i].X_BO, static_cast<int32_t>(i + 1)});
      obstacles.push_back({&placed[i], static_cast<int32_t>(i + 1)});
    }
    absl::StatusOr<EmbreeScene> static_scene = EmbreeScene::Build(static_meshes);
    if (!static_scene.ok()) return static_scene.status();
    double pile_top = 0.0;
    for (const auto& part : placed) pile_top = std::max(pile_top, part.bounds_B.max().z());

    // Up to candidates_per_instance valid drops are tried; the one that comes to rest lowest is kept (a greedy
    // stand-in for settling: parts fall into the gaps of the pile instead of stacking up).
    std::optional<PlacedPart> best;
    int valid_candidates = 0;
    for (int attempt = 0; attempt < p.max_attempts_per_instance && valid_candidates < p.candidates_per_instance;
         ++attempt) {
      absl::StatusOr<std::optional<PlacedPart>> candidate =
          DropCandidate(part_mesh_O, samples_O, *static_scene, obstacles, pile_top, p, rng, unit);
      if (!candidate.ok()) return candidate.status();
      if (!candidate->has_value()) continue;
      ++valid_candidates;
      const PlacedPart& part = **candidate;
      if (!best.has_value() || part.X_BO.translation().z() < best->X_BO.translation().z()) best = part;
    }
    if (best.has_value()) placed.push_back(*best);
  }
  return placed;
}

}  // namespace

absl::StatusOr<std::vector<Eigen::Isometry3d>> DropInstances(const TriangleMesh& part_mesh_O,
                                                             const SyntheticBinParams& params) {
  if (absl::Status status = ValidateSyntheticBinParams(part_mesh_O, params); !status.ok()) return status;
  const TriangleMesh bin_mesh_B = MakeBinMesh(params.bin_inner_size_m, params.bin_wall_thickness_m);
  absl::StatusOr<std::vector<PlacedPart>> placed = DropParts(part_mesh_O, bin_mesh_B, params);
  if (!placed.ok()) return placed.status();
  std::vector<Eigen::Isometry3d> X_WO;
  for (const PlacedPart& part : *placed) X_WO.push_back(params.X_WB * part.X_BO);
  return X_WO;
}

}  // namespace binpick
