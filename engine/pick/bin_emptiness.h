#pragma once
// Bin emptiness: "no part recognized" is not "the bin is empty". With no detection in a known bin, scene surface
// the search looked at (inside the bin, off its floor and walls) that no detection explains means something lies
// there: a part showing too little of itself, or a foreign object. At least a tenth of the part's model points'
// worth of such points make the pick NOT_PICKABLE with an UNRECOGNIZED_SURFACE rejection instead of NO_PARTS.
// Free functions; thread-safe.

#include <cstdint>
#include <optional>
#include <string>

#include "engine/pick/pick_result.h"
#include "engine/recognition3d/part_model.h"

namespace binpick {

// Unexplained scene points from which the bin counts as not empty: a tenth of the model's points, at least 1.
int64_t MinUnrecognizedPoints(const PartModel& model);

// The UNRECOGNIZED_SURFACE rejection of a search that found no instance of part `part_name` and left
// `unexplained_points` unexplained, when the bin is known (bin_known) and they are at least
// MinUnrecognizedPoints(model); unset otherwise (the bin is empty, or without a bin nothing tells bin from clutter).
std::optional<PickRejection> UnrecognizedSurface(int64_t unexplained_points, bool bin_known, const PartModel& model,
                                                 const std::string& part_name);

}  // namespace binpick
