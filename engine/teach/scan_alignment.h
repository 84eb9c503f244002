#pragma once
// ScanAlignment: the pose of one teach scan's part points in the taught part frame O, against a reference cloud
// (the scans merged so far, in O). Coarse: the reference becomes a PPF voting model (PartModel built from one
// small triangle "splat" per reference point, oriented by its normal), the scan votes with its best reference
// points (PpfVoting, as recognition does), and the best-voted hypotheses are refined by the engine's
// point-to-plane ICP (RefinePointToPlane); of the poses that keep the reference out of the space the scan saw
// through (free-space check), the one whose scan points overlap the reference most wins. With a
// known initial pose (sensor poses given) only the ICP runs. The overlap (share of the scan's points within
// inlier_distance_m of a reference point) ranks the poses; a pose is accepted where the scan agrees with the
// earlier ones in the region both could see (predicted co-visibility, ScanAlignmentParams::min_covisible_overlap),
// else the scans do not overlap enough to be merged (FailedPrecondition from AlignScanByPpf). Stateless free
// functions; thread-safe; deterministic.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/icp_refine.h"
#include "engine/teach/scan_segmentation.h"

namespace binpick {

struct SupportContactParams {
  double contact_max_m = 0.004;
  double contact_max_deg = 4.0;
  int contact_min_points = 40;
  double contact_min_spread_m = 0.005;  // standard deviation of the contact points in the plane, both directions
  // Whether another scan's nearly coinciding table counts as the contact (the same face down). Off: the tables'
  // RANSAC normals differ by 0.1-0.2 deg, and with two turntable scans of the elbow the table-to-table move cost the
  // taught model its strictly right detection on a table (PartTeaching.TeachesTheElbowFromTwoScans...).
  bool contact_from_tables = false;
};

struct ScanAlignmentParams {
  int references = 60;               // scan reference points that vote (best first by PpfVoting's heuristic)
  int peaks_per_reference = 3;       // hypotheses kept per reference
  int hypotheses = 40;               // best-voted hypotheses refined by ICP
  double inlier_distance_m = 0.002;  // a scan point this close to a reference point overlaps it
  // A pose agrees with the earlier scans when, of the scan's points those scans should have seen too (predicted
  // co-visibility, ScanAlignment::covisible_overlap), at least min_covisible_overlap lie within inlier_distance_m
  // of them, those points being at least min_covisible_share of the scan, and it passes the free-space check. A
  // fixed share of all the scan's points (40 % before session 12) refused true poses of a scan of the part turned
  // over, which shares only its flanks with the upright scans (pipe elbow 22-24 %, L elbow 29-32 %).
  double min_covisible_overlap = 0.9;
  double min_covisible_share = 0.02;
  double splat_radius_m = 0.0018;    // circumradius of the reference splats (about the point spacing)
  // Free space: a pose may put at most this share of the reference's sensor-facing points more than
  // free_space_tolerance_m in front of what the scan saw along their ray (cells of depth_cell_m at the scan's
  // median depth).
  double max_free_space_violation = 0.05;
  double free_space_tolerance_m = 0.004;
  double depth_cell_m = 0.003;
  // With a known sensor pose, ICP's pose replaces it only when its overlap is at least min_refine_gain higher and
  // its free-space violation at most max_refine_free_space_rise higher (RefineScanAlignment).
  double min_refine_gain = 0.02;
  double max_refine_free_space_rise = 0.002;
  // Without sensor poses, the aligned scan is moved onto its support contact (SupportContactCorrection) when that
  // raises its free-space violation by at most max_refine_free_space_rise.
  bool use_support_contact = true;
  SupportContactParams contact;
  IcpParams icp;
};

// An earlier scan (what it saw: SegmentedScan::seen_S and support_S) and where its sensor is in O: a new scan's
// pose may not put its points into space that scan saw through, nor below its table. Not owned (the scan
// outlives the call).
struct SeenView {
  const SegmentedScan* scan = nullptr;
  Eigen::Isometry3d X_OS = Eigen::Isometry3d::Identity();
};

struct ScanAlignment {
  Eigen::Isometry3d X_OS = Eigen::Isometry3d::Identity();  // the scan's sensor S in the part frame O
  double overlap = 0.0;       // share of the scan's points within inlier_distance_m of the reference
  double rms_m = 0.0;         // ICP point-to-plane RMS
  // The larger of: the share of the reference's points facing this scan's sensor that lie in its free space or
  // below its table's plane, and for each earlier view the same share of this scan's points against that view.
  double free_space_violation = 0.0;
  // Predicted co-visibility: of the scan's points that an earlier view should have seen too (facing its sensor
  // within 60 deg, not hidden behind what it saw along their ray), the share within inlier_distance_m of the
  // reference (covisible_overlap), and their share of all the scan's points (covisible_share).
  double covisible_overlap = 0.0;
  double covisible_share = 0.0;
  int hypotheses_tried = 0;
  bool support_contact = false;  // moved onto its support contact (SupportContactCorrection)
};

// Coarse-to-fine alignment of scan.part_S (S, normals toward the sensor) onto reference_O (O, normals outward).
// The free-space check works both ways and uses everything the scans saw, the support included: a pose that puts
// the reference where this scan saw through to the table (or below it), or this scan's points where an `earlier`
// scan did, is refused (with the part's points alone that space is unknown, and a turned-over scan was once
// aligned 180 deg off). FailedPrecondition naming `what` when no pose agrees (the scans do not
// overlap); InvalidArgument when the reference cannot make a model.
absl::StatusOr<ScanAlignment> AlignScanByPpf(const PointCloud& reference_O, const SegmentedScan& scan,
                                             const std::vector<SeenView>& earlier, const ScanAlignmentParams& params,
                                             const std::string& what);

// The joint pass without sensor poses: a scan already aligned (`current`) refined against all the other scans
// (others_O merged, `others` what each saw), then moved onto its support contact; kept when the free space agrees.
// A scan aligned early saw only the scans before it: the later ones (the part turned over) constrain it too.
absl::StatusOr<ScanAlignment> RefineAgainstAll(const PointCloud& others_O, const SegmentedScan& scan,
                                               const std::vector<SeenView>& others, const ScanAlignment& current,
                                               const ScanAlignmentParams& params);

// ICP only, from X_OS_init (a known sensor pose). The result keeps X_OS_init unless ICP raises the overlap by
// min_refine_gain without raising the free-space violation by more than max_refine_free_space_rise (nor past
// max_free_space_violation); its overlap says how well the scans agree.
absl::StatusOr<ScanAlignment> RefineScanAlignment(const PointCloud& reference_O, const SegmentedScan& scan,
                                                  const std::vector<SeenView>& earlier,
                                                  const Eigen::Isometry3d& X_OS_init, const ScanAlignmentParams& params);

// The support contact: in every scan the part rests on its table, so the table's plane is a plane the part touches.
// Scans that share only the part's sides with the others (one turned over) leave ICP free to tilt and lift them
// along those sides (the elbow's turned-over scan: 2.7 mm / 1.9 deg at the part, without poses); the contact fixes
// those three degrees of freedom. Scan k's table plane in O (at X_OS) is moved onto its contact: the table plane of
// another scan that nearly coincides with it (the same face down: within contact_max_deg and contact_max_m), else the
// plane fitted to the other scans' points that face the table squarely (normals against its normal within
// 25 deg) and lie within contact_max_m of it (the face the part rests on, seen by another scan; at least
// contact_min_points; spread too little in one direction: only the height is corrected). Returns the corrected
// X_OS; nullopt when the scan has no table, no contact is seen, or the correction would be larger than
// contact_max_m / contact_max_deg.
std::optional<Eigen::Isometry3d> SupportContactCorrection(const SegmentedScan& scan, const Eigen::Isometry3d& X_OS,
                                                          const std::vector<SeenView>& others,
                                                          const SupportContactParams& params = {});

// plane_S (a plane in S) in O.
Eigen::Hyperplane<double, 3> PlaneInO(const Eigen::Hyperplane<double, 3>& plane_S, const Eigen::Isometry3d& X_OS);

// Share of cloud_S's points that lie, at X_OS, within distance_m of a point of reference_O.
double OverlapShare(const PointCloud& reference_O, const PointCloud& cloud_S, const Eigen::Isometry3d& X_OS,
                    double distance_m);

}  // namespace binpick
