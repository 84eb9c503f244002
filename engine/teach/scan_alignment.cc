#include "engine/teach/scan_alignment.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include <Eigen/Eigenvalues>

#include "absl/strings/str_cat.h"
#include "engine/common/percentile.h"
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

// What a scan saw per direction cell (x/z, y/z) of its sensor: the nearest depth along each ray (the part, the
// table or anything else), and the plane of the table the part rested on (solid: nothing of the part lies below it).
class DirectionDepthMap {
 public:
  DirectionDepthMap(const SegmentedScan& scan, double cell_m) : support_plane_S_(scan.support_plane_S) {
    const PointCloud& seen = scan.seen_S.empty() ? scan.part_S : scan.seen_S;
    std::vector<double> z;
    for (const Eigen::Vector3f& p : seen.points) z.push_back(p.z());
    cell_ = cell_m / std::max(1e-3, Percentile(z, 0.5));
    for (const PointCloud* cloud : {&seen, &scan.support_S}) {
      for (const Eigen::Vector3f& p : cloud->points) {
        if (!(p.z() > 0.0f)) continue;
        auto [it, added] = nearest_z_.emplace(Key(p), p.z());
        if (!added) it->second = std::min(it->second, p.z());
      }
    }
  }
  // The nearest depth seen along q_S's ray; infinity where the scan has no point.
  float NearestZ(const Eigen::Vector3f& q_S) const {
    const auto it = nearest_z_.find(Key(q_S));
    return it == nearest_z_.end() ? std::numeric_limits<float>::infinity() : it->second;
  }
  // Whether q_S lies more than tolerance_m below the table's plane.
  bool BelowSupport(const Eigen::Vector3f& q_S, double tolerance_m) const {
    return support_plane_S_ && support_plane_S_->signedDistance(q_S.cast<double>()) < -tolerance_m;
  }

 private:
  int64_t Key(const Eigen::Vector3f& p) const {
    const int64_t u = static_cast<int64_t>(std::floor(p.x() / p.z() / cell_)) + (1 << 20);
    const int64_t v = static_cast<int64_t>(std::floor(p.y() / p.z() / cell_)) + (1 << 20);
    return (u << 21) | v;
  }
  std::optional<Eigen::Hyperplane<double, 3>> support_plane_S_;
  double cell_ = 1.0;
  std::unordered_map<int64_t, float> nearest_z_;
};

// Share of cloud_O's points facing the sensor squarely that, at X_OS, would float in front of what the scan saw along their
// ray (by more than tolerance_m: free space the scan saw through) or lie below its table. A wrong pose that slides
// flat faces onto each other overlaps well but puts the rest of the part into that space.
double FreeSpaceViolation(const PointCloud& cloud_O, const DirectionDepthMap& depth, const Eigen::Isometry3d& X_OS,
                          double tolerance_m) {
  const Eigen::Isometry3f X_SO = X_OS.inverse().cast<float>();
  int64_t considered = 0, violations = 0;
  for (size_t i = 0; i < cloud_O.size(); ++i) {
    const Eigen::Vector3f q = X_SO * cloud_O.points[i], n = X_SO.linear() * cloud_O.normals[i];
    // Only points the sensor faces squarely (within 60 deg): scans lose points at grazing angles (a round tube's
    // flanks), where the ray then reaches the table behind.
    if (!(q.z() > 0.0f) || n.dot(-q.normalized()) < 0.5f) continue;
    const float seen_z = depth.NearestZ(q);
    if (!std::isfinite(seen_z)) continue;
    ++considered;
    violations += q.z() < seen_z - tolerance_m || depth.BelowSupport(q, tolerance_m) ? 1 : 0;
  }
  return considered == 0 ? 0.0 : static_cast<double>(violations) / static_cast<double>(considered);
}

