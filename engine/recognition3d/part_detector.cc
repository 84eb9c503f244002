#include "engine/recognition3d/part_detector.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "absl/strings/str_cat.h"
#include "engine/cloud/scene_preparation.h"
#include "engine/recognition3d/point_grid.h"
#include "engine/common/stopwatch.h"

namespace binpick {
namespace {

using Clock = StageClock;


absl::Status ValidateParams(const DetectionParams& p) {
  if (p.max_instances < 1) return absl::InvalidArgumentError("detection: max_instances must be >= 1");
  if (!(p.significance > 0.0 && p.significance < 1.0)) {
    return absl::InvalidArgumentError("detection: significance must be in (0, 1), e.g. 0.01");
  }
  if (!(p.time_budget_s > 0.0) || !std::isfinite(p.time_budget_s)) {
    return absl::InvalidArgumentError("detection: time_budget_s must be a positive number of seconds");
  }
  if (!(p.sampling_step_rel >= 0.0 && p.sampling_step_rel <= 0.25)) {
    return absl::InvalidArgumentError("detection: sampling_step_rel must be in [0, 0.25] (0 = the model's step)");
  }
  if (p.max_references < 1 || p.references_per_round < 1 || p.verifications_per_round < 1 ||
      p.hypotheses_per_reference < 1 || p.prescore_points < 1 || p.voting.peaks_per_reference < 1) {
    return absl::InvalidArgumentError(
        "detection: max_references, references_per_round, verifications_per_round, hypotheses_per_reference, "
        "prescore_points and voting.peaks_per_reference must be >= 1");
  }
  if (!(p.prescore_tolerance_rel > 0.0 && p.prescore_tolerance_rel <= 0.5)) {
    return absl::InvalidArgumentError("detection: prescore_tolerance_rel must be in (0, 0.5]");
  }
  if (!(p.verification.chance_inlier_rate > 0.0 && p.verification.chance_inlier_rate < 1.0)) {
    return absl::InvalidArgumentError("detection: verification.chance_inlier_rate must be in (0, 1)");
  }
  if (p.icp.max_distance_rel.empty()) return absl::InvalidArgumentError("detection: icp.max_distance_rel is empty");
  if (p.roi_S && p.roi_S->isEmpty()) return absl::InvalidArgumentError("detection: roi_S is an empty box");
  for (const auto& plane : p.bin_planes_S) {
    if (!plane.coeffs().allFinite() || std::abs(plane.normal().norm() - 1.0) > 1e-3) {
      return absl::InvalidArgumentError("detection: every bin plane needs a finite unit normal");
    }
  }
  if (!(p.bin_plane_clearance_rel >= 0.0 && p.bin_plane_clearance_rel <= 0.5)) {
    return absl::InvalidArgumentError("detection: bin_plane_clearance_rel must be in [0, 0.5]");
  }
  return absl::OkStatus();
}

// Whether every stride-th refine point of the part posed at X_SO lies in `box`.
bool InsideBox(const PartModel& model, const Eigen::Isometry3d& X_SO, const Eigen::AlignedBox3d& box, int stride) {
  const auto& points = model.refine_points_O();
  for (size_t k = 0; k < points.size(); k += stride) {
    if (!box.contains(X_SO * points[k].cast<double>())) return false;
  }
  return true;
}

}  // namespace

absl::StatusOr<DetectionResult> DetectParts(const PartModel& model, const PointCloud& cloud_S,
                                            const DetectionParams& params) {
  const auto t0 = Clock::now();
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(params.time_budget_s));
  if (absl::Status s = ValidateParams(params); !s.ok()) return s;
  DetectionResult result;
  result.input_points = static_cast<int64_t>(cloud_S.size());
  if (cloud_S.empty()) return absl::InvalidArgumentError("detection: the scene cloud is empty");
  if (result.input_points > params.max_input_points) {
    return absl::ResourceExhaustedError(absl::StrCat("detection: the scene has ", result.input_points,
                                                     " points, more than max_input_points = ", params.max_input_points,
                                                     "; subsample or crop it first"));
  }
  const double D = model.diameter_m();

