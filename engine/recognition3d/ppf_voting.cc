#include "engine/recognition3d/ppf_voting.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include "engine/geometry/angles.h"

namespace binpick {
namespace {

constexpr float kTwoPi = 2.0f * kPiF;

// Bins to look up in one feature dimension: the own bin, plus the neighbour the value is within 1/4 bin of.
int BinsOf(float f, int num_bins, bool spread, int out[2]) {
  const int b = std::min(static_cast<int>(f), num_bins - 1);
  int n = 0;
  out[n++] = b;
  if (spread) {
    const float frac = f - b;
    if (frac < 0.25f && b > 0) out[n++] = b - 1;
    if (frac > 0.75f && b + 1 < num_bins) out[n++] = b + 1;
  }
  return n;
}

// Adds the votes of feature cell `key` for a scene pair at rotation angle alpha_s to the accumulator `acc` (rows:
// model points, nb rotation bins of alpha_step): each entry votes `weight` in its angle's bin and half that in the
// nearer neighbouring bin (circular). Returns the number of entries that voted.
int64_t VoteCell(const PartModel& model, int64_t key, float alpha_s, float weight, int nb, float alpha_step,
                 float* acc) {
  int64_t votes = 0;
  const ModelPairEntry* e_end = model.EntriesEnd(key);
  for (const ModelPairEntry* e = model.EntriesBegin(key); e != e_end; ++e) {
    float alpha = alpha_s - e->alpha_m;
    if (alpha < -kPiF) alpha += kTwoPi;
    if (alpha >= kPiF) alpha -= kTwoPi;
    const float fb = (alpha + kPiF) / alpha_step;
    int bin = static_cast<int>(fb);
    if (bin >= nb) bin = nb - 1;
    int other = (fb - bin < 0.5f) ? bin - 1 : bin + 1;  // circular, without a division in this hot loop
    if (other < 0) other = nb - 1;
    if (other >= nb) other = 0;
    float* row = acc + static_cast<size_t>(e->i) * nb;
    row[bin] += weight;
    row[other] += 0.5f * weight;
    ++votes;
  }
  return votes;
}

}  // namespace

PpfVoting::PpfVoting(const PartModel& model, const PointCloud& scene_S, const Eigen::Vector3f& viewpoint_S,
                     const VotingParams& params)
    : model_(model), scene_S_(scene_S), params_(params),
      grid_(&scene_S.points, static_cast<float>(0.5 * model.diameter_m())) {
  const int32_t n = static_cast<int32_t>(scene_S_.size());
  heuristic_.assign(n, 0.0f);
  if (n == 0) return;

  // Nearness along the mean viewing direction: the top of the pile first (seed: interesting points).
  Eigen::Vector3f mean_dir = Eigen::Vector3f::Zero();
  for (const auto& p : scene_S_.points) mean_dir += (p - viewpoint_S).normalized();
  mean_dir.normalize();
  float d_min = std::numeric_limits<float>::max(), d_max = -d_min;
  std::vector<float> depth(n);
  for (int32_t i = 0; i < n; ++i) {
    depth[i] = (scene_S_.points[i] - viewpoint_S).dot(mean_dir);
    d_min = std::min(d_min, depth[i]);
    d_max = std::max(d_max, depth[i]);
  }
  const float d_range = std::max(d_max - d_min, 1e-6f);

  // Saliency: normal variation within two sampling steps.
  const PointGrid local(&scene_S_.points, static_cast<float>(2.0 * model.sampling_step_m()));
  std::vector<int32_t> near;
  for (int32_t i = 0; i < n; ++i) {
    near.clear();
    local.RadiusSearch(scene_S_.points[i], static_cast<float>(2.0 * model.sampling_step_m()), &near);
    float agreement = 0.0f;
    for (const int32_t j : near) agreement += scene_S_.normals[j].dot(scene_S_.normals[i]);
    const float saliency = near.empty() ? 0.0f : std::clamp(1.0f - agreement / near.size(), 0.0f, 1.0f);
    const float nearness = (d_max - depth[i]) / d_range;
    heuristic_[i] = static_cast<float>(params_.nearness_weight * nearness + params_.saliency_weight * saliency);
  }

  // Best first, spaced: greedy in heuristic order, skipping points near an already chosen reference.
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return heuristic_[a] > heuristic_[b]; });
  const float spacing = static_cast<float>(params_.reference_spacing_rel * model.diameter_m());
  std::vector<uint8_t> blocked(n, 0);
  const PointGrid spacing_grid(&scene_S_.points, std::max(spacing, 1e-6f));
  for (const int32_t i : order) {
    if (blocked[i]) continue;
    reference_order_.push_back(i);
    near.clear();
    spacing_grid.RadiusSearch(scene_S_.points[i], spacing, &near);
    for (const int32_t j : near) blocked[j] = 1;
  }
}

int64_t PpfVoting::Vote(int32_t reference, VotingScratch* scratch, std::vector<PoseHypothesis>* out) const {
  const Eigen::Isometry3f X_LS = LocalFrameOf(scene_S_.points[reference], scene_S_.normals[reference]);
  const int64_t votes = Accumulate(reference, X_LS, scratch);
  if (votes > 0) AppendPeaks(reference, X_LS, scratch->accumulator, out);
  return votes;
}