// Marks in `covisible` the points of cloud_O that `view` (its sensor at X_OV) should have seen as well (predicted
// co-visibility: in front of its sensor, facing it within 60 deg, not hidden behind what it saw along their ray by
// more than tolerance_m).
void MarkCovisible(const PointCloud& cloud_O, const DirectionDepthMap& view, const Eigen::Isometry3d& X_OV,
                   double tolerance_m, std::vector<char>* covisible) {
  const Eigen::Isometry3f X_VO = X_OV.inverse().cast<float>();
  for (size_t i = 0; i < cloud_O.size(); ++i) {
    if ((*covisible)[i]) continue;
    const Eigen::Vector3f q = X_VO * cloud_O.points[i], n = X_VO.linear() * cloud_O.normals[i];
    if (!(q.z() > 0.0f) || n.dot(-q.normalized()) < 0.5f) continue;
    const float seen_z = view.NearestZ(q);
    if (std::isfinite(seen_z) && q.z() <= seen_z + tolerance_m) (*covisible)[i] = 1;
  }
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

// The reference's voting model, a grid over the scan for ICP, and what this scan and the earlier ones saw.
struct AlignmentSetup {
  std::shared_ptr<const PartModel> model;
  PointGrid grid_S;
  PointGrid reference_grid;  // over the reference's points (O), cells of inlier_distance_m
  std::unique_ptr<DirectionDepthMap> depth;
  std::vector<std::pair<std::unique_ptr<DirectionDepthMap>, Eigen::Isometry3d>> earlier;  // depth and X_OS per view
};

// Free-space violation of the scan at X_OS both ways (ScanAlignment::free_space_violation).
double FreeSpaceViolationBothWays(const AlignmentSetup& setup, const PointCloud& reference_O, const PointCloud& scan_S,
                                  const Eigen::Isometry3d& X_OS, double tolerance_m) {
  double worst = FreeSpaceViolation(reference_O, *setup.depth, X_OS, tolerance_m);
  if (setup.earlier.empty()) return worst;
  const PointCloud scan_O = TransformCloud(scan_S, X_OS);
  for (const auto& [depth, X_OV] : setup.earlier) {
    worst = std::max(worst, FreeSpaceViolation(scan_O, *depth, X_OV, tolerance_m));
  }
  return worst;
}

// The scan's overlap where the earlier views could have seen it (ScanAlignment::covisible_overlap, _share).
void MeasureCovisibleOverlap(const AlignmentSetup& setup, const PointCloud& scan_S, const ScanAlignmentParams& params,
                             ScanAlignment* a) {
  const PointCloud scan_O = TransformCloud(scan_S, a->X_OS);
  std::vector<char> covisible(scan_O.size(), 0);
  for (const auto& [depth, X_OV] : setup.earlier) {
    MarkCovisible(scan_O, *depth, X_OV, params.free_space_tolerance_m, &covisible);
  }
  int64_t seen = 0, overlapping = 0;
  const float distance_m = static_cast<float>(params.inlier_distance_m);
  for (size_t i = 0; i < scan_O.size(); ++i) {
    if (!covisible[i]) continue;
    ++seen;
    overlapping += setup.reference_grid.Nearest(scan_O.points[i], distance_m) >= 0 ? 1 : 0;
  }
  a->covisible_share = scan_O.empty() ? 0.0 : static_cast<double>(seen) / static_cast<double>(scan_O.size());
  a->covisible_overlap = seen == 0 ? 0.0 : static_cast<double>(overlapping) / static_cast<double>(seen);
}

// ICP of the reference model onto the scan from X_SO_init; the scan's pose in O and its overlap.
ScanAlignment RefineOne(const AlignmentSetup& setup, const PointCloud& reference_O, const PointCloud& scan_S,
                        const Eigen::Isometry3d& X_SO_init, const ScanAlignmentParams& params) {
  const IcpResult icp =
      RefinePointToPlane(*setup.model, X_SO_init, scan_S, setup.grid_S, Eigen::Vector3f::Zero(), params.icp);
  ScanAlignment out;
  out.X_OS = (icp.ok ? icp.X_SO : X_SO_init).inverse();
  out.rms_m = icp.rms_m;
  out.overlap = OverlapShare(reference_O, scan_S, out.X_OS, params.inlier_distance_m);
  out.free_space_violation =
      FreeSpaceViolationBothWays(setup, reference_O, scan_S, out.X_OS, params.free_space_tolerance_m);
  MeasureCovisibleOverlap(setup, scan_S, params, &out);
  return out;
}

absl::StatusOr<AlignmentSetup> Setup(const PointCloud& reference_O, const SegmentedScan& scan,
                                     const std::vector<SeenView>& earlier, const ScanAlignmentParams& params) {
  const PointCloud& scan_S = scan.part_S;
  if (!reference_O.has_normals() || !scan_S.has_normals() || scan_S.empty()) {
    return absl::InvalidArgumentError("scan alignment needs non-empty clouds with normals");
  }
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(SplatMesh(reference_O, params.splat_radius_m));
  if (!model.ok()) return model.status();
  AlignmentSetup setup;
  setup.model = std::move(*model);
  const double max_rel = *std::max_element(params.icp.max_distance_rel.begin(), params.icp.max_distance_rel.end());
  setup.grid_S = PointGrid(&scan_S.points, static_cast<float>(max_rel * setup.model->diameter_m()));
  setup.reference_grid = PointGrid(&reference_O.points, static_cast<float>(params.inlier_distance_m));
  setup.depth = std::make_unique<DirectionDepthMap>(scan, params.depth_cell_m);
  for (const SeenView& v : earlier) {
    if (v.scan != nullptr) {
      setup.earlier.emplace_back(std::make_unique<DirectionDepthMap>(*v.scan, params.depth_cell_m), v.X_OS);
    }
  }
  return setup;
}

// Whether a pose passes the free-space check and overlaps the reference where the earlier views could see it.
bool Agrees(const ScanAlignment& a, const ScanAlignmentParams& params) {
  return a.free_space_violation <= params.max_free_space_violation &&
         a.covisible_overlap >= params.min_covisible_overlap && a.covisible_share >= params.min_covisible_share;
}

// The refusal of a scan no pose of which agrees with the earlier ones (`closest`: the nearest miss of the poses the
// free-space check allows; null: it allowed none).
absl::Status DoesNotOverlap(const ScanAlignment* closest, int tried, const ScanAlignmentParams& params,
                            const std::string& what) {
  const auto percent = [](double share) { return std::round(share * 1000.0) / 10.0; };
  const std::string best =
      closest == nullptr
          ? absl::StrCat("every pose put more than ", percent(params.max_free_space_violation),
                         " % of the points of one scan into space the other saw through, or below its table")
          : absl::StrCat("of the poses that keep each scan out of the space the other saw through, the best puts ",
                         percent(closest->covisible_share), " % of its points where an earlier scan could see them, ",
                         percent(closest->covisible_overlap), " % of those within ", params.inlier_distance_m * 1e3,
                         " mm of what it saw; ", percent(params.min_covisible_share), " % and ",
                         percent(params.min_covisible_overlap), " % needed");
  return absl::FailedPreconditionError(absl::StrCat(
      what, " does not overlap the scans before it (", tried, " poses tried: ", best,
      "). Scan the part so that each scan shares a good part of its surface with the earlier ones, or give the "
      "sensor poses."));
}

// The winner refined again at the finest level only, with more iterations (sliding flat faces converge slowly);
// kept when the overlap does not drop and free space still agrees.
ScanAlignment PolishWinner(const AlignmentSetup& setup, const PointCloud& reference_O, const PointCloud& scan_S,
                           const ScanAlignment& winner, const ScanAlignmentParams& params) {
  ScanAlignmentParams fine = params;
  fine.icp.max_distance_rel = {params.icp.max_distance_rel.back() * 2.0, params.icp.max_distance_rel.back()};
  fine.icp.iterations_per_level = 30;
  fine.icp.point_to_point_weight = 0.3;
  ScanAlignment polished = RefineOne(setup, reference_O, scan_S, winner.X_OS.inverse(), fine);
  polished.hypotheses_tried = winner.hypotheses_tried;
  const bool better = polished.overlap >= winner.overlap - 0.01 && Agrees(polished, params);
  return better ? polished : winner;
}

using Plane = Eigen::Hyperplane<double, 3>;

// The contact plane for `table_O` (a scan's table in O): another view's table within the limits, else the plane of
// the other views' points facing it (with the spread of those points: 0 when taken from a table).
std::optional<Plane> ContactPlane(const Plane& table_O, const std::vector<SeenView>& others,
                                  const SupportContactParams& params, double* min_spread_m) {
  const double cos_max = std::cos(params.contact_max_deg * M_PI / 180.0);
  *min_spread_m = std::numeric_limits<double>::infinity();
  for (const SeenView& v : others) {
    if (!params.contact_from_tables || v.scan == nullptr || !v.scan->support_plane_S) continue;
    const Plane other = PlaneInO(*v.scan->support_plane_S, v.X_OS);
    const Eigen::Vector3d on_other = -other.offset() * other.normal();
    if (other.normal().dot(table_O.normal()) > cos_max && std::abs(table_O.signedDistance(on_other)) < params.contact_max_m) {
      return other;
    }
  }
  std::vector<Eigen::Vector3d> contact;
  for (const SeenView& v : others) {
    if (v.scan == nullptr) continue;
    for (size_t i = 0; i < v.scan->part_S.size(); ++i) {
      const Eigen::Vector3d p = v.X_OS * v.scan->part_S.points[i].cast<double>();
      const Eigen::Vector3d n = v.X_OS.linear() * v.scan->part_S.normals[i].cast<double>();
      // Seen normals point toward their sensor, outward on the part: the face on the table faces against its normal.
      if (n.dot(table_O.normal()) < -0.9 && std::abs(table_O.signedDistance(p)) < params.contact_max_m) {
        contact.push_back(p);
      }
    }
  }
  if (static_cast<int>(contact.size()) < params.contact_min_points) return std::nullopt;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : contact) mean += p;
  mean /= static_cast<double>(contact.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : contact) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / static_cast<double>(contact.size()));
  *min_spread_m = std::sqrt(std::max(0.0, eig.eigenvalues()[1]));
  Eigen::Vector3d normal = eig.eigenvectors().col(0);
  if (normal.dot(table_O.normal()) < 0.0) normal = -normal;
  return Plane(normal, mean);
}

}  // namespace

