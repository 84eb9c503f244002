#pragma once
// What a mesh file declares about its size, read before assimp parses it: assimp's loaders allocate what a header
// declares (an OFF or PLY count, a binary STL facet count, a glTF accessor count) and some of them read past the
// data or stop with an assertion when the body holds fewer records than declared. Stateless; thread-safe.

#include <cstdint>
#include <string_view>

#include "absl/status/statusor.h"
#include "engine/mesh/mesh_import.h"

namespace binpick {

struct DeclaredMeshSize {
  int64_t vertices = 0;   // upper bound of the vertices (or of any other record list) the importer will allocate
  int64_t triangles = 0;  // upper bound of the faces: declared faces, or triangles after fanning OBJ polygons
};

// Reads the declared counts: the facet count of a binary STL (told from ASCII exactly as assimp does), the OFF and
// PLY header counts, the largest glTF/GLB accessor "count"; an ASCII STL is read as assimp will read it
// (ScanAsciiStl) and an OBJ, which declares nothing, is bounded by a scan of its vertex and face lines. InvalidArgument naming the problem when a header is malformed, or when the
// body cannot hold the declared records (OFF and ASCII PLY: fewer lines than records; PLY: records walked and found
// truncated or with a negative or overlong list), when an ASCII STL has no endsolid (truncated), or when an OFF line
// is too long for assimp's 4 KiB line buffer.
absl::StatusOr<DeclaredMeshSize> ReadDeclaredMeshSize(std::string_view data, MeshFileFormat format);

}  // namespace binpick
