#include "engine/recognition3d/instance_claims.h"

#include <algorithm>
#include <cmath>

namespace binpick {

InstanceClaims::InstanceClaims(const PartModel& model, const SceneRangeImage& range, const PointCloud& scene_S,
                               const DetectionParams& params)
    : model_(model), range_(range), params_(params), point_pixel_(scene_S.size(), -1),
      owner_(static_cast<size_t>(range.width()) * range.height(), -1) {
  for (size_t i = 0; i < scene_S.size(); ++i) {
    float depth_m;
    point_pixel_[i] = range.PixelOf(scene_S.points[i], &depth_m);
  }
}

bool InstanceClaims::Admit(const VerificationResult& v, double score, std::vector<int32_t>* replaces) const {
  std::vector<int32_t> per_owner(accepted_.size(), 0);
  int overlapping = 0;
  for (const int32_t px : v.explained_pixels) {
    if (owner_[px] >= 0) ++per_owner[owner_[px]], ++overlapping;
  }
  const double n = static_cast<double>(v.explained_pixels.size());
  if (!(n > 0 && overlapping > params_.max_overlap * n)) return true;
  int left = overlapping;
  bool better = params_.replace_score_ratio > 0.0;
  for (size_t k = 0; k < accepted_.size() && better; ++k) {
    if (per_owner[k] <= params_.replace_min_share * n) continue;
    better = score > params_.replace_score_ratio * accepted_[k].c.score;
    replaces->push_back(static_cast<int32_t>(k));
    left -= per_owner[k];
  }
  return better && left <= params_.max_overlap * n;
}

void InstanceClaims::Accept(InstanceCandidate candidate, double found_after_s) {
  for (const int32_t k : candidate.replaces) Release(k);
  const int32_t id = static_cast<int32_t>(accepted_.size());
  Accepted a{std::move(candidate), found_after_s, {}, false};
  Claim(id, &a);
  accepted_.push_back(std::move(a));
  ++active_;
}

void InstanceClaims::Release(int32_t k) {
  accepted_[k].replaced = true;
  --active_;
  ++replaced_;
  for (const int32_t px : accepted_[k].pixels) {
    if (owner_[px] == k) owner_[px] = -1;
  }
  for (size_t j = 0; j < accepted_.size(); ++j) {  // pixels claimed by two go to the other one
    if (accepted_[j].replaced) continue;
    for (const int32_t px : accepted_[j].pixels) {
      if (owner_[px] < 0) owner_[px] = static_cast<int32_t>(j);
    }
  }
}

void InstanceClaims::Claim(int32_t id, Accepted* a) {
  const double D = model_.diameter_m();
  const double depth = std::max(1e-3, (a->c.icp.X_SO * model_.centre_O().cast<double>()).norm());
  const int radius = std::clamp(
      static_cast<int>(std::ceil(0.75 * model_.params().refine_step_rel * D / (range_.pixel_angle_rad() * depth))),
      1, 8);
  for (const int32_t px : a->c.verification.explained_pixels) {
    const int u = px % range_.width(), v = px / range_.width();
    for (int dv = -radius; dv <= radius; ++dv) {
      for (int du = -radius; du <= radius; ++du) {
        const int32_t q = range_.Index(u + du, v + dv);
        if (q < 0) continue;
        if (owner_[q] < 0) owner_[q] = id;
        a->pixels.push_back(q);
      }
    }
  }
  std::sort(a->pixels.begin(), a->pixels.end());
  a->pixels.erase(std::unique(a->pixels.begin(), a->pixels.end()), a->pixels.end());
}

std::vector<Detection> InstanceClaims::Detections() const {
  std::vector<Detection> out;
  for (const Accepted& a : accepted_) {
    if (a.replaced) continue;
    Detection det;
    det.X_SO = a.c.icp.X_SO;
    det.inlier_fraction = a.c.verification.inlier_fraction;
    det.visible_fraction = a.c.verification.visible_fraction;
    det.p_value = a.c.verification.p_value;
    det.explained_points = a.c.verification.explained;
    det.score = a.c.score;
    det.votes = a.c.votes;
    det.icp_rms_m = a.c.icp.rms_m;
    det.found_after_s = a.found_after_s;
    det.turn_over_lead = a.c.turn_over_lead;
    det.turn_alternatives_X_SO = a.c.turn_alternatives_X_SO;
    out.push_back(det);
  }
  std::stable_sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  return out;
}

int64_t InstanceClaims::UnclaimedPoints() const {
  int64_t unclaimed = 0;
  for (size_t i = 0; i < point_pixel_.size(); ++i) unclaimed += !Claimed(static_cast<int32_t>(i));
  return unclaimed;
}

}  // namespace binpick