std::optional<Eigen::Isometry3d> SupportContactCorrection(const SegmentedScan& scan, const Eigen::Isometry3d& X_OS,
                                                          const std::vector<SeenView>& others,
                                                          const SupportContactParams& params) {
  if (!scan.support_plane_S || scan.part_S.empty()) return std::nullopt;
  const Plane table_O = PlaneInO(*scan.support_plane_S, X_OS);
  double spread_m = 0.0;
  const std::optional<Plane> contact = ContactPlane(table_O, others, params, &spread_m);
  if (!contact) return std::nullopt;
  // Turn the table about the part's foot on it onto the contact's normal (when the contact fixes the tilt), then
  // move it along that normal onto the contact.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : scan.part_S.points) centre += X_OS * p.cast<double>();
  const Eigen::Vector3d foot = table_O.projection(centre / static_cast<double>(scan.part_S.size()));
  const bool tilt = spread_m >= params.contact_min_spread_m;
  const Eigen::Matrix3d R = tilt ? Eigen::Quaterniond::FromTwoVectors(table_O.normal(), contact->normal())
                                       .toRotationMatrix()
                                 : Eigen::Matrix3d::Identity();
  const Eigen::Vector3d n = R * table_O.normal();
  const Eigen::Vector3d lift = -contact->signedDistance(foot) * n;
  Eigen::Isometry3d C = Eigen::Isometry3d::Identity();
  C.linear() = R;
  C.translation() = foot - R * foot + lift;
  if (lift.norm() > params.contact_max_m || Eigen::AngleAxisd(R).angle() > params.contact_max_deg * M_PI / 180.0) {
    return std::nullopt;
  }
  return C * X_OS;
}

