#pragma once
// Greedy clustering of pose hypotheses X_SO in pose space (Drost et al. 2010, section 3.4): hypotheses are taken in
// order of votes; each joins the first cluster whose leading pose is within a translation and a rotation
// threshold, with distances taken modulo the part's symmetry, so symmetric equivalents of one instance form one
// cluster. A cluster's pose averages its members' positions of the anchor point (PartSymmetry::point_O) and their
// (symmetry-aligned) rotations, vote-weighted.
// Stateless free function; thread-safe; deterministic (ties broken by input order).

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "engine/recognition3d/part_model.h"
#include "engine/recognition3d/ppf_voting.h"

namespace binpick {

struct ClusteringParams {
  double max_translation_rel = 0.1;   // of the part diameter
  double max_rotation_rad = 0.35;     // about 20 degrees
};

struct PoseCluster {
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();  // averaged pose
  double votes = 0.0;                                      // sum of the members' votes
  int members = 0;
  int distinct_references = 0;                             // scene reference points among the members
};

// Clusters `hypotheses` (any order); returns clusters sorted by votes, best first.
std::vector<PoseCluster> ClusterPoses(const std::vector<PoseHypothesis>& hypotheses, const PartModel& model,
                                      const ClusteringParams& params = {});

}  // namespace binpick
