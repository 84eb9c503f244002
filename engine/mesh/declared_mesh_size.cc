#include "engine/mesh/declared_mesh_size.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <limits>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "engine/common/ply_header.h"
#include "engine/common/real_number_syntax.h"
#include "engine/mesh/ascii_stl_scan.h"

namespace binpick {
namespace {

constexpr int64_t kSaturated = std::numeric_limits<int64_t>::max();
// assimp's GetNextLine copies a line into a 4096-byte buffer and writes its terminator one past the end when the
// line is longer (OFF and others), so no line may reach that length.
constexpr size_t kMaxLineBytes = 4095;
// What ends a line for assimp's text loaders (IsLineEnd): CR, LF, FF and NUL.
constexpr absl::string_view kLineEnds("\r\n\f\0", 4);

// The leading decimal digits of `token` as a number, saturating; -1 if it does not start with a digit.
int64_t LeadingNumber(absl::string_view token) {
  if (token.empty() || !absl::ascii_isdigit(static_cast<unsigned char>(token[0]))) return -1;
  int64_t value = 0;
  for (char c : token) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(c))) break;
    if (value > (kSaturated - 9) / 10) return kSaturated;
    value = 10 * value + (c - '0');
  }
  return value;
}

absl::StatusOr<DeclaredMeshSize> StlSize(absl::string_view data) {
  DeclaredMeshSize size;
  if (data.size() >= 84) {
    uint32_t facets = 0;
    std::memcpy(&facets, data.data() + 80, 4);  // little-endian, as the hosts binpick runs on
    // assimp calls the file binary when 84 + 50 * facets equals its size in uint32 arithmetic (wrapping), and then
    // allocates for `facets`; the same test here, with the count taken at its face value.
    if (static_cast<uint32_t>(84u + 50u * facets) == data.size()) {
      size.triangles = facets;
      size.vertices = 3 * int64_t{facets};
      return size;
    }
  }
  // ASCII: read as assimp will read it; "endsolid" closes the file (assimp imports a truncated one silently, as a
  // part with triangles missing).
  if (data.find("endsolid") == absl::string_view::npos) {
    return absl::InvalidArgumentError("STL data is neither binary (84 + 50 bytes a facet) nor a complete ASCII STL "
                                      "(no endsolid): it is truncated");
  }
  absl::StatusOr<int64_t> vertices = ScanAsciiStl(data);
  if (!vertices.ok()) return vertices.status();
  size.vertices = *vertices;
  size.triangles = *vertices / 3;
  return size;
}

// The vertex index of each corner of an OBJ f/l/p line ("7", "7/2", "7//3", "-1"): an integer, not 0, a negative
// one counting back from the `vertices_so_far`; the largest positive one raised into *max_index (checked against
// the whole file's vertices at its end: assimp resolves forward references). assimp's OBJ loader throws on an index
// out of range once the faces are built and leaks the mesh it was building when another group's mesh came first.
absl::Status CheckObjCorners(const std::vector<absl::string_view>& corners, int64_t element,
                             int64_t vertices_so_far, int64_t* max_index) {
  for (absl::string_view corner : corners) {
    int64_t index = 0;
    if (!absl::SimpleAtoi(corner.substr(0, corner.find('/')), &index) || index == 0 ||
        (index < 0 && -index > vertices_so_far)) {
      return absl::InvalidArgumentError(absl::StrCat("OBJ element ", element, " (f, l or p) has corner '", corner,
                                                     "', not the index of a vertex (", vertices_so_far,
                                                     " defined before it)"));
    }
    *max_index = std::max(*max_index, index);
  }
  return absl::OkStatus();
}

// The numbers of OBJ vertex `number` (a `v` line's tokens) as assimp reads them: its OBJ loader keeps a vertex of
// 3 numbers (x y z), 4 (homogeneous: x y z w; it throws on w == 0) or 6 (x y z and a colour) and silently drops a
// `v` line with any other count, so every later index would name the wrong vertex (and one past the end makes it
// throw, leaking the mesh it was building: tests/fuzz/corpus/mesh_import/regression_leak_obj_vertex_numbers.obj).
// It throws on a malformed number ("3.5-59") too, and drops a number that starts with the point (".5", not "-.5").
absl::Status CheckObjVertex(const std::vector<absl::string_view>& tokens, int64_t number) {
  for (absl::string_view token : tokens) {
    if (!IsRealNumber(token) || token[0] == '.' || token[0] == ',') {
      return absl::InvalidArgumentError(absl::StrCat("OBJ vertex ", number, " has '", token, "', not a number"));
    }
  }
  if (tokens.size() != 3 && tokens.size() != 4 && tokens.size() != 6) {
    return absl::InvalidArgumentError(absl::StrCat("OBJ vertex ", number, " has ", tokens.size(),
                                                   " numbers; a vertex needs 3 (x y z), 4 (x y z w) or 6 (x y z r g "
                                                   "b)"));
  }
  double w = 1;
  if (tokens.size() == 4 && (!absl::SimpleAtod(tokens[3], &w) || w == 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("OBJ vertex ", number, " has the homogeneous weight '", tokens[3], "'; it must not be 0"));
  }
  return absl::OkStatus();
}