namespace {

// The winner moved onto its support contact (SupportContactCorrection), kept while the free space agrees. Its
// overlap usually drops: the sliding the contact undoes was what had raised it (the elbow's turned-over scan: 44 ->
// 30 %, 2.7 -> 1.1 mm at the part).
ScanAlignment ContactStep(const AlignmentSetup& setup, const PointCloud& reference_O, const SegmentedScan& scan,
                          const std::vector<SeenView>& earlier, const ScanAlignment& winner,
                          const ScanAlignmentParams& params) {
  const std::optional<Eigen::Isometry3d> X_OS = SupportContactCorrection(scan, winner.X_OS, earlier, params.contact);
  if (!X_OS) return winner;
  ScanAlignment moved = winner;
  moved.X_OS = *X_OS;
  moved.overlap = OverlapShare(reference_O, scan.part_S, moved.X_OS, params.inlier_distance_m);
  moved.free_space_violation =
      FreeSpaceViolationBothWays(setup, reference_O, scan.part_S, moved.X_OS, params.free_space_tolerance_m);
  MeasureCovisibleOverlap(setup, scan.part_S, params, &moved);
  moved.support_contact = true;
  return Agrees(moved, params) ? moved : winner;
}

}  // namespace

Eigen::Hyperplane<double, 3> PlaneInO(const Eigen::Hyperplane<double, 3>& plane_S, const Eigen::Isometry3d& X_OS) {
  const Eigen::Vector3d n_O = X_OS.linear() * plane_S.normal();
  return Eigen::Hyperplane<double, 3>(n_O, X_OS * (-plane_S.offset() * plane_S.normal()));
}

