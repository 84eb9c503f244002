#pragma once
// Writes a TriangleMesh as a binary little-endian PLY file (float32 x, y, z vertices in metres, uchar-counted int32
// triangle lists), the bytes ImportMesh reads back with metres_per_unit 1. Stateless free function; thread-safe.

#include <string>

#include "engine/mesh/triangle_mesh.h"

namespace binpick {

std::string WritePlyMesh(const TriangleMesh& mesh);

}  // namespace binpick
