#include "engine/cloud/pcd_header.h"

#include <vector>

#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace binpick {
namespace {

// The numbers of a header line; false if one is not a non-negative integer.
bool ParseCounts(const std::vector<absl::string_view>& values, std::vector<int64_t>* out) {
  out->clear();
  for (absl::string_view v : values) {
    int64_t n = 0;
    if (!absl::SimpleAtoi(v, &n) || n < 0) return false;
    out->push_back(n);
  }
  return true;
}

// Fills the per-point figures from the SIZE and COUNT lines (COUNT may be missing: one value per field).
bool PointLayout(const std::vector<int64_t>& sizes, const std::vector<int64_t>& counts, PcdHeader* header) {
  header->point_bytes = 0;
  header->values = 0;
  for (size_t i = 0; i < sizes.size(); ++i) {
    if (sizes[i] != 1 && sizes[i] != 2 && sizes[i] != 4 && sizes[i] != 8) return false;
    const int64_t count = counts.empty() ? 1 : counts[i];
    if (count > (int64_t{1} << 20)) return false;
    header->point_bytes += sizes[i] * count;
    header->values += count;
  }
  return true;
}

}  // namespace

absl::StatusOr<PcdHeader> ReadPcdHeader(absl::string_view head, absl::string_view what) {
  PcdHeader header;
  std::vector<int64_t> sizes, counts, numbers;
  size_t types = 0;
  bool width = false, data = false, numbers_ok = true;
  size_t at = 0;
  while (at < head.size() && !data) {
    const size_t end = std::min(head.find('\n', at), head.size());
    const absl::string_view line = head.substr(at, end - at);
    at = end + 1;
    if (line.empty() || line[0] == '#') continue;
    std::vector<absl::string_view> words = absl::StrSplit(line, absl::ByAnyChar(" \t\r\v\f"), absl::SkipEmpty());
    if (words.empty()) words.push_back("");
    const absl::string_view key = words[0];
    const std::vector<absl::string_view> values(words.begin() + 1, words.end());
    if (key == "FIELDS" || key == "COLUMNS") {
      header.fields = static_cast<int64_t>(values.size());
    } else if (key == "SIZE") {
      numbers_ok &= ParseCounts(values, &sizes);
    } else if (key == "TYPE") {
      types = values.size();
    } else if (key == "COUNT") {
      numbers_ok &= ParseCounts(values, &counts);
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      numbers_ok &= ParseCounts(values, &numbers) && numbers.size() == 1;
      const int64_t n = numbers.empty() ? 0 : numbers[0];
      if (key == "WIDTH") {
        header.width = n;
        width = values.size() == 1;
      } else {
        (key == "HEIGHT" ? header.height : header.points) = n;
      }
    } else if (key == "DATA") {
      const absl::string_view last = values.empty() ? "" : values.back();
      data = values.size() == 1 && (last == "ascii" || last == "binary" || last == "binary_compressed");
      header.data = last == "binary" ? PcdData::kBinary
                                     : last == "binary_compressed" ? PcdData::kBinaryCompressed : PcdData::kAscii;
      if (!data) break;
    } else if (key != "VERSION" && key != "VIEWPOINT") {
      return absl::InvalidArgumentError(absl::StrCat(what, " has an unknown PCD header line \"", line.substr(0, 40),
                                                     "\"; it is not a PCD file"));
    }
  }
  const size_t fields = static_cast<size_t>(header.fields);
  if (fields == 0 || sizes.size() != fields || types != fields || (!counts.empty() && counts.size() != fields) ||
      !width || !data || !numbers_ok || !PointLayout(sizes, counts, &header)) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, " has no valid PCD header (needs FIELDS, SIZE, TYPE with one entry per field, WIDTH and DATA "
              "ascii|binary|binary_compressed)"));
  }
  header.header_bytes = std::min(at, head.size());
  return header;
}

}  // namespace binpick
