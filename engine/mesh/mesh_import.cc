#include "engine/mesh/mesh_import.h"

#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <assimp/BaseImporter.h>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "engine/mesh/declared_mesh_size.h"
#include "engine/mesh/upload_only_io_system.h"

namespace binpick {

const char* MeshFileExtension(MeshFileFormat format) {
  switch (format) {
    case MeshFileFormat::kStl: return "stl";
    case MeshFileFormat::kObj: return "obj";
    case MeshFileFormat::kPly: return "ply";
    case MeshFileFormat::kOff: return "off";
    case MeshFileFormat::kGltf: return "gltf";
    case MeshFileFormat::kGlb: return "glb";
  }
  return "";
}

namespace {

// Unregisters every assimp importer that does not claim `ext`: when the loader for the declared format refuses the
// data, assimp would otherwise guess the format with its other ~50 loaders. Returns the removed importers (the
// Importer no longer owns them).
std::vector<std::unique_ptr<Assimp::BaseImporter>> KeepOnlyImportersFor(Assimp::Importer* importer,
                                                                        const char* ext) {
  std::vector<std::unique_ptr<Assimp::BaseImporter>> removed;
  for (size_t i = importer->GetImporterCount(); i-- > 0;) {
    Assimp::BaseImporter* candidate = importer->GetImporter(i);
    std::set<std::string> extensions;
    candidate->GetExtensionList(extensions);
    if (extensions.count(ext) == 0 && importer->UnregisterLoader(candidate) == AI_SUCCESS) {
      removed.emplace_back(candidate);
    }
  }
  return removed;
}

// The declared counts against the limits, before assimp allocates for them.
absl::Status CheckDeclaredSize(std::string_view data, MeshFileFormat format, const MeshImportLimits& limits) {
  const char* ext = MeshFileExtension(format);
  absl::StatusOr<DeclaredMeshSize> declared = ReadDeclaredMeshSize(data, format);
  if (!declared.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("mesh is not a readable ", ext, " file: ",
                                                   declared.status().message()));
  }
  if (declared->triangles > limits.max_triangles || declared->vertices / 3 > limits.max_triangles) {
    return absl::ResourceExhaustedError(absl::StrCat("mesh declares ", declared->triangles, " faces and ",
                                                     declared->vertices, " vertices; the limit is ",
                                                     limits.max_triangles, " triangles: decimate it"));
  }
  return absl::OkStatus();
}

// Converts the scene's triangle meshes to metres; checks every face index against its mesh.
absl::StatusOr<TriangleMesh> ConvertScene(const aiScene& scene, double metres_per_unit,
                                          const MeshImportLimits& limits, const char* ext, const StopCheck& stop) {
  constexpr unsigned kStopEvery = 1u << 16;
  TriangleMesh mesh;
  int64_t triangle_count = 0;
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) triangle_count += scene.mMeshes[m]->mNumFaces;
  if (triangle_count > limits.max_triangles) {
    return absl::ResourceExhaustedError(absl::StrCat("mesh has ", triangle_count, " triangles; the limit is ",
                                                     limits.max_triangles, ": decimate it"));
  }
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh* in = scene.mMeshes[m];
    if ((in->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) continue;
    const auto offset = static_cast<int32_t>(mesh.vertices.size());
    for (unsigned v = 0; v < in->mNumVertices; ++v) {
      if (v % kStopEvery == kStopEvery - 1) {
        if (absl::Status s = CheckStop(stop); !s.ok()) return s;
      }
      const aiVector3D& p = in->mVertices[v];
      const Eigen::Vector3d p_m = metres_per_unit * Eigen::Vector3d(p.x, p.y, p.z);
      if (!p_m.allFinite()) {
        return absl::InvalidArgumentError(absl::StrCat("mesh vertex ", v, " is NaN or Inf"));
      }
      mesh.vertices.push_back(p_m);
    }
    for (unsigned f = 0; f < in->mNumFaces; ++f) {
      if (f % kStopEvery == kStopEvery - 1) {
        if (absl::Status s = CheckStop(stop); !s.ok()) return s;
      }
      const aiFace& face = in->mFaces[f];
      if (face.mNumIndices != 3) continue;
      if (face.mIndices[0] >= in->mNumVertices || face.mIndices[1] >= in->mNumVertices ||
          face.mIndices[2] >= in->mNumVertices) {
        return absl::InvalidArgumentError(absl::StrCat("mesh face ", f, " refers to a vertex that does not exist"));
      }
      mesh.triangles.push_back({offset + static_cast<int32_t>(face.mIndices[0]),
                                offset + static_cast<int32_t>(face.mIndices[1]),
                                offset + static_cast<int32_t>(face.mIndices[2])});
    }
  }
  if (mesh.triangles.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("mesh (", ext, ") holds no triangles"));
  }
  if (!(mesh.SurfaceArea() > 0.0) || !(mesh.BoundsDiagonal() > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat("mesh (", ext, ") is degenerate: zero surface area"));
  }
  return mesh;
}

}  // namespace

absl::StatusOr<TriangleMesh> ImportMesh(std::string_view data, MeshFileFormat format, double metres_per_unit,
                                        const MeshImportLimits& limits, const StopCheck& stop) {
  const char* ext = MeshFileExtension(format);
  if (data.empty()) return absl::InvalidArgumentError(absl::StrCat("mesh is empty (0 bytes of ", ext, ")"));
  if (static_cast<int64_t>(data.size()) > limits.max_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat("mesh has ", data.size(), " bytes; the limit is ",
                                                     limits.max_bytes, ": simplify it or upload a collision mesh"));
  }
  if (!(metres_per_unit > 0.0) || !std::isfinite(metres_per_unit)) {
    return absl::InvalidArgumentError("mesh unit scale must be a positive finite number");
  }
  if (absl::Status s = CheckDeclaredSize(data, format, limits); !s.ok()) return s;
  if (absl::Status s = CheckStop(stop); !s.ok()) return s;
  Assimp::Importer importer;
  const std::vector<std::unique_ptr<Assimp::BaseImporter>> removed = KeepOnlyImportersFor(&importer, ext);
  auto* io = new UploadOnlyIOSystem(data, absl::StrCat("upload.", ext));  // the importer owns it
  importer.SetIOHandler(io);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(io->name(), aiProcess_ValidateDataStructure);
  if (scene == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat("mesh is not a readable ", ext, " file: ",
                                                   importer.GetErrorString()));
  }
  if (absl::Status s = CheckStop(stop); !s.ok()) return s;
  // Read first, post-processed after this check: assimp's scene preprocessor calls a face of 0 vertices a polygon
  // and its triangulation then asserts (aborts the process) on a mesh whose faces all have 3 or fewer (a PLY face
  // list of length 0 does that).
  for (unsigned int m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh& read = *scene->mMeshes[m];
    for (unsigned int f = 0; f < read.mNumFaces; ++f) {
      if (read.mFaces[f].mNumIndices == 0) {
        return absl::InvalidArgumentError(absl::StrCat("mesh (", ext, ") face ", f, " has no vertices"));
      }
    }
  }
  if (absl::Status s = CheckStop(stop); !s.ok()) return s;
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                       aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (scene == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat("mesh is not a readable ", ext, " file: ",
                                                   importer.GetErrorString()));
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 || scene->mNumMeshes == 0) {
    return absl::InvalidArgumentError(absl::StrCat("mesh (", ext, ") holds no triangle geometry"));
  }
  if (absl::Status s = CheckStop(stop); !s.ok()) return s;
  return ConvertScene(*scene, metres_per_unit, limits, ext, stop);
}

}  // namespace binpick
