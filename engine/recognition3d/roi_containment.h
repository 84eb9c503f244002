#pragma once
// RoiContainment: the detector's bin knowledge that an instance lies inside the search box roi_S. A refined pose
// must keep every refine point within roi_containment_rel (of the diameter) of the box; a raw hypothesis, whose
// rotation is good to a voting bin of 12 degrees (about a tenth of the diameter at the part's far end), is held to
// a box 0.05 diameters looser and checked on every 8th refine point. This separates a part lying on the floor from
// one "sunk" flush into it, which no test on one view can (a planar face matches the floor perfectly).
// Without a box every pose is contained. Ownership: keeps a reference to the model. Thread-safety: immutable.

#include <optional>

#include <Eigen/Geometry>

#include "engine/recognition3d/part_model.h"

namespace binpick {

class RoiContainment {
 public:
  // roi_S: the search box in S (metres), unset = none; containment_rel: the slack of refined poses, of the diameter.
  RoiContainment(const PartModel& model, const std::optional<Eigen::AlignedBox3d>& roi_S, double containment_rel);

  // Whether a box is set (otherwise both tests pass).
  bool active() const { return active_; }
  // A refined pose X_SO: every refine point inside the box grown by containment_rel.
  bool ContainsRefined(const Eigen::Isometry3d& X_SO) const;
  // A raw hypothesis X_SO: every 8th refine point inside the box grown by containment_rel + 0.05.
  bool ContainsHypothesis(const Eigen::Isometry3d& X_SO) const;

 private:
  bool Inside(const Eigen::Isometry3d& X_SO, const Eigen::AlignedBox3d& box_S, int stride) const;

  const PartModel& model_;
  bool active_;
  Eigen::AlignedBox3d refined_S_, hypothesis_S_;
};

}  // namespace binpick
