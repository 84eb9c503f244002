#include "engine/recognition3d/local_competition.h"

#include <algorithm>

namespace binpick {

LocalCompetition::LocalCompetition(const PartModel& model, const SceneRangeImage& range,
                                   const DetectionParams& params)
    : model_(model), range_(range), params_(params),
      prescore_tolerance_m_(static_cast<float>(params.prescore_tolerance_rel * model.diameter_m())),
      fine_tolerance_m_(static_cast<float>(std::max(params.verification.inlier_tolerance_rel * model.diameter_m(),
                                                    params.verification.min_inlier_tolerance_m))) {}

InstanceCandidate LocalCompetition::Run(InstanceCandidate best, const PoseCluster& cluster,
                                        const std::vector<PoseCluster>& clusters, const TriedPoses& tried,
                                        StageClock::time_point deadline, ClusterEvaluation* evaluation,
                                        DetectionResult* result) const {
  if (!(best.verification.inlier_fraction < params_.rival_below_inlier_fraction)) return best;
  const std::vector<std::pair<double, const PoseCluster*>> rivals = Rivals(best, cluster, clusters, tried);
  double best_fit = rivals.empty() ? 0.0 : QuickInlierFraction(model_, best.icp.X_SO, range_, fine_tolerance_m_, 1);
  for (const auto& [q, other] : rivals) {
    if (StageClock::now() >= deadline) break;
    ++result->rivals_tested;
    std::optional<InstanceCandidate> rival = evaluation->Evaluate(*other, result);
    if (!rival) continue;
    const double fit = QuickInlierFraction(model_, rival->icp.X_SO, range_, fine_tolerance_m_, 1);
    if (fit > best_fit) best = std::move(*rival), best_fit = fit;
  }
  return best;
}

std::vector<std::pair<double, const PoseCluster*>> LocalCompetition::Rivals(
    const InstanceCandidate& best, const PoseCluster& cluster, const std::vector<PoseCluster>& clusters,
    const TriedPoses& tried) const {
  const Eigen::Vector3d centre_O = model_.centre_O().cast<double>();
  const Eigen::Vector3d centre_S = best.icp.X_SO * centre_O;
  // Rivals the free space already likes clearly less than the accepted pose are not worth a refinement.
  const double min_q =
      QuickInlierFraction(model_, best.icp.X_SO, range_, prescore_tolerance_m_, 1) - params_.rival_quick_margin;
  std::vector<std::pair<double, const PoseCluster*>> rivals;
  for (const PoseCluster& other : clusters) {
    if (&other == &cluster) continue;
    if ((other.X_SO * centre_O - centre_S).norm() > params_.rival_radius_rel * model_.diameter_m()) continue;
    if (tried.Covers(other)) continue;
    const double q = QuickInlierFraction(model_, other.X_SO, range_, prescore_tolerance_m_, 1);
    if (q >= min_q) rivals.emplace_back(q, &other);
  }
  std::stable_sort(rivals.begin(), rivals.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (rivals.size() > static_cast<size_t>(params_.max_rivals)) rivals.resize(params_.max_rivals);
  return rivals;
}

}  // namespace binpick