absl::StatusOr<DeclaredMeshSize> ObjSize(absl::string_view data) {
  // assimp joins a line that ends in a backslash with the next one; the scan below reads lines as they stand.
  for (size_t at = data.find('\\'); at != absl::string_view::npos; at = data.find('\\', at + 1)) {
    if (at + 1 == data.size() || absl::StrContains(kLineEnds, data[at + 1])) {
      return absl::InvalidArgumentError("OBJ data has a line ending in a backslash (a continued line); join it");
    }
  }
  DeclaredMeshSize size;
  int64_t elements = 0, max_index = 0;
  // assimp's OBJ loader takes a line's statement from its first byte as the line stands (a line that starts with a
  // blank is skipped): `v` followed by a blank is a vertex, and any line starting with f, l or p is an element
  // whose corners follow its first word ("fxml 7 8 9" is a face). Read otherwise, the counts differ from assimp's
  // and an index in range here is out of range there, which makes it throw and leak the mesh it was building
  // (tests/fuzz/corpus/mesh_import/regression_leak_obj_face_statement.obj, ..._indented_vertex.obj).
  for (absl::string_view line : absl::StrSplit(data, absl::ByAnyChar(kLineEnds))) {
    const size_t first_word_end = std::min(line.size(), line.find_first_of(" \t"));
    const std::vector<absl::string_view> tokens = absl::StrSplit(line.substr(first_word_end),
                                                                absl::ByAnyChar(" \t"), absl::SkipEmpty());
    if (line.substr(0, first_word_end) == "cstype") {
      // assimp skips everything up to the next `end`; a vertex inside would be counted here and not there
      return absl::InvalidArgumentError("OBJ free-form geometry (cstype) is not supported: export the part as a "
                                        "polygon mesh");
    }
    if (absl::StartsWith(line, "v ") || absl::StartsWith(line, "v\t")) {
      if (absl::Status s = CheckObjVertex(tokens, ++size.vertices); !s.ok()) return s;
    } else if (!line.empty() && (line[0] == 'f' || line[0] == 'l' || line[0] == 'p')) {
      if (absl::Status s = CheckObjCorners(tokens, ++elements, size.vertices, &max_index); !s.ok()) return s;
      // a polygon of n corners becomes n - 2 triangles
      if (line[0] == 'f') size.triangles += std::max<int64_t>(1, static_cast<int64_t>(tokens.size()) - 2);
    }
  }
  if (max_index > size.vertices) {
    return absl::InvalidArgumentError(absl::StrCat("OBJ refers to vertex ", max_index, " but defines ",
                                                   size.vertices, " vertices"));
  }
  return size;
}

// OFF header as assimp reads it: an optional [ST][C][N][4][n]OFF keyword (then a dimension after 'n'), the vertex
// count, the face count; '#' starts a comment. Then one line a vertex and one a face; the line holding the counts
// is counted too (assimp reads what follows the counts on it as the first vertex line), so one missing line can
// pass here and ends as a face without indices, which aiProcess_ValidateDataStructure refuses.
absl::StatusOr<DeclaredMeshSize> OffSize(absl::string_view data) {
  std::vector<absl::string_view> lines = absl::StrSplit(data, absl::ByAnyChar(kLineEnds));
  std::vector<absl::string_view> tokens;
  size_t counts_line = 0;
  for (size_t i = 0; i < lines.size() && tokens.size() < 4; ++i) {
    if (lines[i].size() > kMaxLineBytes) {
      return absl::InvalidArgumentError(absl::StrCat("OFF data has a line longer than ", kMaxLineBytes, " bytes"));
    }
    for (absl::string_view token : absl::StrSplit(lines[i].substr(0, lines[i].find('#')), absl::ByAnyChar(" \t"),
                                                   absl::SkipEmpty())) {
      tokens.push_back(token);
    }
    counts_line = i;
  }
  size_t next = 0;
  if (!tokens.empty() && absl::EndsWith(tokens[0], "OFF")) {
    next = absl::StrContains(tokens[0], 'n') ? 2 : 1;  // nOFF: a dimension follows
  }
  if (tokens.size() < next + 2 || LeadingNumber(tokens[next]) < 0 || LeadingNumber(tokens[next + 1]) < 0) {
    return absl::InvalidArgumentError("OFF header is invalid: it needs OFF, the vertex count and the face count");
  }
  DeclaredMeshSize size;
  size.vertices = LeadingNumber(tokens[next]);
  size.triangles = LeadingNumber(tokens[next + 1]);
  int64_t records = 0;
  for (size_t i = counts_line; i < lines.size(); ++i) {
    if (lines[i].size() > kMaxLineBytes) {
      return absl::InvalidArgumentError(absl::StrCat("OFF data has a line longer than ", kMaxLineBytes, " bytes"));
    }
    if (lines[i].find_first_not_of(" \t") != absl::string_view::npos) ++records;
  }
  if (size.vertices > records - size.triangles) {
    return absl::InvalidArgumentError(absl::StrCat("OFF header declares ", size.vertices, " vertices and ",
                                                   size.triangles, " faces but the file has only ", records,
                                                   " lines for them: it is truncated"));
  }
  return size;
}

