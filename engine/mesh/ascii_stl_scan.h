#pragma once
// Reads an ASCII STL the way assimp 5.2's STL loader does, character for character, without storing anything, to
// find what that loader would throw on: an exception inside it leaks the meshes and nodes it is building (found by
// the mesh_import fuzz target), so such files are refused before assimp sees them. Stateless; thread-safe.

#include <cstdint>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace binpick {

// The number of vertices the loader would read from `data` (one or more "solid ... endsolid" blocks), or
// InvalidArgument naming what it would throw on: a solid name of 1024 bytes or more, a number it cannot parse (a
// token that is not [+-] digits [.digits] [e[+-]digits], nan or inf, or numbers split across lines), a facet or
// vertex cut off by the end of the data, a vertex count that is not a multiple of 3, or facets without normals.
absl::StatusOr<int64_t> ScanAsciiStl(absl::string_view data);

}  // namespace binpick
