#include "engine/recognition3d/pose_clustering.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace binpick {
namespace {

struct Accumulating {
  Eigen::Isometry3d X_SO_lead;
  Eigen::Vector3d translation_sum = Eigen::Vector3d::Zero();
  Eigen::Vector4d quaternion_sum = Eigen::Vector4d::Zero();
  double votes = 0.0;
  int members = 0;
  std::vector<int32_t> references;
};

}  // namespace

std::vector<PoseCluster> ClusterPoses(const std::vector<PoseHypothesis>& hypotheses, const PartModel& model,
                                      const ClusteringParams& params) {
  std::vector<int32_t> order(hypotheses.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return hypotheses[a].votes > hypotheses[b].votes; });
  const PartSymmetry& symmetry = model.symmetry();
  const std::vector<Eigen::Isometry3d> elements =
      symmetry.kind == PartSymmetry::Kind::kDiscrete ? symmetry.Elements() : std::vector<Eigen::Isometry3d>{};
  const double max_t = params.max_translation_rel * model.diameter_m();
  std::vector<Accumulating> clusters;
  // Leads are hashed by their symmetry-invariant reference point in cells of max_t: a hypothesis can only join a
  // lead in its own or a neighbouring cell, so clustering is linear in the hypotheses, not quadratic. Among the
  // leads within reach the earliest created wins (the same answer as a scan over all leads in creation order).
  const double cell = std::max(max_t, 1e-9);
  const auto key_of = [&](const Eigen::Vector3i& c) {
    return (static_cast<int64_t>(c.x()) & 0x1FFFFF) | ((static_cast<int64_t>(c.y()) & 0x1FFFFF) << 21) |
           ((static_cast<int64_t>(c.z()) & 0x1FFFFF) << 42);
  };
  std::unordered_map<int64_t, std::vector<int32_t>> leads_by_cell;
  for (const int32_t h : order) {
    const PoseHypothesis& hyp = hypotheses[h];
    const Eigen::Vector3d ref = hyp.X_SO * symmetry.point_O;
    const Eigen::Vector3i c0 = (ref / cell).array().floor().cast<int>();
    int32_t found = -1;
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = leads_by_cell.find(key_of(c0 + Eigen::Vector3i(dx, dy, dz)));
          if (it == leads_by_cell.end()) continue;
          for (const int32_t ci : it->second) {
            if (found >= 0 && ci >= found) break;  // cell lists are in creation order
            const PoseDistance d = SymmetricPoseDistance(clusters[ci].X_SO_lead, hyp.X_SO, symmetry);
            if (d.translation_m <= max_t && d.rotation_rad <= params.max_rotation_rad) {
              found = ci;
              break;
            }
          }
        }
      }
    }
    if (found < 0) {
      found = static_cast<int32_t>(clusters.size());
      Accumulating fresh;
      fresh.X_SO_lead = hyp.X_SO;
      clusters.push_back(std::move(fresh));
      leads_by_cell[key_of(c0)].push_back(found);
    }
    Accumulating* target = &clusters[found];
    // Align the member to the lead through the symmetry element that brings it closest, then accumulate.
    Eigen::Isometry3d X_SO = hyp.X_SO;
    if (!elements.empty()) {
      double best = 1e9;
      for (const auto& X_OO : elements) {
        const Eigen::Isometry3d candidate = hyp.X_SO * X_OO;
        const Eigen::Matrix3d R = target->X_SO_lead.linear().transpose() * candidate.linear();
        const double angle = std::acos(std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0));
        if (angle < best) best = angle, X_SO = candidate;
      }
    }
    Eigen::Quaterniond q(X_SO.linear());
    const Eigen::Quaterniond q_lead(target->X_SO_lead.linear());
    if (q.dot(q_lead) < 0.0) q.coeffs() *= -1.0;
    const double w = hyp.votes;
    target->translation_sum += w * (X_SO * symmetry.point_O);  // the anchor point, not the origin of O
    target->quaternion_sum += w * q.coeffs();
    target->votes += w;
    target->members += 1;
    target->references.push_back(hyp.reference);
  }

  std::vector<PoseCluster> out;
  out.reserve(clusters.size());
  for (auto& c : clusters) {
    PoseCluster pc;
    pc.votes = c.votes;
    pc.members = c.members;
    std::sort(c.references.begin(), c.references.end());
    pc.distinct_references =
        static_cast<int>(std::unique(c.references.begin(), c.references.end()) - c.references.begin());
    pc.X_SO = c.X_SO_lead;
    if (c.votes > 0.0) {
      // Continuous symmetry: rotations about the axis do not average meaningfully; keep the lead's.
      if (symmetry.kind != PartSymmetry::Kind::kContinuous) {
        Eigen::Quaterniond q;
        q.coeffs() = c.quaternion_sum;
        if (q.norm() > 1e-9) pc.X_SO.linear() = q.normalized().toRotationMatrix();
      }
      pc.X_SO.translation() = c.translation_sum / c.votes - pc.X_SO.linear() * symmetry.point_O;
    }
    out.push_back(pc);
  }
  std::stable_sort(out.begin(), out.end(), [](const PoseCluster& a, const PoseCluster& b) { return a.votes > b.votes; });
  return out;
}

}  // namespace binpick
