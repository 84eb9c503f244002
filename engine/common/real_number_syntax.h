#pragma once
// The syntax of a real number as assimp's text loaders read it (fast_atoreal_move in assimp 5.2): optional sign,
// then "nan", "inf"/"infinity" (any case), or digits with an optional '.' or ',' fraction and e/E exponent. Those
// loaders throw where this syntax fails, and an exception inside them leaks what they were building, so the mesh
// pre-checks refuse such text first. Stateless; thread-safe.

#include <cstddef>
#include <string>

#include "absl/strings/string_view.h"

namespace binpick {

inline constexpr size_t kNotARealNumber = std::string::npos;

// Where the number starting at `at` in `text` ends, reading as fast_atoreal_move does (text past its end, or an
// embedded zero, reads as '\0'); kNotARealNumber where fast_atoreal_move throws. Like assimp, digits beyond
// uint64 range are not consumed (the end is `at` then).
size_t RealNumberEnd(absl::string_view text, size_t at);

// True when all of `token` is one real number in that syntax.
bool IsRealNumber(absl::string_view token);

}  // namespace binpick
