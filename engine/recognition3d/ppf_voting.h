#pragma once
// PpfVoting: the seed's "interesting points" + 6D Hough voting over a prepared scene (Drost et al. 2010, with
// neighbouring-bin spreading as in Hinterstoisser et al. 2016). Scene reference points are ranked by a heuristic
// (nearness to the sensor = top of the pile, plus local saliency = normal variation) and handed out best first,
// spaced apart; each reference pairs with every scene point within the part diameter, looks the quantised pair
// feature up in the part model's table (plus the neighbouring cells the feature is close to), and votes in a
// (model point x rotation angle) accumulator. Accumulator peaks become pose hypotheses X_SO.
// Ownership: keeps references to the model and the scene cloud, which must outlive it.
// Thread-safety: immutable after construction; Vote() may run concurrently with one VotingScratch per thread.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/part_model.h"
#include "engine/recognition3d/point_grid.h"

namespace binpick {

struct VotingParams {
  double reference_spacing_rel = 0.08;  // minimum distance between two reference points (of the diameter)
  double nearness_weight = 1.0;         // heuristic: 1 at the point nearest the sensor, 0 at the farthest
  double saliency_weight = 0.3;         // heuristic: 1 - mean normal agreement with the neighbours (edges, curves)
  int peaks_per_reference = 300;        // candidates taken from one accumulator (DetectParts keeps the best few)
  double secondary_peak_ratio = 0.6;    // further peaks must reach this fraction of the best
  bool spread_neighbour_bins = true;    // also look up the adjacent feature cells a feature is within 1/4 bin of
  // The model's common feature cells (PartModel::common_cell_min_entries: coplanar pairs of one flat face) are the
  // largest in the table and cost most of the voting time in piles of flat-faced parts, yet on a plate lying flat
  // (one flat face in view) they are all there is to match: its outline shows only in the distances between
  // coplanar points. So they vote, but only every common_pair_stride-th look-up (with that weight; a flat face's
  // coplanar partners are dense and redundant). 0 = skip them (fastest, misses flat-lying plates). DetectParts
  // uses 0 when no bin planes are given (a floor in the search would match every flat face at full strength).
  int common_pair_stride = 5;
};

// One pose hypothesis from one reference point's accumulator.
struct PoseHypothesis {
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();  // part O in sensor S
  float votes = 0.0f;
  int32_t reference = -1;  // scene point index that voted
};

// Per-thread buffers of Vote().
struct VotingScratch {
  std::vector<float> accumulator;
  std::vector<int32_t> neighbours;
};

class PpfVoting {
 public:
  // scene_S: prepared points (metres, S) with unit normals toward the sensor; viewpoint_S: the sensor origin in S
  // (normally zero). Ranks the reference points at construction.
  PpfVoting(const PartModel& model, const PointCloud& scene_S, const Eigen::Vector3f& viewpoint_S,
            const VotingParams& params = {});

  // Reference points, best first by the heuristic, at least reference_spacing apart.
  const std::vector<int32_t>& reference_order() const { return reference_order_; }
  // Heuristic score of scene point i (higher = expanded earlier).
  float heuristic(int32_t i) const { return heuristic_[i]; }

  // Votes for reference scene point `reference` and appends its peak hypotheses to `out`. Returns the number of
  // votes cast.
  int64_t Vote(int32_t reference, VotingScratch* scratch, std::vector<PoseHypothesis>* out) const;

 private:
  // Fills scratch->accumulator with the votes of `reference` (local frame X_LS) paired with its neighbours within
  // the diameter; returns the number of votes.
  int64_t Accumulate(int32_t reference, const Eigen::Isometry3f& X_LS, VotingScratch* scratch) const;
  // Appends the accumulator's peaks as hypotheses of `reference`.
  void AppendPeaks(int32_t reference, const Eigen::Isometry3f& X_LS, const std::vector<float>& accumulator,
                   std::vector<PoseHypothesis>* out) const;

  const PartModel& model_;
  const PointCloud& scene_S_;
  VotingParams params_;
  PointGrid grid_;  // cell = half the diameter, for the pairing radius search
  std::vector<float> heuristic_;
  std::vector<int32_t> reference_order_;
};

}  // namespace binpick
