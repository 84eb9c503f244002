#include "clients/cell/grasp_choice.h"

#include <algorithm>

namespace binpick::cell {

const binpick::v1::Grasp* NextIndependentGrasp(const binpick::v1::PlanPicksResponse& reply,
                                               const std::vector<int>& picked_detections,
                                               const std::vector<const binpick::v1::Grasp*>& skipped) {
  for (const binpick::v1::Grasp& grasp : reply.grasps()) {
    if (std::find(skipped.begin(), skipped.end(), &grasp) != skipped.end()) continue;
    if (std::find(picked_detections.begin(), picked_detections.end(), grasp.detection_id()) !=
        picked_detections.end()) {
      continue;
    }
    const auto& independent_of = grasp.independent_of_detections();
    const bool independent = std::all_of(picked_detections.begin(), picked_detections.end(), [&](int d) {
      return std::find(independent_of.begin(), independent_of.end(), d) != independent_of.end();
    });
    if (independent) return &grasp;
  }
  return nullptr;
}

}  // namespace binpick::cell
