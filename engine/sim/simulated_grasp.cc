#include "engine/sim/simulated_grasp.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "engine/mesh/embree_scene.h"

namespace binpick {
namespace {

// Geometry id of instance i in the ray scene.
int32_t IdOf(int i) { return i + 1; }

// A ray from p_T along d_T (both in T), expressed in W, t in metres.
Ray RayInW(const Eigen::Isometry3d& X_WT, const Eigen::Vector3d& p_T, const Eigen::Vector3d& d_T, double t_far) {
  Ray r;
  r.origin_F = (X_WT * p_T).cast<float>();
  r.direction_F = (X_WT.linear() * d_T).normalized().cast<float>();
  r.t_far = static_cast<float>(t_far);
  return r;
}

// The instance whose solid holds the TCP, else the nearest surface within `tolerance_m` seen along 26 directions.
int IntendedInstance(const EmbreeScene& scene, const std::vector<bool>& present, const Eigen::Isometry3d& X_WT,
                     double tolerance_m) {
  const Eigen::Vector3f p_W = X_WT.translation().cast<float>();
  for (size_t i = 0; i < present.size(); ++i) {
    if (present[i] && scene.IsInside(p_W, IdOf(static_cast<int>(i)))) return static_cast<int>(i);
  }
  int nearest = -1;
  float best = static_cast<float>(tolerance_m);
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        if (dx == 0 && dy == 0 && dz == 0) continue;
        const RayHit hit = scene.CastRay(RayInW(Eigen::Isometry3d(Eigen::Translation3d(X_WT.translation())),
                                                Eigen::Vector3d::Zero(), Eigen::Vector3d(dx, dy, dz), tolerance_m));
        if (hit.hit() && hit.distance <= best) best = hit.distance, nearest = hit.geometry_id - 1;
      }
    }
  }
  return nearest;
}

// The suction rule (see the header): every lip sample and the centre must seal on one part.
SimulatedGraspResult SuctionClose(const EmbreeScene& scene, const Eigen::Isometry3d& X_WT, const SimulatedGripper& g,
                                  int intended) {
  constexpr double kBackOffM = 0.02;  // rays start this far behind the lip plane, along -Z_T
  std::vector<Eigen::Vector3d> lip_T{Eigen::Vector3d(0, 0, g.lip_z_T_m)};
  for (int k = 0; k < g.lip_samples; ++k) {
    const double a = 2.0 * M_PI * k / g.lip_samples;
    lip_T.emplace_back(0.5 * g.cup_diameter_m * std::cos(a), 0.5 * g.cup_diameter_m * std::sin(a), g.lip_z_T_m);
  }
  std::map<int, int> sealed_on;  // instance -> lip points sealed on it
  int over_air = 0, off_plane = 0;
  for (const Eigen::Vector3d& q_T : lip_T) {
    const Ray ray = RayInW(X_WT, q_T - kBackOffM * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ(),
                           kBackOffM + g.seal_tolerance_m);
    const RayHit hit = scene.CastRay(ray);
    if (!hit.hit() || hit.geometry_id < 1) {
      ++over_air;
    } else if (!hit.front_face(ray.direction_F) || std::abs(hit.distance - kBackOffM) > g.seal_tolerance_m) {
      ++off_plane;
    } else {
      ++sealed_on[hit.geometry_id - 1];
    }
  }
  SimulatedGraspResult r;
  r.intended = intended;
  const int n = static_cast<int>(lip_T.size());
  if (sealed_on.size() == 1 && sealed_on.begin()->second == n) {
    const int on = sealed_on.begin()->first;
    r.outcome = on == intended ? GraspOutcome::kHeld : GraspOutcome::kWrongPart;
    (on == intended ? r.held : r.other) = on;
    r.detail = absl::StrCat("the lip seals on instance ", on);
    return r;
  }
  r.outcome = GraspOutcome::kNoSeal;
  r.detail = absl::StrFormat("of %d lip points %d over nothing, %d off the face plane (> %.1f mm) or inside a part",
                             n, over_air, off_plane, 1e3 * g.seal_tolerance_m);
  for (const auto& [i, count] : sealed_on) {
    absl::StrAppendFormat(&r.detail, ", %d on instance %d", count, i);
    if (i != intended) r.other = i;
  }
  return r;
}