  // Units sanity: the scene's extent against the part's diameter.
  Eigen::AlignedBox3f box;
  for (const auto& p : cloud_S.points) {
    if (p.allFinite()) box.extend(p);
  }
  if (box.isEmpty()) return absl::InvalidArgumentError("detection: the scene cloud has no finite point (all NaN)");
  const double extent = box.diagonal().norm();
  const double far = box.max().cwiseAbs().cwiseMax(box.min().cwiseAbs()).norm();
  if (far > 2000.0 * D || extent > 2000.0 * D) {
    return absl::InvalidArgumentError(absl::StrCat(
        "detection: the scene spans ", extent, " m at up to ", far, " m from the sensor, ", far / D,
        " times the part diameter (", D, " m); is the cloud in millimetres? give it in metres (scale by 0.001)"));
  }
  if (far < 0.2 * D) {
    return absl::InvalidArgumentError(absl::StrCat(
        "detection: the scene lies within ", far, " m of the sensor, less than a fifth of the part diameter (", D,
        " m); is the cloud in the wrong units (e.g. metres given as kilometres) or the part too large?"));
  }

  // Scene preparation.
  auto t = Clock::now();
  ScenePreparationParams prep;
  if (params.roi_S) prep.roi_W = *params.roi_S;  // X_WS = identity: W is S here
  prep.voxel_size_m = params.sampling_step_rel > 0.0 ? params.sampling_step_rel * D : model.sampling_step_m();
  absl::StatusOr<PreparedScene> prepared = PrepareScene(cloud_S, prep);
  if (!prepared.ok()) return prepared.status();
  if (!params.bin_planes_S.empty()) {
    std::vector<Eigen::Hyperplane<float, 3>> planes;
    for (const auto& plane : params.bin_planes_S) planes.push_back(plane.cast<float>());
    const float clearance = static_cast<float>(params.bin_plane_clearance_rel * D);
    PointCloud& c = prepared->cloud_S;
    size_t kept = 0;
    for (size_t i = 0; i < c.size(); ++i) {
      bool bin = false;
      for (const auto& plane : planes) bin = bin || plane.signedDistance(c.points[i]) <= clearance;
      if (bin) continue;
      c.points[kept] = c.points[i];
      c.normals[kept] = c.normals[i];
      ++kept;
    }
    result.bin_points = static_cast<int64_t>(c.size() - kept);
    c.points.resize(kept);
    c.normals.resize(kept);
  }
  const PointCloud& scene_S = prepared->cloud_S;
  result.prepared_points = static_cast<int64_t>(scene_S.size());
  result.unexplained_points = result.prepared_points;
  result.prepare_s = SecondsSince(t);
  // The budget is checked between stages too, so a short deadline ends the call after at most one stage.
  const auto out_of_time = [&] {
    if (Clock::now() < deadline) return false;
    result.budget_exhausted = true;
    result.total_s = SecondsSince(t0);
    return true;
  };
  if (out_of_time()) return result;

  // Range image of the whole full-resolution cloud, not cropped: free space seen outside the ROI (the bin floor
  // and walls) still contradicts poses that float in it or hides poses sunk into it.
  t = Clock::now();
  absl::StatusOr<SceneRangeImage> range = SceneRangeImage::Build(cloud_S);
  if (!range.ok()) return range.status();
  result.range_image_s = SecondsSince(t);
  if (out_of_time()) return result;
  if (scene_S.size() < 3) {
    result.total_s = SecondsSince(t0);
    return result;
  }

