// Fuzz target: part and gripper meshes (ImportMesh, which the server runs on every uploaded mesh). Input: format
// byte (STL, OBJ, PLY, OFF, glTF, GLB in MeshFileFormat order), then the file. Limits 64 Ki triangles, 4 MiB.
#include "engine/mesh/mesh_import.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using binpick::MeshFileFormat;
  using binpick::fuzz::Require;
  binpick::fuzz::FuzzInput input(data, size);
  static const MeshFileFormat kFormats[] = {MeshFileFormat::kStl, MeshFileFormat::kObj,  MeshFileFormat::kPly,
                                            MeshFileFormat::kOff, MeshFileFormat::kGltf, MeshFileFormat::kGlb};
  const MeshFileFormat format = input.Pick(kFormats);
  binpick::MeshImportLimits limits;
  limits.max_triangles = 1 << 16;
  limits.max_bytes = 4 << 20;
  absl::StatusOr<binpick::TriangleMesh> mesh = binpick::ImportMesh(input.Rest(), format, 1e-3, limits);
  if (!mesh.ok()) return 0;
  Require(!mesh->triangles.empty() && static_cast<int64_t>(mesh->triangles.size()) <= limits.max_triangles);
  for (const auto& p : mesh->vertices) Require(p.allFinite());
  for (const auto& t : mesh->triangles) {
    for (int32_t i : t) Require(i >= 0 && i < static_cast<int32_t>(mesh->vertices.size()));
  }
  return 0;
}
