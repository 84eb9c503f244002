#pragma once
// PartDetector: 6-DoF detection of every instance of one rigid part in a range scan, in one call (seed 000,
// section IV). Pipeline: scene preparation (crop, voxel subsampling at the model's step, normals toward the
// sensor) -> range image for free-space reasoning -> best-first search: reference points ("interesting points",
// top of the pile first) are expanded in rounds, each voting (PPF 6D Hough voting) -> hypotheses of all rounds so
// far are clustered in pose space (symmetry-aware) -> the strongest untried clusters are refined by point-to-plane
// ICP and put to the statistical acceptance test -> accepted, non-overlapping instances claim their scene
// surface, whose reference points are then skipped (a later pose overlapping one and scoring clearly higher
// replaces it). The search stops when max_instances are accepted, the
// references are exhausted, or the time budget is spent, so the first parts come fast.
// DetectParts only orchestrates: CheckDetectionInput (detection_input_check.h), PrepareSearchScene
// (search_scene.h), SceneRangeImage (pose_verification.h) and BestFirstSearch (best_first_search.h, which names
// its stages: voting round, hypothesis ranking, clustering, refinement, acceptance, claims, local competition).
// Stateless free functions; thread-safe (the model is shared read-only); deterministic: the same inputs give the
// same poses bit for bit (single-threaded, no unseeded randomness).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/bin_planes.h"  // BinPlanes_S, for bin_planes_S
#include "engine/recognition3d/icp_refine.h"
#include "engine/recognition3d/part_model.h"
#include "engine/recognition3d/pose_clustering.h"
#include "engine/recognition3d/pose_verification.h"
#include "engine/recognition3d/ppf_voting.h"

