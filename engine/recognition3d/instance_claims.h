#pragma once
// InstanceClaims: the claim/replace protocol of the detector's search. Two instances cannot explain the same
// surface: an accepted instance claims the range image pixels of its explained points, dilated to the refine point
// spacing, and the scene points on claimed pixels are no longer references or hypotheses of the search. A candidate
// whose explained pixels are claimed beyond max_overlap is a duplicate, unless it explains the scene clearly better
// (replace_score_ratio times the score) than every instance it shares more than replace_min_share of its explained
// pixels with: then it replaces them (a part accepted first across the edge of two others gives way to one of them),
// and their pixels go to the other instances that claimed them too.
// Ownership: keeps references to the model, the range image and the params (all must outlive it); owns the
// accepted instances and the per-pixel owners. Thread-safety: not thread-safe (one search).

#include <cstdint>
#include <vector>

#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/instance_candidate.h"
#include "engine/recognition3d/part_detector.h"

namespace binpick {

class InstanceClaims {
 public:
  // scene_S: the search's points (metres, S); their pixels in `range` are looked up once.
  InstanceClaims(const PartModel& model, const SceneRangeImage& range, const PointCloud& scene_S,
                 const DetectionParams& params);

  // Whether scene point `scene_point` (an index into scene_S) lies on a pixel an accepted instance claimed.
  bool Claimed(int32_t scene_point) const {
    const int32_t px = point_pixel_[scene_point];
    return px >= 0 && owner_[px] >= 0;
  }
  // The overlap check of a candidate with verification v and score: false when it is a duplicate; otherwise true,
  // with *replaces set to the accepted instances it would displace (none when it overlaps little).
  bool Admit(const VerificationResult& v, double score, std::vector<int32_t>* replaces) const;
  // Accepts an admitted candidate, found found_after_s seconds into the call: releases the instances it replaces
  // and claims its explained surface.
  void Accept(InstanceCandidate candidate, double found_after_s);

  // Accepted instances not replaced since.
  int active() const { return active_; }
  // Accepted instances that a better overlapping pose replaced.
  int replaced() const { return replaced_; }
  // The active instances as detections, best score first.
  std::vector<Detection> Detections() const;
  // Scene points on no claimed pixel.
  int64_t UnclaimedPoints() const;

 private:
  struct Accepted {
    InstanceCandidate c;
    double found_after_s;
    std::vector<int32_t> pixels;  // claimed: the explained pixels dilated to the refine point spacing
    bool replaced = false;
  };
  // Marks instance k replaced and hands its pixels to the other active instances that claimed them too.
  void Release(int32_t k);
  // The explained pixels of `a`, dilated by the refine point spacing at the instance's depth, sorted; unowned ones
  // are given to instance `id`.
  void Claim(int32_t id, Accepted* a);

  const PartModel& model_;
  const SceneRangeImage& range_;
  const DetectionParams& params_;
  std::vector<int32_t> point_pixel_;  // range image pixel of each scene point, -1 = none
  std::vector<int32_t> owner_;        // per pixel: the accepted instance that claimed it first, -1 = none
  std::vector<Accepted> accepted_;
  int active_ = 0;
  int replaced_ = 0;
};

}  // namespace binpick
