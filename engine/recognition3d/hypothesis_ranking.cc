#include "engine/recognition3d/hypothesis_ranking.h"

#include <algorithm>

namespace binpick {

HypothesisRanking::HypothesisRanking(const PartModel& model, const SceneRangeImage& range,
                                     const DetectionParams& params, const SameInstancePose& same)
    : model_(model), range_(range), same_(same), keep_(params.hypotheses_per_reference),
      distinct_(params.distinct_hypotheses),
      tolerance_m_(static_cast<float>(params.prescore_tolerance_rel * model.diameter_m())),
      // About half of the refine points are in view: every stride-th gives about prescore_points of them.
      stride_(std::max(1, static_cast<int>(model.refine_points_O().size() / (2 * params.prescore_points)))) {}

void HypothesisRanking::KeepBest(size_t begin, std::vector<PoseHypothesis>* pool) {
  std::vector<PoseHypothesis>& h = *pool;
  if (static_cast<int>(h.size() - begin) <= keep_) return;
  // Rank by the free-space check; Vote gave them by votes, which breaks ties.
  prescored_.clear();
  for (size_t k = begin; k < h.size(); ++k) {
    prescored_.emplace_back(QuickInlierFraction(model_, h[k].X_SO, range_, tolerance_m_, stride_), k);
  }
  std::stable_sort(prescored_.begin(), prescored_.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  kept_.clear();
  for (const auto& scored : prescored_) {
    const size_t k = scored.second;  // a named copy: lambdas cannot capture structured bindings before C++20
    if (static_cast<int>(kept_.size()) >= keep_) break;
    const bool repeat = distinct_ &&
                        std::any_of(kept_.begin(), kept_.end(), [&](size_t j) { return same_(h[j].X_SO, h[k].X_SO); });
    if (!repeat) kept_.push_back(k);
  }
  std::sort(kept_.begin(), kept_.end());
  for (size_t k = 0; k < kept_.size(); ++k) h[begin + k] = h[kept_[k]];
  h.resize(begin + kept_.size());
}

}  // namespace binpick
