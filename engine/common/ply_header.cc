#include "engine/common/ply_header.h"

#include <algorithm>
#include <limits>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "engine/common/real_number_syntax.h"

namespace binpick {
namespace {

// Byte size of a PLY scalar type name (both the classic and the sized spellings), 0 if unknown.
int TypeBytes(absl::string_view type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" ||
      type == "float32") {
    return 4;
  }
  if (type == "double" || type == "float64") return 8;
  return 0;
}

absl::StatusOr<PlyProperty> ParseProperty(const std::vector<absl::string_view>& words) {
  PlyProperty property;
  const bool list = words.size() == 5 && words[1] == "list";
  if (!list && words.size() != 3) {
    return absl::InvalidArgumentError("PLY header has a malformed property line");
  }
  property.name = std::string(words.back());
  const absl::string_view value_type = words[words.size() - 2];
  property.value_bytes = TypeBytes(value_type);
  property.value_float = value_type == "float" || value_type == "float32" || value_type == "double" ||
                         value_type == "float64";
  if (list) {
    const absl::string_view count_type = words[2];
    property.list_count_bytes = TypeBytes(count_type);
    property.list_count_signed = count_type == "char" || count_type == "int8" || count_type == "short" ||
                                 count_type == "int16" || count_type == "int" || count_type == "int32";
    property.list_count_integer = count_type != "float" && count_type != "float32" && count_type != "double" &&
                                  count_type != "float64";
  }
  if (property.value_bytes == 0 || (list && property.list_count_bytes == 0)) {
    return absl::InvalidArgumentError(absl::StrCat("PLY header property \"", property.name.substr(0, 40),
                                                   "\" has an unknown type"));
  }
  return property;
}

absl::Status ParseFormat(const std::vector<absl::string_view>& words, PlyHeader* header) {
  if (words.size() != 3) return absl::InvalidArgumentError("PLY header has a malformed format line");
  if (words[1] == "ascii") {
    header->format = PlyFormat::kAscii;
  } else if (words[1] == "binary_little_endian") {
    header->format = PlyFormat::kBinaryLittleEndian;
  } else if (words[1] == "binary_big_endian") {
    header->format = PlyFormat::kBinaryBigEndian;
  } else {
    return absl::InvalidArgumentError("PLY header names an unknown format (ascii, binary_little_endian or "
                                      "binary_big_endian)");
  }
  return absl::OkStatus();
}

// a * b + c, saturating at INT64_MAX (all arguments >= 0).
int64_t SaturatingMulAdd(int64_t a, int64_t b, int64_t c) {
  constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
  if (b != 0 && a > (kMax - c) / b) return kMax;
  return a * b + c;
}

// The list length stored in `bytes` (1, 2 or 4 bytes of `property`'s length type, in the file's byte order).
int64_t ListLength(absl::string_view bytes, const PlyProperty& property, bool big_endian) {
  uint64_t value = 0;
  const int n = property.list_count_bytes;
  for (int i = 0; i < n; ++i) {
    const auto byte = static_cast<uint8_t>(bytes[big_endian ? i : n - 1 - i]);
    value = (value << 8) | byte;
  }
  if (property.list_count_signed && n < 8 && (value >> (8 * n - 1)) != 0) return -1;  // negative
  return static_cast<int64_t>(value);
}

absl::Status BadRecord(const PlyElement& element, int64_t index, absl::string_view problem) {
  return absl::InvalidArgumentError(absl::StrCat("PLY ", element.name.substr(0, 40), " record ", index, " ", problem));
}

absl::Status CheckBinaryBody(const PlyHeader& header, absl::string_view body) {
  const bool big_endian = header.format == PlyFormat::kBinaryBigEndian;
  size_t at = 0;
  for (const PlyElement& element : header.elements) {
    int64_t fixed_bytes = 0;
    bool has_list = false;
    for (const PlyProperty& property : element.properties) {
      has_list |= property.list_count_bytes > 0;
      fixed_bytes += property.value_bytes;
    }
    if (!has_list) {  // scalar records: one multiplication (MinimumPlyBodyBytes bounded the product)
      const int64_t bytes = SaturatingMulAdd(element.count, fixed_bytes, 0);
      if (bytes > static_cast<int64_t>(body.size() - at)) return BadRecord(element, 0, "is past the end of the data");
      at += static_cast<size_t>(bytes);
      continue;
    }
    for (int64_t i = 0; i < element.count; ++i) {
      for (const PlyProperty& property : element.properties) {
        if (property.list_count_bytes == 0) {
          if (body.size() - at < static_cast<size_t>(property.value_bytes)) {
            return BadRecord(element, i, "is past the end of the data");
          }
          at += static_cast<size_t>(property.value_bytes);
          continue;
        }
        if (!property.list_count_integer) return BadRecord(element, i, "has a list with a non-integer length type");
        if (body.size() - at < static_cast<size_t>(property.list_count_bytes)) {
          return BadRecord(element, i, "is past the end of the data");
        }
        const int64_t length = ListLength(body.substr(at), property, big_endian);
        at += static_cast<size_t>(property.list_count_bytes);
        if (length < 0) return BadRecord(element, i, "has a list of negative length");
        if (length > static_cast<int64_t>((body.size() - at) / static_cast<size_t>(property.value_bytes))) {
          return BadRecord(element, i, "has a list longer than the rest of the data");
        }
        at += static_cast<size_t>(length) * static_cast<size_t>(property.value_bytes);
      }
    }
  }
  return absl::OkStatus();
}

// An ASCII value of `property`'s type: a real number as assimp reads it, or an integer.
bool IsValue(absl::string_view token, const PlyProperty& property) {
  if (property.value_float) return IsRealNumber(token);
  if (!token.empty() && (token[0] == '-' || token[0] == '+')) token.remove_prefix(1);
  return !token.empty() && token.find_first_not_of("0123456789") == absl::string_view::npos;
}

// The next record's line from `*at` on, split as assimp's line reader splits it: blank lines before the first record
// are skipped; after that a line end right after a record's (the blank line of "\n\n", the line feed of "\r\n") is
// skipped through the next line feed, and any other blank line is a record of its own, without values. False at
// the end of `body`.
bool NextAsciiRecord(absl::string_view body, bool first, size_t* at, absl::string_view* line) {
  if (first) {
    *at = std::min(body.find_first_not_of(" \t\v\r\n"), body.size());
  } else if (*at < body.size() && (body[*at] == '\r' || body[*at] == '\n')) {
    *at = std::min(body.find('\n', *at), body.size()) + 1;
  }
  if (*at >= body.size()) return false;
  const size_t end = std::min(body.find_first_of("\r\n", *at), body.size());
  *line = body.substr(*at, end - *at);
  *at = end + 1;
  return true;
}

// assimp's text reader ends a line at NUL and form feed too and at a lone carriage return, and then skips to the
// next line feed, so such a byte in ASCII PLY data would split or join records differently from the scan here
// (libFuzzer's leak of session 12: tests/fuzz/corpus/mesh_import/regression_leak_ply_nul_inside_a_record.ply).
absl::Status CheckAsciiLineEnds(absl::string_view text, absl::string_view where) {
  for (size_t at = text.find_first_of(absl::string_view("\r\f\0", 3)); at != absl::string_view::npos;
       at = text.find_first_of(absl::string_view("\r\f\0", 3), at + 1)) {
    if (text[at] == '\r' && at + 1 < text.size() && text[at + 1] == '\n') continue;
    return absl::InvalidArgumentError(absl::StrCat("PLY ", where, " holds a ",
                                                   text[at] == '\r'   ? "carriage return without a line feed"
                                                   : text[at] == '\f' ? "form feed"
                                                                      : "NUL byte",
                                                   " at byte ", at, " (a line end for the importer)"));
  }
  return absl::OkStatus();
}

absl::Status CheckAsciiBody(const PlyHeader& header, absl::string_view body) {
  if (absl::Status s = CheckAsciiLineEnds(body, "ASCII data"); !s.ok()) return s;
  size_t at = 0;
  absl::string_view line;
  bool first = true;
  for (const PlyElement& element : header.elements) {
    for (int64_t i = 0; i < element.count; ++i) {
      if (!NextAsciiRecord(body, first, &at, &line)) {
        return BadRecord(element, i, "is missing: the data ends before it");
      }
      first = false;
      const std::vector<absl::string_view> tokens = absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
      size_t next = 0;
      for (const PlyProperty& property : element.properties) {
        if (next >= tokens.size()) return BadRecord(element, i, "has fewer values than its properties");
        int64_t length = 1;
        if (property.list_count_bytes > 0) {
          if (!property.list_count_integer || !absl::SimpleAtoi(tokens[next], &length) || length < 0) {
            return BadRecord(element, i, "has a list length that is not a non-negative integer");
          }
          ++next;
        }
        if (length > static_cast<int64_t>(tokens.size() - next)) {
          return BadRecord(element, i, "has fewer values than its properties");
        }
        for (size_t end = next + static_cast<size_t>(length); next < end; ++next) {
          if (!IsValue(tokens[next], property)) return BadRecord(element, i, "has a value that is not a number");
        }
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PlyHeader> ReadPlyHeader(absl::string_view bytes) {
  PlyHeader header;
  bool have_format = false;
  size_t at = 0;
  for (int line_number = 0;; ++line_number) {
    const size_t end = bytes.find('\n', at);
    if (end == absl::string_view::npos) {
      return absl::InvalidArgumentError("PLY header has no end_header line");
    }
    absl::string_view line = absl::StripSuffix(bytes.substr(at, end - at), "\r");
    at = end + 1;
    if (absl::Status s = CheckAsciiLineEnds(line, "header"); !s.ok()) return s;
    const std::vector<absl::string_view> words = absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipWhitespace());
    const absl::string_view key = words.empty() ? absl::string_view() : words[0];
    if (line_number == 0) {
      if (words.size() != 1 || !absl::EqualsIgnoreCase(key, "ply")) {
        return absl::InvalidArgumentError("PLY data does not start with a \"ply\" line");
      }
    } else if (key == "end_header") {
      break;
    } else if (key == "comment" || key == "obj_info") {
      continue;
    } else if (key == "format") {
      // assimp (and the PLY format) read the format from the line after "ply" and skip any later format line as
      // unknown, so a second one would make this check read the body in another format than the importer does
      // (libFuzzer's leak of session 11: tests/fuzz/corpus/mesh_import/regression_leak_ply_second_format.ply)
      if (line_number != 1) {
        return absl::InvalidArgumentError("PLY header has its format line elsewhere than right after \"ply\" (or "
                                          "twice)");
      }
      if (absl::Status s = ParseFormat(words, &header); !s.ok()) return s;
      have_format = true;
    } else if (key == "element") {
      PlyElement element;
      if (words.size() != 3 || !absl::SimpleAtoi(words[2], &element.count) || element.count < 0) {
        return absl::InvalidArgumentError("PLY header has a malformed element line (element NAME COUNT)");
      }
      element.name = std::string(words[1]);
      header.elements.push_back(std::move(element));
    } else if (key == "property") {
      if (header.elements.empty()) return absl::InvalidArgumentError("PLY header has a property before an element");
      absl::StatusOr<PlyProperty> property = ParseProperty(words);
      if (!property.ok()) return property.status();
      header.elements.back().properties.push_back(std::move(*property));
    } else {
      return absl::InvalidArgumentError(absl::StrCat("PLY header has an unknown line \"", line.substr(0, 40), "\""));
    }
  }
  if (!have_format) return absl::InvalidArgumentError("PLY header has no format line");
  header.header_bytes = at;
  return header;
}

const PlyElement* FindPlyElement(const PlyHeader& header, absl::string_view name) {
  for (const PlyElement& element : header.elements) {
    if (element.name == name) return &element;
  }
  return nullptr;
}

int64_t MinimumPlyBodyBytes(const PlyHeader& header) {
  int64_t total = 0;
  for (const PlyElement& element : header.elements) {
    int64_t record = 0;
    for (const PlyProperty& property : element.properties) {
      if (header.format == PlyFormat::kAscii) {
        record += 1;
      } else {
        record += property.list_count_bytes > 0 ? property.list_count_bytes : property.value_bytes;
      }
    }
    total = SaturatingMulAdd(element.count, std::max<int64_t>(record, 1), total);
  }
  return total;
}

absl::Status CheckPlyBody(const PlyHeader& header, absl::string_view body) {
  return header.format == PlyFormat::kAscii ? CheckAsciiBody(header, body) : CheckBinaryBody(header, body);
}

}  // namespace binpick
