#pragma once
// The header of a PLY file (point clouds and meshes), parsed on its own so that the cloud and mesh readers can check
// the declared element counts against their limits and the body size before PCL or assimp allocate for them.
// Stateless; thread-safe.

#include <cstdint>
#include <string>
#include "absl/strings/string_view.h"
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace binpick {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyProperty {
  std::string name;
  int value_bytes = 0;       // size of the scalar, or of each list entry
  bool value_float = false;  // the scalar or list entries are float/double (else integers)
  int list_count_bytes = 0;  // size of a list's length prefix; 0 for a scalar property
  bool list_count_signed = false;   // the length prefix is char/short/int (a negative length is malformed)
  bool list_count_integer = true;   // false for a float/double length prefix (malformed)
};

struct PlyElement {
  std::string name;          // "vertex", "face", ...
  int64_t count = 0;         // records declared
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;  // in file order
  size_t header_bytes = 0;           // offset of the body: just past the "end_header" line
};

// Parses "ply", "format", "comment"/"obj_info", "element", "property" lines up to "end_header". InvalidArgument
// for a missing magic or end_header, an unknown keyword or type, a property before any element, or a count that is
// not a non-negative integer.
absl::StatusOr<PlyHeader> ReadPlyHeader(absl::string_view bytes);

// The declared element named `name`, or nullptr.
const PlyElement* FindPlyElement(const PlyHeader& header, absl::string_view name);

// A lower bound of the body size the declared records need (saturating at INT64_MAX): binary records need their
// scalars and list length prefixes, ASCII records one byte per property; every record needs at least one byte.
// A body shorter than this cannot hold the declared records, whatever the readers would allocate for them.
int64_t MinimumPlyBodyBytes(const PlyHeader& header);

// Walks `body` (the bytes after the header) record by record without storing anything: binary records must fit in
// the body, ASCII records (one line each, as assimp reads them) must hold their properties as space- or
// tab-separated numbers of their type (IsRealNumber for float/double, [+-]digits for integers), and list lengths
// must be non-negative integers that fit. InvalidArgument naming the first bad record; O(body size) when the body is at
// least MinimumPlyBodyBytes long (check that first).
absl::Status CheckPlyBody(const PlyHeader& header, absl::string_view body);

}  // namespace binpick
