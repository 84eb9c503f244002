#pragma once
// Imports triangle meshes from file bytes with assimp, converted once to metres.
// Stateless; thread-safe (each call has its own assimp importer).

#include <cstdint>
#include <string_view>

#include "absl/status/statusor.h"
#include "engine/common/stop_check.h"
#include "engine/mesh/triangle_mesh.h"

namespace binpick {

enum class MeshFileFormat { kStl, kObj, kPly, kOff, kGltf, kGlb };

// File extension assimp uses as a format hint ("stl", "obj", ...).
const char* MeshFileExtension(MeshFileFormat format);

struct MeshImportLimits {
  int64_t max_bytes = 256ll << 20;       // larger inputs: ResourceExhausted
  int64_t max_triangles = 5'000'000;     // more triangles: ResourceExhausted
};

// Parses `data` as `format`, scales vertices by `metres_per_unit` (1e-3 for millimetres) and bakes node
// transforms into the vertices, so the result is in the file's root frame, in metres.
// InvalidArgument with the reason for empty, unparsable, truncated, triangle-free, non-finite or degenerate meshes
// and face indices out of range; ResourceExhausted beyond `limits`, checked on the counts the file declares before
// assimp parses it. Only assimp's loader for `format` runs, and the data is the only file it can open: references
// to other files (an OBJ mtllib, a glTF buffer uri) are refused.
// `stop` is asked between the stages (size pre-check, assimp's parse, its post-processing, the conversion) and
// every 65536 vertices and faces of the conversion; its status ends the import (one assimp stage runs to its end).
absl::StatusOr<TriangleMesh> ImportMesh(std::string_view data, MeshFileFormat format, double metres_per_unit,
                                        const MeshImportLimits& limits = {}, const StopCheck& stop = {});

}  // namespace binpick
