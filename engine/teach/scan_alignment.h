#pragma once
// ScanAlignment: the pose of one teach scan's part points in the taught part frame O, against a reference cloud
// (the scans merged so far, in O). Coarse: the reference becomes a PPF voting model (PartModel built from one
// small triangle "splat" per reference point, oriented by its normal), the scan votes with its best reference
// points (PpfVoting, as recognition does), and the best-voted hypotheses are refined by the engine's
// point-to-plane ICP (RefinePointToPlane); of the poses that keep the reference out of the space the scan saw
// through (free-space check), the one whose scan points overlap the reference most wins. With a
// known initial pose (sensor poses given) only the ICP runs. The overlap (share of the scan's points within
// inlier_distance_m of a reference point) is the alignment's fitness: below min_overlap the scans do not overlap
// enough to be merged (FailedPrecondition from AlignScanByPpf). Stateless free functions; thread-safe;
// deterministic.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/icp_refine.h"
#include "engine/teach/scan_segmentation.h"

namespace binpick {

struct ScanAlignmentParams {
  int references = 60;               // scan reference points that vote (best first by PpfVoting's heuristic)
  int peaks_per_reference = 3;       // hypotheses kept per reference
  int hypotheses = 40;               // best-voted hypotheses refined by ICP
  double inlier_distance_m = 0.002;  // a scan point this close to a reference point overlaps it
  double min_overlap = 0.4;          // share of the scan's points that must overlap the reference
  double splat_radius_m = 0.0018;    // circumradius of the reference splats (about the point spacing)
  // Free space: a pose may put at most this share of the reference's sensor-facing points more than
  // free_space_tolerance_m in front of what the scan saw along their ray (cells of depth_cell_m at the scan's
  // median depth).
  double max_free_space_violation = 0.05;
  double free_space_tolerance_m = 0.004;
  double depth_cell_m = 0.003;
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
  int hypotheses_tried = 0;
};

// Coarse-to-fine alignment of scan.part_S (S, normals toward the sensor) onto reference_O (O, normals outward).
// The free-space check works both ways and uses everything the scans saw, the support included: a pose that puts
// the reference where this scan saw through to the table (or below it), or this scan's points where an `earlier`
// scan did, is refused (with the part's points alone that space is unknown, and a turned-over scan was once
// aligned 180 deg off). FailedPrecondition naming `what` when no pose reaches min_overlap (the scans do not
// overlap); InvalidArgument when the reference cannot make a model.
absl::StatusOr<ScanAlignment> AlignScanByPpf(const PointCloud& reference_O, const SegmentedScan& scan,
                                             const std::vector<SeenView>& earlier, const ScanAlignmentParams& params,
                                             const std::string& what);

// ICP only, from X_OS_init (a known sensor pose). The result keeps X_OS_init when ICP does not improve the
// overlap (or when the refined pose breaks the free-space check); its overlap says how well the scans agree.
absl::StatusOr<ScanAlignment> RefineScanAlignment(const PointCloud& reference_O, const SegmentedScan& scan,
                                                  const std::vector<SeenView>& earlier,
                                                  const Eigen::Isometry3d& X_OS_init, const ScanAlignmentParams& params);

// Share of cloud_S's points that lie, at X_OS, within distance_m of a point of reference_O.
double OverlapShare(const PointCloud& reference_O, const PointCloud& cloud_S, const Eigen::Isometry3d& X_OS,
                    double distance_m);

}  // namespace binpick
