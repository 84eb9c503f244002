#include "engine/common/real_number_syntax.h"

#include <cstdint>

#include "absl/strings/ascii.h"

namespace binpick {
namespace {

char At(absl::string_view text, size_t i) { return i < text.size() ? text[i] : '\0'; }
bool Digit(absl::string_view text, size_t i) { return At(text, i) >= '0' && At(text, i) <= '9'; }
bool StartsIgnoringCase(absl::string_view text, size_t i, absl::string_view word) {
  for (size_t k = 0; k < word.size(); ++k) {
    if (absl::ascii_tolower(static_cast<unsigned char>(At(text, i + k))) != word[k]) return false;
  }
  return true;
}

// assimp's strtoul10_64: the end of the digits at i; on uint64 overflow it returns without moving (i).
size_t UnsignedEnd(absl::string_view text, size_t i) {
  uint64_t value = 0;
  size_t k = i;
  for (; Digit(text, k); ++k) {
    const uint64_t next = value * 10 + static_cast<uint64_t>(At(text, k) - '0');
    if (next < value) return i;
    value = next;
  }
  return k;
}

}  // namespace

size_t RealNumberEnd(absl::string_view text, size_t i) {
  if (At(text, i) == '-' || At(text, i) == '+') ++i;
  if (StartsIgnoringCase(text, i, "nan")) return i + 3;
  if (StartsIgnoringCase(text, i, "inf")) return StartsIgnoringCase(text, i + 3, "inity") ? i + 8 : i + 3;
  const bool point = At(text, i) == '.' || At(text, i) == ',';
  if (!Digit(text, i) && !(point && Digit(text, i + 1))) return kNotARealNumber;
  if (!point) i = UnsignedEnd(text, i);
  if ((At(text, i) == '.' || At(text, i) == ',') && Digit(text, i + 1)) {
    for (++i; Digit(text, i);) ++i;
  } else if (At(text, i) == '.') {
    ++i;
  }
  if (At(text, i) == 'e' || At(text, i) == 'E') {
    ++i;
    if (At(text, i) == '-' || At(text, i) == '+') ++i;
    if (!Digit(text, i)) return kNotARealNumber;
    i = UnsignedEnd(text, i);
  }
  return i;
}

bool IsRealNumber(absl::string_view token) { return !token.empty() && RealNumberEnd(token, 0) == token.size(); }

}  // namespace binpick
