#include "engine/recognition3d/turn_over_check.h"

#include <algorithm>
#include <utility>

#include <Eigen/Eigenvalues>

#include "engine/common/stopwatch.h"
#include "engine/recognition3d/part_symmetry.h"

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
  const PixelFit fit = FitAtOwnPixels(model_, best.icp.X_SO, range_, tolerance_m_, 1,
                                      params_.verification.max_incidence_deg, &explained);
  const int own = fit.explained - fit.contradicted;
  std::vector<Scored> turned = TurnedPoses(best.icp.X_SO, own, Turns(explained), refined_X_SO, result);
  const auto strongest = std::max_element(turned.begin(), turned.end(),
                                          [](const Scored& a, const Scored& b) { return a.evidence() < b.evidence(); });
  std::optional<InstanceCandidate> out = std::move(best);
  if (strongest != turned.end()) {
    const int lead = own - strongest->evidence();
    const int winner_points =
        lead >= 0 ? fit.explained + fit.contradicted : strongest->fit.explained + strongest->fit.contradicted;
    const double share = static_cast<double>(std::abs(lead)) / std::max(1, winner_points);
    if (share < params_.turn_over_margin) {
      ++result->rejected_as_turned_over;
      out.reset();
    } else if (lead < 0) {
      out = Candidate(*out, strongest->icp);
      ++(out ? result->turned_over : result->rejected_as_turned_over);
    }
    if (out) out->turn_over_lead = share;
  }
  result->turn_over_s += SecondsSince(t);
  return out;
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
    const PixelFit fit =
        FitAtOwnPixels(model_, icp->X_SO, range_, tolerance_m_, 1, params_.verification.max_incidence_deg);
    turned.push_back({std::move(*icp), fit});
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
