#pragma once
// PartTeaching: a part model taught from 1-4 scans of the real part, for parts without CAD (issue 21). Each scan
// shows the part alone on a flat support; its points are segmented (ScanSegmentation: support planes removed,
// the largest Euclidean cluster), the scans are put into one frame O (ScanAlignment: with sensor poses X_WS given,
// those, refined by ICP; else the PPF match of each scan against the scans before it, refined by ICP), merged,
// cleared of outliers (PCL StatisticalOutlierRemoval), resampled evenly (PCL VoxelGrid), and closed into a surface
// (SurfaceReconstruction: Poisson) whose fidelity to the points is measured; TeachCoverage says which sides were
// never seen and the symmetry the seen surface suggests.
// Frame O: with sensor poses, the first scan's world frame W (O = W); without, the first scan's sensor frame S1.
// Units: metres inside. Stateless free function; thread-safe; deterministic (the same scans give the same part).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/teach/scan_alignment.h"
#include "engine/teach/scan_segmentation.h"
#include "engine/teach/surface_reconstruction.h"
#include "engine/teach/teach_coverage.h"
#include "engine/teach/teach_template_2d.h"

namespace binpick {

// One scan: its points in its sensor frame S (metres; normals optional, toward the sensor), the sensor's pose in
// the world when known, and a name for messages (the file).
struct TeachScan {
  PointCloud cloud_S;
  std::optional<Eigen::Isometry3d> X_WS;
  std::string name;
};

struct TeachParams {
  int max_scans = 4;
  ScanSegmentationParams segmentation;
  ScanAlignmentParams alignment;
  // Without sensor poses, from 3 scans on: each scan refined once more against all the others (RefineAgainstAll).
  bool joint_refinement = true;
  double resample_m = 0.0015;      // voxel edge of the merged cloud
  int outlier_neighbours = 12;     // statistical outlier removal: mean distance to this many neighbours ...
  double outlier_stddev = 5.0;     // ... more than this many standard deviations above the mean = an outlier
                                   // (2.5 before session 12 dropped the sparse points of faces seen at grazing angles:
                                   // the L elbow's +Y side 69 % seen, 94 % kept; its +Y-up rest pose was then missed)
  SurfaceReconstructionParams surface;
  double seen_distance_m = 0.003;  // coverage and symmetry: a surface point this near a scan point was seen
  double min_coverage = 0.8;       // below this share of the surface seen, the reply warns
  TeachTemplate2dParams template_2d;
};

// One scan's figures.
struct TaughtScan {
  std::string name;
  int64_t input_points = 0, prepared_points = 0, support_points = 0, part_points = 0;
  int support_planes = 0, clusters = 0;
  int attached_clusters = 0;  // clusters kept with the largest as pieces of the part (SegmentedScan)
  int64_t attached_points = 0;
  Eigen::Isometry3d X_OS = Eigen::Isometry3d::Identity();  // the scan's sensor in O
  double overlap = 1.0;   // alignment fitness against the scans before it (1 for the first)
  double icp_rms_m = 0.0;
  double free_space_violation = 0.0;  // of the alignment (ScanAlignment::free_space_violation)
  double covisible_overlap = 1.0, covisible_share = 1.0;  // ScanAlignment's (1 for the first scan)
  bool by_sensor_pose = false;
  bool support_contact = false;  // moved onto its support contact (ScanAlignment::support_contact)
};

struct TaughtPart {
  TriangleMesh mesh_O;        // the surface, O, metres, outward triangles: closed, or open where never seen
                              // (surface.trim_distance_m > 0 and trimmed_area_share > 0)
  double trimmed_area_share = 0.0;  // of the closed Poisson surface, removed as never seen
  PointCloud merged_O;        // the merged, resampled scan points with outward normals (O, metres)
  std::string frame_O;        // what O is, in words
  std::vector<TaughtScan> scans;
  int64_t merged_points_before_cleaning = 0, outliers_removed = 0;
  SurfaceFidelity fidelity;   // of merged_O to mesh_O
  TeachCoverage coverage;
  EstimatedSymmetry symmetry;
  // The 2D template (TeachTemplate2d): with sensor poses whose world Z is the first scan's table normal; else
  // unset, and a warning says why.
  std::optional<PartTemplate2d> template_2d;
  std::vector<std::string> warnings;  // honest limits: unseen sides, low coverage, weak alignment
  double seconds = 0.0;
};

// Teaches the part. InvalidArgument for no scans or more than max_scans, sensor poses for some scans only, an empty
// scan, a scan without a part or with two objects; FailedPrecondition when a scan does not overlap the others
// (no pose agrees with them: ScanAlignmentParams::min_covisible_overlap). Each message names the scan.
absl::StatusOr<TaughtPart> TeachPartFromScans(const std::vector<TeachScan>& scans, const TeachParams& params = {});

}  // namespace binpick
