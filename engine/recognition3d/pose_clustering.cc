#include "engine/recognition3d/pose_clustering.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "engine/recognition3d/same_instance_pose.h"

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

// Cluster leads hashed by their symmetry-invariant reference point in cells of the clustering radius: a hypothesis
// can only join a lead in its own or a neighbouring cell, so clustering is linear in the hypotheses, not quadratic.
class LeadGrid {
 public:
  explicit LeadGrid(double radius_m) : cell_(std::max(radius_m, 1e-9)) {}

  Eigen::Vector3i CellOf(const Eigen::Vector3d& p) const { return (p / cell_).array().floor().cast<int>(); }

  // Among the leads in the cells around c0 that `same` puts hypothesis X_SO with, the earliest created cluster (the
  // same answer as a scan over all leads in creation order); -1 when none.
  int32_t Find(const Eigen::Vector3i& c0, const Eigen::Isometry3d& X_SO, const std::vector<Accumulating>& clusters,
               const SameInstancePose& same) const {
    int32_t found = -1;
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = leads_by_cell_.find(Key(c0 + Eigen::Vector3i(dx, dy, dz)));
          if (it == leads_by_cell_.end()) continue;
          for (const int32_t ci : it->second) {
            if (found >= 0 && ci >= found) break;  // cell lists are in creation order
            if (same(clusters[ci].X_SO_lead, X_SO)) {
              found = ci;
              break;
            }
          }
        }
      }
    }
    return found;
  }

  void Add(const Eigen::Vector3i& c, int32_t cluster) { leads_by_cell_[Key(c)].push_back(cluster); }

 private:
  static int64_t Key(const Eigen::Vector3i& c) {
    return (static_cast<int64_t>(c.x()) & 0x1FFFFF) | ((static_cast<int64_t>(c.y()) & 0x1FFFFF) << 21) |
           ((static_cast<int64_t>(c.z()) & 0x1FFFFF) << 42);
  }

  double cell_;
  std::unordered_map<int64_t, std::vector<int32_t>> leads_by_cell_;
};

// Adds hypothesis `hyp` to `target`: aligned to the lead through the symmetry element (of `elements`, empty = none)
// that brings it closest, then its anchor position and rotation accumulated with its votes as weight.
void AddMember(const PoseHypothesis& hyp, const std::vector<Eigen::Isometry3d>& elements, const PartSymmetry& symmetry,
               Accumulating* target) {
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

// The cluster's averaged pose and counts (sorts c.references).
PoseCluster Finish(Accumulating& c, const PartSymmetry& symmetry) {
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
  return pc;
}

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
  const SameInstancePose same(model, params);
  LeadGrid leads(same.max_translation_m());
  std::vector<Accumulating> clusters;
  for (const int32_t h : order) {
    const PoseHypothesis& hyp = hypotheses[h];
    const Eigen::Vector3i c0 = leads.CellOf(hyp.X_SO * symmetry.point_O);
    int32_t found = leads.Find(c0, hyp.X_SO, clusters, same);
    if (found < 0) {
      found = static_cast<int32_t>(clusters.size());
      Accumulating fresh;
      fresh.X_SO_lead = hyp.X_SO;
      clusters.push_back(std::move(fresh));
      leads.Add(c0, found);
    }
    AddMember(hyp, elements, symmetry, &clusters[found]);
  }
  std::vector<PoseCluster> out;
  out.reserve(clusters.size());
  for (auto& c : clusters) out.push_back(Finish(c, symmetry));
  std::stable_sort(out.begin(), out.end(), [](const PoseCluster& a, const PoseCluster& b) { return a.votes > b.votes; });
  return out;
}

}  // namespace binpick
