#include "engine/mesh/ply_mesh_writer.h"

#include <cstdint>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace binpick {
namespace {

template <typename T>
void AppendLittleEndian(T value, std::string* out) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // x86-64 and aarch64 Linux are little-endian
  out->append(bytes, sizeof(T));
}

}  // namespace

std::string WritePlyMesh(const TriangleMesh& mesh) {
  std::string out = absl::StrCat("ply\nformat binary_little_endian 1.0\nelement vertex ", mesh.vertices.size(),
                                 "\nproperty float x\nproperty float y\nproperty float z\nelement face ",
                                 mesh.triangles.size(), "\nproperty list uchar int vertex_indices\nend_header\n");
  out.reserve(out.size() + 12 * mesh.vertices.size() + 13 * mesh.triangles.size());
  for (const Eigen::Vector3d& v : mesh.vertices) {
    for (int k = 0; k < 3; ++k) AppendLittleEndian(static_cast<float>(v[k]), &out);
  }
  for (const auto& t : mesh.triangles) {
    AppendLittleEndian(static_cast<uint8_t>(3), &out);
    for (int k = 0; k < 3; ++k) AppendLittleEndian(static_cast<int32_t>(t[k]), &out);
  }
  return out;
}

}  // namespace binpick