namespace binpick {

struct DetectionParams {
  // Scene voxel size relative to the part diameter; 0 = the model's own sampling step (recommended).
  double sampling_step_rel = 0.0;
  int max_instances = 4;               // stop once this many instances are accepted
  double significance = 0.01;          // level of the acceptance test (p-value must be below)
  double time_budget_s = 2.0;          // wall-clock budget from the call; the search stops when it is spent
  int max_references = 600;            // reference points expanded at most
  int references_per_round = 12;       // references voted between two verification rounds
  int verifications_per_round = 3;     // clusters refined and tested per round
  int min_cluster_references = 2;      // a cluster must be supported by this many distinct reference points
  // Crop box in S (metres) for the search (e.g. the bin's inside, clear of walls and floor); unset = the whole
  // cloud. Verification always sees the whole cloud (free space outside the box counts too).
  std::optional<Eigen::AlignedBox3d> roi_S;
  // With roi_S set, an instance must lie inside it: poses with a model point farther than this (of the diameter)
  // outside the box are rejected. This is the bin knowledge that separates a part lying on the floor from one
  // "sunk" flush into it, which no test on one view can (a planar face matches the floor perfectly).
  double roi_containment_rel = 0.1;
  // The bin's inner surfaces (floor and walls) as planes in S, normals pointing into the bin (BinPlanes_S); empty =
  // none known. Scene points within bin_plane_clearance_rel (of the diameter) of one, or behind it, are the bin:
  // they are neither references nor pair partners of the search (a floor or wall is larger than any flat face of
  // the part and matches all of them, and voting on it costs most of the time); verification still sees them as
  // free-space evidence.
  std::vector<Eigen::Hyperplane<double, 3>> bin_planes_S;
  double bin_plane_clearance_rel = 0.03;
  // Raw hypotheses kept per reference: of the voting.peaks_per_reference accumulator peaks, the ones the scene's
  // free space agrees with most (QuickInlierFraction at prescore_tolerance_rel of the diameter, on about
  // prescore_points predicted-visible refine points), ties by votes. A flat face gives many near-equal peaks, most
  // of them the part posed with that face on another flat region of it; votes cannot rank them, the view can.
  int hypotheses_per_reference = 5;
  double prescore_tolerance_rel = 0.05;
  int prescore_points = 40;
  // Local competition: when an accepted pose has an inlier fraction below rival_below_inlier_fraction (1 = unless
  // every point is explained), the max_rivals other untried clusters centred within rival_radius_rel (of the
  // diameter) of it that pass the quick free-space check best are refined and tested too, and of those accepted
  // the one explaining the most predicted-visible points at their own pixel wins. A near-twin pose (a plate turned
  // over about its face: the same outline, a hole elsewhere) passes the test, as its 3x3 pixel window forgives a
  // small hole; the true pose explains the hole.
  double rival_below_inlier_fraction = 1.0;
  int max_rivals = 3;
  double rival_radius_rel = 0.4;
  double rival_quick_margin = 0.1;  // rivals need a quick free-space check within this of the accepted pose's
  // Turn-over check (TurnOverCheck): every accepted pose is refined again turned by each of the part's turn-overs
  // (PartModel::turn_overs_O: half and quarter turns about its principal axes that are not symmetries, an L elbow
  // turned over) whose unrefined evidence reaches turn_over_refine_share of the pose's,
  // and of the pose and its turned poses the one with the most evidence at its own pixels (explained minus
  // contradicted predicted-visible points, at the test's inlier tolerance) is kept, when it passes the test. A pose
  // that comes within turn_over_margin of it (a share of the best's explained + contradicted points) cannot be told
  // from it by evidence: when the two show the same surface (at most turn_invisible_share of either's predicted-
  // visible points off the other's: the turn is invisible from this view, a part showing one face), the best is kept
  // with the other as a turn alternative (Detection::turn_alternatives_X_SO); otherwise the pose is refused (no
  // grasp on a part that may lie turned over). The margin was set on seeds 1000-1004 of binpick-eval-3d's L elbow:
  // the look-alikes came within 0.07 of a turned pose, the correct detections led theirs by 0.31 or more. Off by
  // default: on, binpickd finds no L joint in Pick3dE2E's unorganized clouds without a cell (not yet examined);
  // needs a model built with PartModelParams::find_turn_overs for the part's own turn-overs.
  bool check_turn_overs = false;
  double turn_over_margin = 0.15;
  double turn_over_refine_share = 0.5;
  double turn_invisible_share = 0.12;
  // Of the peaks kept per reference, each must be distinct from the ones ranked above it (clustering distance).
  bool distinct_hypotheses = true;
  double max_overlap = 0.3;            // share of an instance's explained pixels already claimed -> duplicate
  // A pose overlapping accepted instances beyond max_overlap replaces every one it shares more than
  // replace_min_share of its explained pixels with, when its score is replace_score_ratio times theirs or more;
  // else it is a duplicate. 0 = never replace (the first accepted keeps its surface).
  double replace_score_ratio = 1.2;
  double replace_min_share = 0.1;
  int64_t max_input_points = 20'000'000;     // larger clouds: ResourceExhausted
  VotingParams voting;
  ClusteringParams clustering;
  IcpParams icp;
  VerificationParams verification;     // its significance is overwritten by `significance`
};

// One accepted instance.
struct Detection {
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();  // pose of the part O in the sensor frame S
  double inlier_fraction = 0.0;    // in-view visible model points explained by the scene
  double visible_fraction = 0.0;   // share of the sensor-facing model surface that is in view (not occluded)
  double p_value = 1.0;            // of the binomial acceptance test
  double score = 0.0;              // inlier_fraction * explained points / model refine points (ranking, best first)
  int explained_points = 0;
  double votes = 0.0;              // Hough votes of the cluster it came from
  double icp_rms_m = 0.0;
  double found_after_s = 0.0;      // wall-clock time from the call to its acceptance
  // Evidence lead over the best refined turn-over of it (TurnOverCheck), as a share of its own evidence points;
  // 1 when the part has no turn-over or none could be refined.
  double turn_over_lead = 1.0;
  // Turned poses (O in S) the view cannot tell from X_SO because at each the part shows the same surface as at X_SO
  // (TurnOverCheck: a part seen on one face, the turn mapping it onto itself); empty when none. A grasp is only as
  // sure as the pose when it is the same at every one of them.
  std::vector<Eigen::Isometry3d> turn_alternatives_X_SO;
};

struct DetectionResult {
  std::vector<Detection> detections;  // sorted by score, best first
  // Counts.
  int64_t input_points = 0, prepared_points = 0, bin_points = 0;  // bin: on its floor or walls, left out
  // Prepared points (the search's: inside the ROI, off the bin's floor and walls) on no accepted instance's
  // surface. With no detection in a bin, many of them mean something lies there that was not recognized (a part
  // showing too little of itself, a foreign object): the bin is not empty.
  int64_t unexplained_points = 0;
  int references_available = 0, references_voted = 0;
  int64_t votes_cast = 0;
  int hypotheses = 0, clusters_tested = 0, rivals_tested = 0, rejected_by_test = 0, rejected_by_overlap = 0, rejected_by_roi = 0;
  int replaced = 0;  // accepted instances a better overlapping pose replaced (not in detections)
  // Turn-over check: turned poses refined and scored, accepted poses swapped for a turned one that explains the
  // scene better, accepted poses refused (a turned pose within turn_over_margin, or a better one that fails the
  // test), and its time.
  int turn_overs_tested = 0, turned_over = 0, rejected_as_turned_over = 0;
  int turn_ambiguous = 0;  // accepted poses kept with turn alternatives (the turn is invisible from this view)
  double turn_over_s = 0.0;
  bool budget_exhausted = false;      // stopped by time_budget_s
  // With budget_exhausted: the stage the budget cut ("detect.range_image", "detect.ranking" when the budget ran out
  // before it, "detect.search" when it ran out during the search's rounds). Empty otherwise.
  std::string budget_exhausted_stage;
  // Wall-clock seconds per stage (voting, clustering, refine and verify summed over the rounds).
  double prepare_s = 0.0, range_image_s = 0.0, ranking_s = 0.0, voting_s = 0.0, clustering_s = 0.0,
         refine_s = 0.0, verify_s = 0.0, total_s = 0.0;
  double first_detection_s = -1.0;    // time to the first accepted instance; -1 when none
};

// Detects instances of `model` in cloud_S (metres, sensor frame S with the sensor at the origin; organized or
// not; normals optional). InvalidArgument for an empty / all-NaN cloud, bad params, or a cloud whose extent
// does not fit the part (wrong units: the message says by how much); ResourceExhausted beyond max_input_points.
absl::StatusOr<DetectionResult> DetectParts(const PartModel& model, const PointCloud& cloud_S,
                                            const DetectionParams& params = {});

// Convenience for one-off calls: builds the model from mesh_O (metres, O) and detects. Servers cache the model.
absl::StatusOr<DetectionResult> DetectParts(const TriangleMesh& mesh_O, const PartModelParams& model_params,
                                            const PointCloud& cloud_S, const DetectionParams& params = {});

}  // namespace binpick
