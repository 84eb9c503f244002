#include "engine/recognition3d/roi_containment.h"

namespace binpick {
namespace {

// `roi_S` grown by rel diameters on every side; an empty box without a ROI.
Eigen::AlignedBox3d Grown(const std::optional<Eigen::AlignedBox3d>& roi_S, double rel, double diameter_m) {
  const Eigen::Vector3d slack = Eigen::Vector3d::Constant(rel * diameter_m);
  return roi_S ? Eigen::AlignedBox3d(roi_S->min() - slack, roi_S->max() + slack) : Eigen::AlignedBox3d();
}

}  // namespace

RoiContainment::RoiContainment(const PartModel& model, const std::optional<Eigen::AlignedBox3d>& roi_S,
                               double containment_rel)
    : model_(model), active_(roi_S.has_value()),
      refined_S_(Grown(roi_S, containment_rel, model.diameter_m())),
      hypothesis_S_(Grown(roi_S, containment_rel + 0.05, model.diameter_m())) {}

bool RoiContainment::ContainsRefined(const Eigen::Isometry3d& X_SO) const {
  return !active_ || Inside(X_SO, refined_S_, 1);
}

bool RoiContainment::ContainsHypothesis(const Eigen::Isometry3d& X_SO) const {
  return !active_ || Inside(X_SO, hypothesis_S_, 8);
}

bool RoiContainment::Inside(const Eigen::Isometry3d& X_SO, const Eigen::AlignedBox3d& box_S, int stride) const {
  const auto& points_O = model_.refine_points_O();
  for (size_t k = 0; k < points_O.size(); k += stride) {
    if (!box_S.contains(X_SO * points_O[k].cast<double>())) return false;
  }
  return true;
}

}  // namespace binpick
