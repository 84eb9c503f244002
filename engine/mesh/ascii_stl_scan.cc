#include "engine/mesh/ascii_stl_scan.h"

#include <algorithm>
#include <cstring>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/common/real_number_syntax.h"

namespace binpick {
namespace {

constexpr size_t kMaxNameBytes = 1024;  // assimp's MAXLEN

// The data as assimp sees it: a C string (reading past the end, or an embedded zero, gives '\0').
class Text {
 public:
  explicit Text(absl::string_view data) : data_(data) {}
  char at(size_t i) const { return i < data_.size() ? data_[i] : '\0'; }
  bool starts(size_t i, const char* word) const {
    for (size_t k = 0; word[k] != '\0'; ++k) {
      if (at(i + k) != word[k]) return false;
    }
    return true;
  }
  size_t size() const { return data_.size(); }

 private:
  absl::string_view data_;
};

bool IsLineEnd(char c) { return c == '\r' || c == '\n' || c == '\0' || c == '\f'; }
bool IsSpaceOrNewLine(char c) { return c == ' ' || c == '\t' || IsLineEnd(c); }
size_t SkipSpaces(const Text& t, size_t i) {
  while (t.at(i) == ' ' || t.at(i) == '\t') ++i;
  return i;
}
size_t SkipSpacesAndLineEnd(const Text& t, size_t i) {
  while (t.at(i) == ' ' || t.at(i) == '\t' || t.at(i) == '\r' || t.at(i) == '\n') ++i;
  return i;
}

// Three numbers separated by spaces or tabs (not line ends), from i; kNotARealNumber if one fails.
size_t TripleEnd(absl::string_view data, const Text& t, size_t i) {
  for (int k = 0; k < 3 && i != kNotARealNumber; ++k) i = RealNumberEnd(data, SkipSpaces(t, i));
  return i;
}

// assimp's IsAsciiSTL for the data from i on: not what IsBinarySTL calls binary (84 + 50 * count bytes, in
// uint32), then "solid" after spaces with more data after it.
bool StartsSolid(absl::string_view data, const Text& t, size_t i) {
  const size_t rest = data.size() - std::min(i, data.size());
  if (rest >= 84) {
    uint32_t facets = 0;
    std::memcpy(&facets, data.data() + i + 80, 4);
    if (static_cast<uint32_t>(84u + 50u * facets) == rest) return false;
  }
  i = SkipSpaces(t, i);
  return !IsLineEnd(t.at(i)) && i + 5 < t.size() && t.starts(i, "solid");
}

absl::Status Refuse(int64_t facet, const char* problem) {
  return absl::InvalidArgumentError(absl::StrCat("ASCII STL facet ", facet, ": ", problem));
}

}  // namespace

absl::StatusOr<int64_t> ScanAsciiStl(absl::string_view data) {
  const Text t(data);
  int64_t vertices = 0, facets = 0;
  size_t i = 0;
  while (StartsSolid(data, t, i)) {
    i = SkipSpaces(t, SkipSpaces(t, i) + 5);
    const size_t name = i;
    while (!IsSpaceOrNewLine(t.at(i))) ++i;
    if (i - name >= kMaxNameBytes) return absl::InvalidArgumentError("ASCII STL solid name is too long");
    int64_t positions = 0, normals = 0, corners = 3;
    for (;;) {
      i = SkipSpacesAndLineEnd(t, i);
      if (t.at(i) == '\0') break;  // assimp: unexpected EOF, no endsolid (warned, not thrown)
      if (t.starts(i, "facet") && IsSpaceOrNewLine(t.at(i + 5)) && t.at(i + 5) != '\0') {
        ++facets;
        corners = 0;
        i = SkipSpaces(t, i + 6);
        if (!t.starts(i, "normal")) continue;
        if (t.at(i + 6) == '\0') return Refuse(facets, "the data ends inside its normal");
        if ((i = TripleEnd(data, t, i + 7)) == kNotARealNumber) return Refuse(facets, "its normal is not three numbers");
        normals += 3;
      } else if (t.starts(i, "vertex") && IsSpaceOrNewLine(t.at(i + 6))) {
        if (corners >= 3) {
          ++i;  // assimp: "a facet with more than 3 vertices", skips one character
          continue;
        }
        if (t.at(i + 6) == '\0') return Refuse(facets, "the data ends inside a vertex");
        if ((i = TripleEnd(data, t, i + 7)) == kNotARealNumber) return Refuse(facets, "a vertex is not three numbers");
        ++positions;
        ++corners;
      } else if (t.starts(i, "endsolid")) {
        while (!IsLineEnd(t.at(++i))) {
        }
        i = SkipSpacesAndLineEnd(t, i);
        break;
      } else {
        while (!IsSpaceOrNewLine(t.at(++i))) {
        }
      }
    }
    if (positions % 3 != 0) return Refuse(facets, "the vertex count is not a multiple of 3");
    if (normals != positions) return Refuse(facets, "not every facet has a normal");
    vertices += positions;
  }
  return vertices;
}

}  // namespace binpick
