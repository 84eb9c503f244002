#include "engine/recognition3d/turn_over_check.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Eigenvalues>

#include "engine/common/stopwatch.h"
#include "engine/recognition3d/part_symmetry.h"
#include "engine/recognition3d/point_grid.h"

namespace binpick {

TurnOverCheck::TurnOverCheck(const PartModel& model, const SceneRangeImage& range, const DetectionParams& params,
                             const PoseRefinement& refinement, const PoseAcceptance& acceptance,
                             const InstanceClaims& claims, const SameInstancePose& same)
    : model_(model),
      range_(range),
      params_(params),
      refinement_(refinement),
      acceptance_(acceptance),
      claims_(claims),
      same_(same),
      tolerance_m_(static_cast<float>(std::max(params.verification.inlier_tolerance_rel * model.diameter_m(),
                                               params.verification.min_inlier_tolerance_m))) {}

std::optional<InstanceCandidate> TurnOverCheck::Run(InstanceCandidate best,
                                                    std::vector<Eigen::Isometry3d>* refined_X_SO,
                                                    DetectionResult* result) const {
  if (!params_.check_turn_overs) return best;
  const StageClock::time_point t = StageClock::now();
  std::vector<int> explained;
  Scored own;
  own.icp = best.icp;
  own.fit = FitAtOwnPixels(model_, best.icp.X_SO, range_, tolerance_m_, 1, params_.verification.max_incidence_deg,
                           &explained, &own.in_view_S);
  std::vector<Scored> poses = TurnedPoses(best.icp.X_SO, own.evidence(), Turns(explained), refined_X_SO, result);
  const bool none_turned = poses.empty();
  poses.insert(poses.begin(), std::move(own));  // [0]: the accepted pose itself
  const auto winner = std::max_element(poses.begin(), poses.end(),
                                       [](const Scored& a, const Scored& b) { return a.evidence() < b.evidence(); });
  const int winner_points = std::max(1, winner->fit.explained + winner->fit.contradicted);
  std::optional<InstanceCandidate> out = std::move(best);
  double lead = 1.0;  // over the strongest other pose, a share of the winner's evidence points
  std::vector<Eigen::Isometry3d> alternatives_X_SO;
  bool told_apart = true;
  for (const Scored& other : poses) {
    if (&other == &*winner) continue;
    const double share = static_cast<double>(winner->evidence() - other.evidence()) / winner_points;
    lead = std::min(lead, share);
    if (share >= params_.turn_over_margin) continue;
    // Within the margin: no evidence tells the two apart. Fine when the turn is invisible from here (the view
    // shows the same surface at both poses), else the part may lie turned over.
    if (!SameSurfaceSeen(winner->in_view_S, other.in_view_S)) told_apart = false;
    alternatives_X_SO.push_back(other.icp.X_SO);
  }
  if (!told_apart) {
    ++result->rejected_as_turned_over;
    out.reset();
  } else if (winner != poses.begin()) {
    out = Candidate(*out, winner->icp);
    ++(out ? result->turned_over : result->rejected_as_turned_over);
  }
  if (out && !none_turned) {
    out->turn_over_lead = lead;
    if (!alternatives_X_SO.empty()) ++result->turn_ambiguous;
    out->turn_alternatives_X_SO = std::move(alternatives_X_SO);
  }
  result->turn_over_s += SecondsSince(t);
  return out;
}

bool TurnOverCheck::SameSurfaceSeen(const std::vector<Eigen::Vector3f>& a_S,
                                    const std::vector<Eigen::Vector3f>& b_S) const {
  if (a_S.empty() || b_S.empty()) return false;
  const float radius_m =
      std::max(tolerance_m_, static_cast<float>(model_.params().refine_step_rel * model_.diameter_m()));
  // Of `from`, the share without a point of `onto` within the radius.
  const auto off_share = [radius_m](const std::vector<Eigen::Vector3f>& from,
                                    const std::vector<Eigen::Vector3f>& onto) {
    const PointGrid grid(&onto, radius_m);
    size_t off = 0;
    for (const Eigen::Vector3f& p_S : from) off += grid.Nearest(p_S, radius_m) < 0;
    return static_cast<double>(off) / static_cast<double>(from.size());
  };
  return off_share(a_S, b_S) <= params_.turn_invisible_share && off_share(b_S, a_S) <= params_.turn_invisible_share;
}

std::vector<Eigen::Isometry3d> TurnOverCheck::Turns(const std::vector<int>& explained) const {
  std::vector<Eigen::Isometry3d> turns = model_.turn_overs_O();
  if (explained.size() < 10) return turns;
  const std::vector<Eigen::Vector3f>& points_O = model_.refine_points_O();
  Eigen::Vector3d centroid_O = Eigen::Vector3d::Zero();
  for (const int k : explained) centroid_O += points_O[k].cast<double>();
  centroid_O /= static_cast<double>(explained.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const int k : explained) {
    const Eigen::Vector3d d = points_O[k].cast<double>() - centroid_O;
    cov += d * d.transpose();
  }
  const Eigen::Matrix3d axes_O = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors();
  for (int i = 0; i < 3; ++i) {
    for (const double angle_rad : {M_PI, 0.5 * M_PI, 1.5 * M_PI}) {
      const Eigen::Isometry3d X_OO = TurnAboutAxis(axes_O.col(i), centroid_O, angle_rad);
      if (!model_.IsSymmetryTurn(X_OO)) turns.push_back(X_OO);
    }
  }
  return turns;
}

std::vector<TurnOverCheck::Scored> TurnOverCheck::TurnedPoses(const Eigen::Isometry3d& X_SO, int evidence,
                                                              const std::vector<Eigen::Isometry3d>& turns,
                                                              std::vector<Eigen::Isometry3d>* refined_X_SO,
                                                              DetectionResult* result) const {
  std::vector<Scored> turned;
  DetectionResult scratch;  // the refinement's own counts and times are not the search's
  const double min_unrefined = params_.turn_over_refine_share * evidence;
  for (const Eigen::Isometry3d& X_OO : turns) {
    const PixelFit unrefined =
        FitAtOwnPixels(model_, X_SO * X_OO, range_, tolerance_m_, 1, params_.verification.max_incidence_deg);
    if (unrefined.explained - unrefined.contradicted < min_unrefined) continue;
    ++result->turn_overs_tested;
    std::optional<IcpResult> icp = refinement_.Refine(X_SO * X_OO, &scratch);
    if (!icp) continue;
    refined_X_SO->push_back(icp->X_SO);
    // Slid back onto X_SO, onto a symmetric equivalent of it (the same surface: no evidence can tell them), or
    // onto one listed before.
    const auto same_as = [&](const Eigen::Isometry3d& other_SO) { return same_(icp->X_SO, other_SO); };
    if (same_as(X_SO) || model_.IsSymmetryTurn(X_SO.inverse() * icp->X_SO) ||
        std::any_of(turned.begin(), turned.end(), [&](const Scored& s) { return same_as(s.icp.X_SO); })) {
      continue;
    }
    Scored scored;
    scored.fit = FitAtOwnPixels(model_, icp->X_SO, range_, tolerance_m_, 1, params_.verification.max_incidence_deg,
                                nullptr, &scored.in_view_S);
    scored.icp = std::move(*icp);
    turned.push_back(std::move(scored));
  }
  return turned;
}

std::optional<InstanceCandidate> TurnOverCheck::Candidate(const InstanceCandidate& best, IcpResult turned) const {
  DetectionResult scratch;
  std::optional<VerificationResult> v = acceptance_.Test(turned.X_SO, &scratch);
  if (!v) return std::nullopt;
  InstanceCandidate c;
  c.cluster_X_SO = best.cluster_X_SO;
  c.votes = best.votes;
  c.icp = std::move(turned);
  c.verification = std::move(*v);
  c.score = acceptance_.Score(c.verification);
  if (!claims_.Admit(c.verification, c.score, &c.replaces)) return std::nullopt;
  return c;
}

}  // namespace binpick