int64_t PpfVoting::Accumulate(int32_t reference, const Eigen::Isometry3f& X_LS, VotingScratch* scratch) const {
  const int num_model = static_cast<int>(model_.points_O().size());
  const int nb = model_.params().rotation_bins;
  const int na = model_.angle_bins();
  const float alpha_step = kTwoPi / nb;
  scratch->accumulator.assign(static_cast<size_t>(num_model) * nb, 0.0f);
  scratch->neighbours.clear();
  const Eigen::Vector3f& s_r = scene_S_.points[reference];
  const Eigen::Vector3f& n_r = scene_S_.normals[reference];
  grid_.RadiusSearch(s_r, static_cast<float>(model_.diameter_m()), &scratch->neighbours);
  float* acc = scratch->accumulator.data();
  int64_t votes = 0;
  const int64_t common_limit = model_.common_cell_min_entries();
  const int common_stride = params_.common_pair_stride;
  int64_t common_seen = 0;
  for (const int32_t j : scratch->neighbours) {
    if (j == reference) continue;
    float f[4];
    if (!model_.PairFeatureBins(s_r, n_r, scene_S_.points[j], scene_S_.normals[j], f)) continue;
    const float alpha_s = PairAngle(X_LS * scene_S_.points[j]);
    int bd[2], b1[2], b2[2], b3[2];
    const int nd = BinsOf(f[0], model_.num_distance_bins(), params_.spread_neighbour_bins, bd);
    const int n1 = BinsOf(f[1], na, params_.spread_neighbour_bins, b1);
    const int n2 = BinsOf(f[2], na, params_.spread_neighbour_bins, b2);
    const int n3 = BinsOf(f[3], na, params_.spread_neighbour_bins, b3);
    for (int id = 0; id < nd; ++id) {
      for (int i1 = 0; i1 < n1; ++i1) {
        for (int i2 = 0; i2 < n2; ++i2) {
          for (int i3 = 0; i3 < n3; ++i3) {
            const int64_t key = model_.FeatureKey(bd[id], b1[i1], b2[i2], b3[i3]);
            if (key < 0) continue;
            if (common_limit > 0 && model_.EntriesEnd(key) - model_.EntriesBegin(key) >= common_limit) {
              // A common (coplanar) cell: every common_stride-th such look-up votes, with that weight.
              if (common_stride > 0 && common_seen++ % common_stride == 0) {
                votes += VoteCell(model_, key, alpha_s, static_cast<float>(common_stride), nb, alpha_step, acc);
              }
              continue;
            }
            votes += VoteCell(model_, key, alpha_s, 1.0f, nb, alpha_step, acc);
          }
        }
      }
    }
  }
  return votes;
}

void PpfVoting::AppendPeaks(int32_t reference, const Eigen::Isometry3f& X_LS, const std::vector<float>& accumulator,
                            std::vector<PoseHypothesis>* out) const {
  // Peaks: the best cell, then further cells reaching secondary_peak_ratio of it (not adjacent to a taken one).
  const int nb = model_.params().rotation_bins;
  const float alpha_step = kTwoPi / nb;
  const float* acc = accumulator.data();
  const size_t cells = accumulator.size();
  float best = 0.0f;
  for (size_t c = 0; c < cells; ++c) best = std::max(best, acc[c]);
  std::vector<std::pair<float, int32_t>> peaks;
  const float threshold = static_cast<float>(params_.secondary_peak_ratio) * best;
  for (size_t c = 0; c < cells; ++c) {
    if (acc[c] >= threshold) peaks.emplace_back(acc[c], static_cast<int32_t>(c));
  }
  std::stable_sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<int32_t> taken;
  const Eigen::Isometry3f X_SL = X_LS.inverse();
  for (const auto& [value, cell] : peaks) {
    if (static_cast<int>(taken.size()) >= params_.peaks_per_reference) break;
    const int i = cell / nb, bin = cell % nb;
    bool adjacent = false;
    for (const int32_t t : taken) {
      const int ti = t / nb, tb = t % nb;
      const int db = std::min((bin - tb + nb) % nb, (tb - bin + nb) % nb);
      if (ti == i && db <= 1) adjacent = true;
    }
    if (adjacent) continue;
    taken.push_back(cell);
    // Sub-bin angle: parabolic fit through the neighbouring cells.
    const float* row = acc + static_cast<size_t>(i) * nb;
    const float l = row[(bin + nb - 1) % nb], c = row[bin], r = row[(bin + 1) % nb];
    const float denom = l - 2.0f * c + r;
    const float offset = std::abs(denom) > 1e-6f ? std::clamp(0.5f * (l - r) / denom, -0.5f, 0.5f) : 0.0f;
    const float alpha = -kPiF + (bin + 0.5f + offset) * alpha_step;
    const Eigen::Isometry3f X_SO =
        X_SL * Eigen::Isometry3f(Eigen::AngleAxisf(alpha, Eigen::Vector3f::UnitX())) * model_.X_LO(i);
    PoseHypothesis h;
    h.X_SO = X_SO.cast<double>();
    h.votes = value;
    h.reference = reference;
    out->push_back(h);
  }
}

}  // namespace binpick
