#pragma once
// The header of a PCD point cloud file, parsed before PCL's reader sees the file: PCL dereferences missing header
// fields, and it allocates WIDTH x HEIGHT x point size (or a binary_compressed file's stated uncompressed size)
// before it reads a single point. Stateless; thread-safe.

#include <cstdint>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"

namespace binpick {

enum class PcdData { kAscii, kBinary, kBinaryCompressed };

struct PcdHeader {
  int64_t fields = 0;       // entries of FIELDS (or COLUMNS)
  int64_t point_bytes = 0;  // sum over the fields of SIZE x COUNT: one point's bytes in PCL's memory
  int64_t values = 0;       // sum of COUNT (1 per field when COUNT is missing): numbers per point
  int64_t width = 0;
  int64_t height = 1;
  int64_t points = -1;      // POINTS, -1 when the header has no POINTS line
  PcdData data = PcdData::kAscii;
  size_t header_bytes = 0;  // offset of the body: just past the DATA line
};

// Parses `head` (the start of the file: the header is ASCII and short). The mandatory lines must be present and
// agree in their counts (FIELDS, SIZE, TYPE with one entry per field, COUNT if present, WIDTH, DATA
// ascii|binary|binary_compressed); sizes must be 1, 2, 4 or 8. InvalidArgument naming `what` otherwise.
absl::StatusOr<PcdHeader> ReadPcdHeader(absl::string_view head, absl::string_view what);

}  // namespace binpick