absl::StatusOr<DeclaredMeshSize> PlySize(absl::string_view data) {
  absl::StatusOr<PlyHeader> header = ReadPlyHeader(data);
  if (!header.ok()) return header.status();
  const absl::string_view body = data.substr(header->header_bytes);
  if (MinimumPlyBodyBytes(*header) > static_cast<int64_t>(body.size())) {
    return absl::InvalidArgumentError("PLY header declares more records than its data can hold: it is truncated");
  }
  if (absl::Status s = CheckPlyBody(*header, body); !s.ok()) return s;
  DeclaredMeshSize size;
  for (const PlyElement& element : header->elements) {
    if (element.name == "face" || element.name == "tristrips") size.triangles += element.count;
    size.vertices = std::max(size.vertices, element.count);  // assimp keeps every record of other elements too
  }
  return size;
}

// glTF JSON or GLB: the largest accessor "count" bounds what the importer allocates for vertices and indices.
// Also: assimp's glTF base64 decoder allocates the buffer, then throws on a byte >= 0x80 and leaks it; so every
// "...;base64," data URI must hold base64 characters only (and "\/", JSON's escaped slash) up to its closing quote.
// And a GLB's JSON and BIN chunks must fit in the file: assimp allocates the length they state.
absl::StatusOr<DeclaredMeshSize> GltfSize(absl::string_view data) {
  if (data.size() >= 12 && data.substr(0, 4) == "glTF") {
    const auto u32 = [&data](size_t at) {
      uint32_t v = 0;
      for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(data[at + i]);
      return uint64_t{v};
    };
    uint64_t at = 12;
    for (int chunk = 0; chunk < 2 && at + 8 <= data.size(); ++chunk) {
      const uint64_t length = u32(at);
      if (length > data.size() - at - 8) {
        return absl::InvalidArgumentError(absl::StrCat("GLB chunk ", chunk, " declares ", length,
                                                       " bytes; the file has ", data.size() - at - 8, " after it"));
      }
      at += 8 + ((length + 3) & ~uint64_t{3});
    }
  }
  constexpr absl::string_view kBase64 = ";base64,";
  for (size_t at = data.find(kBase64); at != absl::string_view::npos; at = data.find(kBase64, at + 1)) {
    for (size_t i = at + kBase64.size(); i < data.size() && data[i] != '"'; ++i) {
      const unsigned char c = static_cast<unsigned char>(data[i]);
      if (c == '\\' && i + 1 < data.size() && data[i + 1] == '/') {
        ++i;
        continue;
      }
      if (!(absl::ascii_isalnum(c) || c == '+' || c == '/' || c == '=')) {
        return absl::InvalidArgumentError(absl::StrCat("a base64 data URI holds the byte ", static_cast<int>(c),
                                                       ", not base64"));
      }
    }
  }
  int64_t largest = 0;
  constexpr absl::string_view kKey = "\"count\"";
  for (size_t at = data.find(kKey); at != absl::string_view::npos; at = data.find(kKey, at + kKey.size())) {
    size_t value = data.find_first_not_of(" \t\r\n", at + kKey.size());
    if (value == absl::string_view::npos || data[value] != ':') continue;
    value = data.find_first_not_of(" \t\r\n", value + 1);
    if (value == absl::string_view::npos) continue;
    largest = std::max(largest, LeadingNumber(data.substr(value, 24)));
  }
  DeclaredMeshSize size;
  size.vertices = largest;
  size.triangles = largest / 3;
  return size;
}

}  // namespace

absl::StatusOr<DeclaredMeshSize> ReadDeclaredMeshSize(std::string_view bytes, MeshFileFormat format) {
  const absl::string_view data(bytes.data(), bytes.size());
  switch (format) {
    case MeshFileFormat::kStl: return StlSize(data);
    case MeshFileFormat::kObj: return ObjSize(data);
    case MeshFileFormat::kOff: return OffSize(data);
    case MeshFileFormat::kPly: return PlySize(data);
    case MeshFileFormat::kGltf:
    case MeshFileFormat::kGlb: return GltfSize(data);
  }
  return absl::InvalidArgumentError("unknown mesh format");
}

}  // namespace binpick