// The parallel rule (see the header).
SimulatedGraspResult FingerClose(const EmbreeScene& scene, const Eigen::Isometry3d& X_WT, const SimulatedGripper& g,
                                 int intended) {
  constexpr int kRows = 5, kLevels = 6;
  SimulatedGraspResult r;
  r.intended = intended;
  for (const double side : {1.0, -1.0}) {
    int on_intended = 0;
    for (int a = 0; a < kRows; ++a) {
      for (int b = 0; b < kLevels; ++b) {
        const double y = g.finger_half_width_m * (2.0 * a / (kRows - 1) - 1.0);
        const double z = g.finger_z_min_m + (g.finger_z_max_m - g.finger_z_min_m) * b / (kLevels - 1);
        const Eigen::Vector3d inward_T(-side, 0, 0);
        const RayHit in_finger = scene.CastRay(
            RayInW(X_WT, Eigen::Vector3d(side * (g.half_opening_m + g.finger_thickness_m), y, z), inward_T,
                   g.finger_thickness_m));
        const Ray gap = RayInW(X_WT, Eigen::Vector3d(side * g.half_opening_m, y, z), inward_T, 2 * g.half_opening_m);
        const RayHit hit = scene.CastRay(gap);
        if (in_finger.hit() || (hit.hit() && !hit.front_face(gap.direction_F))) {
          r.outcome = GraspOutcome::kFingerInPart;
          r.other = (in_finger.hit() ? in_finger : hit).geometry_id - 1;
          r.detail = absl::StrFormat("the %s finger lands in instance %d", side > 0 ? "+X" : "-X", r.other);
          return r;
        }
        if (!hit.hit()) continue;
        if (hit.geometry_id - 1 != intended) {
          r.outcome = GraspOutcome::kOtherPartBetween;
          r.other = hit.geometry_id - 1;
          r.detail = absl::StrFormat("instance %d lies between the fingers (%.1f mm from the %s finger)", r.other,
                                     1e3 * hit.distance, side > 0 ? "+X" : "-X");
          return r;
        }
        ++on_intended;
      }
    }
    if (on_intended == 0) {
      r.outcome = GraspOutcome::kNothingBetweenFingers;
      r.detail = absl::StrFormat("the %s finger closes on nothing", side > 0 ? "+X" : "-X");
      return r;
    }
  }
  r.outcome = GraspOutcome::kHeld;
  r.held = intended;
  r.detail = absl::StrCat("both fingers close on instance ", intended);
  return r;
}

absl::Status ValidateGripper(const SimulatedGripper& g) {
  const bool ok = g.cup_diameter_m > 0 && g.seal_tolerance_m >= 0 && g.lip_samples >= 3 && g.half_opening_m > 0 &&
                  g.finger_half_width_m >= 0 && g.finger_z_max_m > g.finger_z_min_m && g.finger_thickness_m > 0 &&
                  g.intended_tolerance_m >= 0 && std::isfinite(g.lip_z_T_m);
  return ok ? absl::OkStatus() : absl::InvalidArgumentError("simulated grasp: bad gripper dimensions");
}

}  // namespace

const char* GraspOutcomeName(GraspOutcome outcome) {
  switch (outcome) {
    case GraspOutcome::kHeld: return "held";
    case GraspOutcome::kOffPart: return "off_part";
    case GraspOutcome::kWrongPart: return "wrong_part";
    case GraspOutcome::kNoSeal: return "no_seal";
    case GraspOutcome::kFingerInPart: return "finger_in_part";
    case GraspOutcome::kNothingBetweenFingers: return "nothing_between_fingers";
    case GraspOutcome::kOtherPartBetween: return "other_part_between";
  }
  return "unknown";
}

absl::StatusOr<SimulatedGraspResult> SimulateGrasp(const TriangleMesh& part_mesh_O,
                                                   const std::vector<Eigen::Isometry3d>& X_WO_instances,
                                                   const std::vector<bool>& present, const Eigen::Isometry3d& X_WT,
                                                   const SimulatedGripper& gripper) {
  if (absl::Status s = ValidateGripper(gripper); !s.ok()) return s;
  if (present.size() != X_WO_instances.size()) {
    return absl::InvalidArgumentError("simulated grasp: one presence flag per instance");
  }
  std::vector<EmbreeSceneMesh> meshes;
  for (size_t i = 0; i < X_WO_instances.size(); ++i) {
    if (present[i]) meshes.push_back({&part_mesh_O, X_WO_instances[i], IdOf(static_cast<int>(i))});
  }
  SimulatedGraspResult off;
  off.detail = "no part holds the TCP or lies within the tolerance of it";
  if (meshes.empty()) return off;
  absl::StatusOr<EmbreeScene> scene = EmbreeScene::Build(meshes);
  if (!scene.ok()) return scene.status();
  const int intended = IntendedInstance(*scene, present, X_WT, gripper.intended_tolerance_m);
  if (intended < 0) return off;
  return gripper.kind == SimulatedGripper::Kind::kVacuum ? SuctionClose(*scene, X_WT, gripper, intended)
                                                         : FingerClose(*scene, X_WT, gripper, intended);
}

}  // namespace binpick