  t = Clock::now();
  const Eigen::Vector3f viewpoint_S = Eigen::Vector3f::Zero();
  // Coplanar cells vote only with the bin's surfaces left out: otherwise a floor or table in view matches every
  // flat face of the part at full strength (flush poses that crowd out the true ones when the budget is short).
  VotingParams voting_params = params.voting;
  if (params.bin_planes_S.empty()) voting_params.common_pair_stride = 0;
  const PpfVoting voting(model, scene_S, viewpoint_S, voting_params);
  double max_icp_rel = 0.0;
  for (const double r : params.icp.max_distance_rel) max_icp_rel = std::max(max_icp_rel, r);
  const PointGrid icp_grid(&scene_S.points, static_cast<float>(std::max(max_icp_rel * D, 1e-4)));
  const std::vector<int32_t>& order = voting.reference_order();
  result.references_available = static_cast<int>(order.size());
  result.ranking_s = SecondsSince(t);
  if (out_of_time()) return result;

  VerificationParams vparams = params.verification;
  vparams.significance = params.significance;
  // owner[px]: the accepted instance (index into `accepted`) that claimed range image pixel px first; -1 = none.
  std::vector<int32_t> owner(static_cast<size_t>(range->width()) * range->height(), -1);
  std::vector<int32_t> ref_pixel(scene_S.size(), -1);
  for (size_t i = 0; i < scene_S.size(); ++i) {
    float z;
    ref_pixel[i] = range->PixelOf(scene_S.points[i], &z);
  }
  const auto consumed = [&](int32_t ref) { return ref_pixel[ref] >= 0 && owner[ref_pixel[ref]] >= 0; };

  struct Tried {
    Eigen::Isometry3d X_SO;
    double votes;
  };
  // With a ROI: the box a pose must stay in after refinement, and a looser one for raw hypotheses (their rotation
  // is good to a bin of 12 degrees, about a tenth of the diameter at the part's far end).
  const auto grown = [&](double rel) {
    const Eigen::Vector3d slack = Eigen::Vector3d::Constant(rel * D);
    return params.roi_S ? Eigen::AlignedBox3d(params.roi_S->min() - slack, params.roi_S->max() + slack)
                        : Eigen::AlignedBox3d();
  };
  const Eigen::AlignedBox3d roi_exact = grown(params.roi_containment_rel);
  const Eigen::AlignedBox3d roi_coarse = grown(params.roi_containment_rel + 0.05);
  std::vector<Tried> tried;
  std::vector<PoseHypothesis> pool;
  VotingScratch scratch;
  std::vector<std::pair<double, size_t>> prescored;
  std::vector<size_t> kept;
  const float prescore_tol = static_cast<float>(params.prescore_tolerance_rel * D);
  const int prescore_stride =
      std::max(1, static_cast<int>(model.refine_points_O().size() / (2 * params.prescore_points)));  // ~half in view
  size_t next_ref = 0;
  const double refine_points = static_cast<double>(std::max<size_t>(1, model.refine_points_O().size()));

