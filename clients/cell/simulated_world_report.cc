#include "clients/cell/simulated_world_report.h"

#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace binpick::cell {

std::string SimulatedBeltReport(const SyntheticBeltSource& belt) {
  return absl::StrCat("synthetic belt: ", belt.fed(), " fed, ", belt.delivered(), " delivered, ", belt.on_belt(),
                      " left on the belt, ", belt.waiting(), " not fed\n");
}

std::string SimulatedBinReport(const SyntheticBinSource& bin) {
  std::string report;
  int misses = 0;
  std::map<std::string, int> causes;
  for (const BinGraspEvent& e : bin.grasps()) {
    if (e.taken) continue;
    ++misses;
    const Eigen::Vector3d p_WT_mm = 1e3 * e.p_WT;
    if (e.outcome) {
      ++causes[GraspOutcomeName(*e.outcome)];
      absl::StrAppendFormat(&report, "synthetic bin: grasp at [%.1f, %.1f, %.1f] mm failed: %s (for instance %d): %s\n",
                            p_WT_mm.x(), p_WT_mm.y(), p_WT_mm.z(), GraspOutcomeName(*e.outcome), e.intended_instance,
                            e.detail);
    } else if (e.nearest_instance < 0) {
      absl::StrAppendFormat(&report, "synthetic bin: grasp at [%.1f, %.1f, %.1f] mm held nothing: the bin is empty\n",
                            p_WT_mm.x(), p_WT_mm.y(), p_WT_mm.z());
    } else {
      absl::StrAppendFormat(&report,
                            "synthetic bin: grasp at [%.1f, %.1f, %.1f] mm held nothing: nearest part (instance %d) "
                            "%.1f mm from the TCP\n",
                            p_WT_mm.x(), p_WT_mm.y(), p_WT_mm.z(), e.nearest_instance, 1e3 * e.distance_m);
    }
  }
  absl::StrAppendFormat(&report,
                        "synthetic bin: %d dropped, %d delivered, %d left in the bin (%d visible in the last scan); "
                        "%d gripper closes, %d held nothing; %d shakes, %d settling moves\n",
                        bin.dropped(), bin.delivered(), bin.in_bin(), bin.visible_in_last_frame(),
                        static_cast<int>(bin.grasps().size()), misses, bin.shakes(), bin.settled_moves());
  if (!causes.empty()) {
    std::string list;
    for (const auto& [cause, count] : causes) absl::StrAppend(&list, list.empty() ? "" : ", ", cause, " ", count);
    absl::StrAppend(&report, "synthetic bin: failed grasps by cause: ", list, "\n");
  }
  return report;
}

}  // namespace binpick::cell