double OverlapShare(const PointCloud& reference_O, const PointCloud& cloud_S, const Eigen::Isometry3d& X_OS,
                    double distance_m) {
  if (cloud_S.empty() || reference_O.empty()) return 0.0;
  const PointGrid grid(&reference_O.points, static_cast<float>(distance_m));
  const Eigen::Isometry3f X = X_OS.cast<float>();
  int64_t near = 0;
  for (const Eigen::Vector3f& p_S : cloud_S.points) near += grid.Nearest(X * p_S, static_cast<float>(distance_m)) >= 0;
  return static_cast<double>(near) / static_cast<double>(cloud_S.size());
}

absl::StatusOr<ScanAlignment> AlignScanByPpf(const PointCloud& reference_O, const SegmentedScan& scan,
                                             const std::vector<SeenView>& earlier, const ScanAlignmentParams& params,
                                             const std::string& what) {
  absl::StatusOr<AlignmentSetup> setup = Setup(reference_O, scan, earlier, params);
  const PointCloud& scan_S = scan.part_S;
  if (!setup.ok()) return setup.status();
  const std::vector<PoseHypothesis> hypotheses = BestHypotheses(*setup->model, scan_S, params);
  ScanAlignment best, closest;  // the best accepted pose; the best co-visible overlap of those free space allows
  int free = 0;                 // poses that pass the free-space check
  for (const PoseHypothesis& h : hypotheses) {
    const ScanAlignment a = RefineOne(*setup, reference_O, scan_S, h.X_SO, params);
    if (a.free_space_violation > params.max_free_space_violation) continue;
    ++free;
    if (a.covisible_overlap * a.covisible_share > closest.covisible_overlap * closest.covisible_share) closest = a;
    if (!Agrees(a, params)) continue;
    if (a.overlap > best.overlap || (a.overlap == best.overlap && a.rms_m < best.rms_m)) best = a;
  }
  best.hypotheses_tried = static_cast<int>(hypotheses.size());
  if (best.overlap > 0.0) best = PolishWinner(*setup, reference_O, scan_S, best, params);
  if (!Agrees(best, params)) {
    return DoesNotOverlap(free > 0 ? &closest : nullptr, static_cast<int>(hypotheses.size()), params, what);
  }
  return params.use_support_contact ? ContactStep(*setup, reference_O, scan, earlier, best, params) : best;
}

absl::StatusOr<ScanAlignment> RefineAgainstAll(const PointCloud& others_O, const SegmentedScan& scan,
                                               const std::vector<SeenView>& others, const ScanAlignment& current,
                                               const ScanAlignmentParams& params) {
  absl::StatusOr<AlignmentSetup> setup = Setup(others_O, scan, others, params);
  if (!setup.ok()) return setup.status();
  ScanAlignment refined = PolishWinner(*setup, others_O, scan.part_S, current, params);
  if (params.use_support_contact) refined = ContactStep(*setup, others_O, scan, others, refined, params);
  refined.hypotheses_tried = current.hypotheses_tried;
  return Agrees(refined, params) ? refined : current;
}

absl::StatusOr<ScanAlignment> RefineScanAlignment(const PointCloud& reference_O, const SegmentedScan& scan,
                                                  const std::vector<SeenView>& earlier,
                                                  const Eigen::Isometry3d& X_OS_init, const ScanAlignmentParams& params) {
  absl::StatusOr<AlignmentSetup> setup = Setup(reference_O, scan, earlier, params);
  const PointCloud& scan_S = scan.part_S;
  if (!setup.ok()) return setup.status();
  ScanAlignment given;
  given.X_OS = X_OS_init;
  given.overlap = OverlapShare(reference_O, scan_S, X_OS_init, params.inlier_distance_m);
  given.free_space_violation =
      FreeSpaceViolationBothWays(*setup, reference_O, scan_S, X_OS_init, params.free_space_tolerance_m);
  MeasureCovisibleOverlap(*setup, scan_S, params, &given);
  const ScanAlignment refined = RefineOne(*setup, reference_O, scan_S, X_OS_init.inverse(), params);
  // A known pose is moved only when ICP finds clearly more overlap without putting more of either scan into space
  // the other saw through: a scan that shares only the part's sides with the others (turned over) slides along them
  // to more overlap (the elbow's true pose: 32 % overlap, free space 0 %; ICP: 42 %, 1.1 %, 14 mm / 2.2 deg off).
  const bool better = refined.overlap >= given.overlap + params.min_refine_gain &&
                      refined.free_space_violation <= given.free_space_violation + params.max_refine_free_space_rise &&
                      refined.free_space_violation <= params.max_free_space_violation;
  return better ? refined : given;
}

}  // namespace binpick
