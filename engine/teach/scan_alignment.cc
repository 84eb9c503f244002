#include "engine/teach/scan_alignment.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "absl/strings/str_cat.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/recognition3d/part_model.h"
#include "engine/recognition3d/point_grid.h"
#include "engine/recognition3d/ppf_voting.h"

namespace binpick {
namespace {

// One equilateral triangle per point, centred on it, in its tangent plane, counter-clockwise about its normal
// (so the face normal is the point's normal): a surface PartModel can sample, with no surface where no point is.
TriangleMesh SplatMesh(const PointCloud& cloud, double radius_m) {
  TriangleMesh mesh;
  mesh.vertices.reserve(3 * cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.points[i].cast<double>(), n = cloud.normals[i].cast<double>().normalized();
    const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
    const int32_t base = static_cast<int32_t>(mesh.vertices.size());
    for (int k = 0; k < 3; ++k) {
      const double a = 2.0 * M_PI * k / 3.0;
      mesh.vertices.push_back(p + radius_m * (std::cos(a) * u + std::sin(a) * v));
    }
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  return mesh;
}

// The best-voted hypotheses X_SO (O = the reference's frame) of scan_S against `model`.
std::vector<PoseHypothesis> BestHypotheses(const PartModel& model, const PointCloud& scan_S,
                                           const ScanAlignmentParams& params) {
  VotingParams vp;
  vp.peaks_per_reference = params.peaks_per_reference;
  const PpfVoting voting(model, scan_S, Eigen::Vector3f::Zero(), vp);
  VotingScratch scratch;
  std::vector<PoseHypothesis> hypotheses;
  const size_t references = std::min<size_t>(params.references, voting.reference_order().size());
  for (size_t r = 0; r < references; ++r) voting.Vote(voting.reference_order()[r], &scratch, &hypotheses);
  std::stable_sort(hypotheses.begin(), hypotheses.end(),
                   [](const PoseHypothesis& a, const PoseHypothesis& b) { return a.votes > b.votes; });
  if (static_cast<int>(hypotheses.size()) > params.hypotheses) hypotheses.resize(params.hypotheses);
  return hypotheses;
}

// ICP of the reference model onto the scan from X_SO_init; the scan's pose in O and its overlap.
ScanAlignment RefineOne(const PartModel& model, const PointCloud& reference_O, const PointCloud& scan_S,
                        const PointGrid& grid_S, const Eigen::Isometry3d& X_SO_init,
                        const ScanAlignmentParams& params) {
  const IcpResult icp = RefinePointToPlane(model, X_SO_init, scan_S, grid_S, Eigen::Vector3f::Zero(), params.icp);
  ScanAlignment out;
  out.X_OS = (icp.ok ? icp.X_SO : X_SO_init).inverse();
  out.rms_m = icp.rms_m;
  out.overlap = OverlapShare(reference_O, scan_S, out.X_OS, params.inlier_distance_m);
  return out;
}

// The reference's voting model and a grid over the scan for ICP.
struct AlignmentSetup {
  std::shared_ptr<const PartModel> model;
  PointGrid grid_S;
};

absl::StatusOr<AlignmentSetup> Setup(const PointCloud& reference_O, const PointCloud& scan_S,
                                     const ScanAlignmentParams& params) {
  if (!reference_O.has_normals() || !scan_S.has_normals() || scan_S.empty()) {
    return absl::InvalidArgumentError("scan alignment needs non-empty clouds with normals");
  }
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(SplatMesh(reference_O, params.splat_radius_m));
  if (!model.ok()) return model.status();
  AlignmentSetup setup;
  setup.model = std::move(*model);
  const double max_rel = *std::max_element(params.icp.max_distance_rel.begin(), params.icp.max_distance_rel.end());
  setup.grid_S = PointGrid(&scan_S.points, static_cast<float>(max_rel * setup.model->diameter_m()));
  return setup;
}

}  // namespace

double OverlapShare(const PointCloud& reference_O, const PointCloud& cloud_S, const Eigen::Isometry3d& X_OS,
                    double distance_m) {
  if (cloud_S.empty() || reference_O.empty()) return 0.0;
  const PointGrid grid(&reference_O.points, static_cast<float>(distance_m));
  const Eigen::Isometry3f X = X_OS.cast<float>();
  int64_t near = 0;
  for (const Eigen::Vector3f& p_S : cloud_S.points) near += grid.Nearest(X * p_S, static_cast<float>(distance_m)) >= 0;
  return static_cast<double>(near) / static_cast<double>(cloud_S.size());
}

absl::StatusOr<ScanAlignment> AlignScanByPpf(const PointCloud& reference_O, const PointCloud& scan_S,
                                             const ScanAlignmentParams& params, const std::string& what) {
  absl::StatusOr<AlignmentSetup> setup = Setup(reference_O, scan_S, params);
  if (!setup.ok()) return setup.status();
  const std::vector<PoseHypothesis> hypotheses = BestHypotheses(*setup->model, scan_S, params);
  ScanAlignment best;
  for (const PoseHypothesis& h : hypotheses) {
    const ScanAlignment a = RefineOne(*setup->model, reference_O, scan_S, setup->grid_S, h.X_SO, params);
    if (a.overlap > best.overlap || (a.overlap == best.overlap && a.rms_m < best.rms_m)) best = a;
  }
  best.hypotheses_tried = static_cast<int>(hypotheses.size());
  if (best.overlap < params.min_overlap) {
    return absl::FailedPreconditionError(absl::StrCat(
        what, " does not overlap the scans before it: at best ", std::round(best.overlap * 1000.0) / 10.0,
        " % of its points lie within ", params.inlier_distance_m * 1e3, " mm of them after alignment (", 
        params.min_overlap * 100.0, " % needed, ", best.hypotheses_tried,
        " poses tried). Scan the part so that each scan shares a good part of its surface with the earlier ones, "
        "or give the sensor poses."));
  }
  return best;
}

absl::StatusOr<ScanAlignment> RefineScanAlignment(const PointCloud& reference_O, const PointCloud& scan_S,
                                                  const Eigen::Isometry3d& X_OS_init,
                                                  const ScanAlignmentParams& params) {
  absl::StatusOr<AlignmentSetup> setup = Setup(reference_O, scan_S, params);
  if (!setup.ok()) return setup.status();
  ScanAlignment given;
  given.X_OS = X_OS_init;
  given.overlap = OverlapShare(reference_O, scan_S, X_OS_init, params.inlier_distance_m);
  const ScanAlignment refined =
      RefineOne(*setup->model, reference_O, scan_S, setup->grid_S, X_OS_init.inverse(), params);
  return refined.overlap > given.overlap ? refined : given;
}

}  // namespace binpick