  const float fine_tol = static_cast<float>(
      std::max(vparams.inlier_tolerance_rel * D, vparams.min_inlier_tolerance_m));
  // A cluster close to an already tried pose is only tried again with clearly more votes.
  // Two poses of one instance: within the clustering distance (modulo the part's symmetry).
  const auto same_pose = [&](const Eigen::Isometry3d& a_SO, const Eigen::Isometry3d& b_SO) {
    const PoseDistance d = SymmetricPoseDistance(a_SO, b_SO, model.symmetry());
    return d.translation_m <= params.clustering.max_translation_rel * D &&
           d.rotation_rad <= params.clustering.max_rotation_rad;
  };
  const auto seen = [&](const PoseCluster& cluster) {
    return std::any_of(tried.begin(), tried.end(), [&](const Tried& tr) {
      return same_pose(tr.X_SO, cluster.X_SO) && cluster.votes < 1.5 * tr.votes;
    });
  };
  struct Candidate {
    Eigen::Isometry3d cluster_X_SO;
    double votes;
    IcpResult icp;
    VerificationResult v;
    double score;
    std::vector<int32_t> replaces;  // accepted instances it displaces (indices into `accepted`)
  };
  struct Accepted {
    Candidate c;
    double found_after_s;
    std::vector<int32_t> pixels;  // claimed: the explained pixels dilated to the refine point spacing
    bool replaced = false;
  };
  std::vector<Accepted> accepted;
  int num_accepted = 0;  // not replaced
  std::vector<int32_t> per_owner;
  // Refines a cluster and tests it: the pose when it passes the test, lies in the ROI and is no duplicate.
  const auto test_cluster = [&](const PoseCluster& cluster) -> std::optional<Candidate> {
    tried.push_back({cluster.X_SO, cluster.votes});
    ++result.clusters_tested;
    auto t = Clock::now();
    Candidate c{cluster.X_SO, cluster.votes,
                RefinePointToPlane(model, cluster.X_SO, scene_S, icp_grid, viewpoint_S, params.icp), {}, 0.0, {}};
    result.refine_s += SecondsSince(t);
    if (!c.icp.ok) {
      ++result.rejected_by_test;
      return std::nullopt;
    }
    if (params.roi_S && !InsideBox(model, c.icp.X_SO, roi_exact, 1)) {
      ++result.rejected_by_roi;
      return std::nullopt;
    }
    t = Clock::now();
    c.v = VerifyPose(model, c.icp.X_SO, *range, vparams);
    result.verify_s += SecondsSince(t);
    if (!c.v.accepted) {
      ++result.rejected_by_test;
      return std::nullopt;
    }
    c.score = c.v.inlier_fraction * c.v.explained / refine_points;
    // Two instances cannot explain the same surface. A pose whose explained pixels are much claimed already is a
    // duplicate, unless it explains the scene clearly better than every instance it shares many pixels with: then
    // it replaces them (a part accepted first across the edge of two others gives way to one of them).
    per_owner.assign(accepted.size(), 0);
    int overlapping = 0;
    for (const int32_t px : c.v.explained_pixels) {
      if (owner[px] >= 0) ++per_owner[owner[px]], ++overlapping;
    }
    const double n = static_cast<double>(c.v.explained_pixels.size());
    if (n > 0 && overlapping > params.max_overlap * n) {
      int left = overlapping;
      bool better = params.replace_score_ratio > 0.0;
      for (size_t k = 0; k < accepted.size() && better; ++k) {
        if (per_owner[k] <= params.replace_min_share * n) continue;
        better = c.score > params.replace_score_ratio * accepted[k].c.score;
        c.replaces.push_back(static_cast<int32_t>(k));
        left -= per_owner[k];
      }
      if (!better || left > params.max_overlap * n) {
        ++result.rejected_by_overlap;
        tried.push_back({c.icp.X_SO, std::numeric_limits<double>::infinity()});
        return std::nullopt;
      }
    }
    return c;
  };
  // Accept: release the instances it replaces, claim the explained surface (dilated to the refine point spacing in
  // pixels).
  const auto accept = [&](Candidate c) {
    for (const int32_t k : c.replaces) {
      accepted[k].replaced = true;
      --num_accepted;
      ++result.replaced;
      for (const int32_t px : accepted[k].pixels) {
        if (owner[px] == k) owner[px] = -1;
      }
      for (size_t j = 0; j < accepted.size(); ++j) {  // pixels claimed by two go to the other one
        if (accepted[j].replaced) continue;
        for (const int32_t px : accepted[j].pixels) {
          if (owner[px] < 0) owner[px] = static_cast<int32_t>(j);
        }
      }
    }
    const int32_t id = static_cast<int32_t>(accepted.size());
    Accepted a{std::move(c), SecondsSince(t0), {}, false};
    if (result.first_detection_s < 0.0) result.first_detection_s = a.found_after_s;
    const double depth = std::max(1e-3, (a.c.icp.X_SO * model.centre_O().cast<double>()).norm());
    const int radius = std::clamp(
        static_cast<int>(std::ceil(0.75 * model.params().refine_step_rel * D / (range->pixel_angle_rad() * depth))),
        1, 8);
    for (const int32_t px : a.c.v.explained_pixels) {
      const int u = px % range->width(), vv = px / range->width();
      for (int dv = -radius; dv <= radius; ++dv) {
        for (int du = -radius; du <= radius; ++du) {
          const int32_t q = range->Index(u + du, vv + dv);
          if (q < 0) continue;
          if (owner[q] < 0) owner[q] = id;
          a.pixels.push_back(q);
        }
      }
    }
    std::sort(a.pixels.begin(), a.pixels.end());
    a.pixels.erase(std::unique(a.pixels.begin(), a.pixels.end()), a.pixels.end());
    tried.push_back({a.c.icp.X_SO, std::numeric_limits<double>::infinity()});
    tried.push_back({a.c.cluster_X_SO, std::numeric_limits<double>::infinity()});
    accepted.push_back(std::move(a));
    ++num_accepted;
  };

