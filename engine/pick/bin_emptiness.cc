#include "engine/pick/bin_emptiness.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace binpick {

int64_t MinUnrecognizedPoints(const PartModel& model) {
  return std::max<int64_t>(1, static_cast<int64_t>(model.points_O().size() / 10));
}

std::optional<PickRejection> UnrecognizedSurface(int64_t unexplained_points, bool bin_known, const PartModel& model,
                                                 const std::string& part_name) {
  const int64_t min_unrecognized = MinUnrecognizedPoints(model);
  if (!bin_known || unexplained_points < min_unrecognized) return std::nullopt;
  PickRejection out;
  out.reason = PickRejectionReason::kUnrecognizedSurface;
  out.message = absl::StrCat(
      unexplained_points, " scene points in the bin above its floor (at least ", min_unrecognized,
      " = a tenth of the part's surface) but no ", part_name,
      " recognized: the bin is not empty (a part showing too little of itself, or a foreign object)");
  return out;
}

}  // namespace binpick