  while (num_accepted < params.max_instances) {
    if (Clock::now() >= deadline) {
      result.budget_exhausted = true;
      break;
    }
    // Expand the next best references.
    t = Clock::now();
    int voted = 0;
    while (voted < params.references_per_round && next_ref < order.size() &&
           result.references_voted < params.max_references) {
      const int32_t r = order[next_ref++];
      if (consumed(r)) continue;
      const size_t before = pool.size();
      result.votes_cast += voting.Vote(r, &scratch, &pool);
      if (static_cast<int>(pool.size() - before) > params.hypotheses_per_reference) {
        // Rank this reference's peaks by the free-space check; Vote gave them by votes, which breaks ties.
        prescored.clear();
        for (size_t k = before; k < pool.size(); ++k) {
          prescored.emplace_back(QuickInlierFraction(model, pool[k].X_SO, *range, prescore_tol, prescore_stride), k);
        }
        std::stable_sort(prescored.begin(), prescored.end(),
                         [](const auto& a, const auto& b) { return a.first > b.first; });
        // The best ones, each distinct from those kept before it (near-equal peaks of one pose would fill the
        // slots and crowd out a second pose).
        kept.clear();
        for (const auto& [q, k] : prescored) {
          if (static_cast<int>(kept.size()) >= params.hypotheses_per_reference) break;
          const bool repeat = params.distinct_hypotheses && std::any_of(kept.begin(), kept.end(), [&](size_t j) {
                                return same_pose(pool[j].X_SO, pool[k].X_SO);
                              });
          if (!repeat) kept.push_back(k);
        }
        std::sort(kept.begin(), kept.end());
        for (size_t k = 0; k < kept.size(); ++k) pool[before + k] = pool[kept[k]];
        pool.resize(before + kept.size());
      }
      result.hypotheses += static_cast<int>(pool.size() - before);
      if (params.roi_S) {
        // Hypotheses far outside the bin (a flat face matched to the floor puts the part under it) never enter
        // clustering, so they take no refinement slot; the exact containment test follows refinement.
        const size_t kept = std::remove_if(pool.begin() + before, pool.end(), [&](const PoseHypothesis& h) {
                              return !InsideBox(model, h.X_SO, roi_coarse, 8);
                            }) - pool.begin();
        result.rejected_by_roi += static_cast<int>(pool.size() - kept);
        pool.resize(kept);
      }
      ++voted;
      ++result.references_voted;
    }
    const bool last_round = next_ref >= order.size() || result.references_voted >= params.max_references;
    result.voting_s += SecondsSince(t);

    t = Clock::now();
    pool.erase(std::remove_if(pool.begin(), pool.end(), [&](const PoseHypothesis& h) { return consumed(h.reference); }),
               pool.end());
    const std::vector<PoseCluster> clusters = ClusterPoses(pool, model, params.clustering);
    result.clustering_s += SecondsSince(t);

    int tested = 0;
    for (const PoseCluster& cluster : clusters) {
      if (tested >= params.verifications_per_round) break;
      if (num_accepted >= params.max_instances) break;
      if (Clock::now() >= deadline) break;
      if (cluster.distinct_references < params.min_cluster_references || seen(cluster)) continue;
      ++tested;
      std::optional<Candidate> best = test_cluster(cluster);
      if (!best) continue;
      // Local competition: an accepted pose that leaves some of its points contradicted may be the near-twin of
      // the true one (a plate turned over about its face shows the same outline; only a hole or an edge differs,
      // which the test's 3x3 pixel window forgives). The other untried clusters around it that the scene's free
      // space agrees with most are tested too, and the pose that explains the scene best pixel by pixel is kept.
      if (best->v.inlier_fraction < params.rival_below_inlier_fraction) {
        const Eigen::Vector3d centre_S = best->icp.X_SO * model.centre_O().cast<double>();
        // Rivals the free space already likes clearly less than the accepted pose are not worth a refinement.
        const double min_q =
            QuickInlierFraction(model, best->icp.X_SO, *range, prescore_tol, 1) - params.rival_quick_margin;
        std::vector<std::pair<double, const PoseCluster*>> rivals;
        for (const PoseCluster& other : clusters) {
          if (&other == &cluster) continue;
          if ((other.X_SO * model.centre_O().cast<double>() - centre_S).norm() > params.rival_radius_rel * D) continue;
          if (seen(other)) continue;
          const double q = QuickInlierFraction(model, other.X_SO, *range, prescore_tol, 1);
          if (q >= min_q) rivals.emplace_back(q, &other);
        }
        std::stable_sort(rivals.begin(), rivals.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
        if (rivals.size() > static_cast<size_t>(params.max_rivals)) rivals.resize(params.max_rivals);
        double best_fit = rivals.empty() ? 0.0 : QuickInlierFraction(model, best->icp.X_SO, *range, fine_tol, 1);
        for (const auto& [q, other] : rivals) {
          if (Clock::now() >= deadline) break;
          ++result.rivals_tested;
          std::optional<Candidate> rival = test_cluster(*other);
          if (!rival) continue;
          const double fit = QuickInlierFraction(model, rival->icp.X_SO, *range, fine_tol, 1);
          if (fit > best_fit) best = rival, best_fit = fit;
        }
      }
      accept(std::move(*best));
    }
    if (last_round && tested == 0) break;
  }
  for (const Accepted& a : accepted) {
    if (a.replaced) continue;
    Detection det;
    det.X_SO = a.c.icp.X_SO;
    det.inlier_fraction = a.c.v.inlier_fraction;
    det.visible_fraction = a.c.v.visible_fraction;
    det.p_value = a.c.v.p_value;
    det.explained_points = a.c.v.explained;
    det.score = a.c.score;
    det.votes = a.c.votes;
    det.icp_rms_m = a.c.icp.rms_m;
    det.found_after_s = a.found_after_s;
    result.detections.push_back(det);
  }
  std::stable_sort(result.detections.begin(), result.detections.end(),
                   [](const Detection& a, const Detection& b) { return a.score > b.score; });
  result.unexplained_points = 0;
  for (size_t i = 0; i < scene_S.size(); ++i) result.unexplained_points += !consumed(static_cast<int32_t>(i));
  result.total_s = SecondsSince(t0);
  return result;
}

std::vector<Eigen::Hyperplane<double, 3>> BinPlanes_S(const Eigen::Isometry3d& X_SB, const Eigen::Vector3d& inner_size_m) {
  std::vector<Eigen::Hyperplane<double, 3>> planes;
  const auto add = [&](const Eigen::Vector3d& normal_B, const Eigen::Vector3d& point_B) {
    planes.emplace_back(X_SB.linear() * normal_B, X_SB * point_B);
  };
  add(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero());
  for (int axis = 0; axis < 2; ++axis) {
    for (const double side : {-1.0, 1.0}) {
      Eigen::Vector3d point_B = Eigen::Vector3d::Zero();
      point_B[axis] = 0.5 * side * inner_size_m[axis];
      add(-side * Eigen::Vector3d::Unit(axis), point_B);
    }
  }
  return planes;
}

absl::StatusOr<DetectionResult> DetectParts(const TriangleMesh& mesh_O, const PartModelParams& model_params,
                                            const PointCloud& cloud_S, const DetectionParams& params) {
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(mesh_O, model_params);
  if (!model.ok()) return model.status();
  return DetectParts(**model, cloud_S, params);
}

}  // namespace binpick
