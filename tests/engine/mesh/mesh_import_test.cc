#include "engine/mesh/mesh_import.h"

#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "tests/engine/common/hostile_input.h"

namespace binpick {
namespace {

// A unit cube (edge 10 mm) as ASCII OFF.
const char kCubeOff[] =
    "OFF\n8 12 0\n0 0 0\n10 0 0\n10 10 0\n0 10 0\n0 0 10\n10 0 10\n10 10 10\n0 10 10\n"
    "3 0 2 1\n3 0 3 2\n3 4 5 6\n3 4 6 7\n3 0 1 5\n3 0 5 4\n3 2 3 7\n3 2 7 6\n3 1 2 6\n3 1 6 5\n3 0 4 7\n3 0 7 3\n";

const char kTriangleObj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

TEST(MeshImport, ReadsOffInMillimetresAsMetres) {
  auto mesh = ImportMesh(kCubeOff, MeshFileFormat::kOff, 1e-3);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangles.size(), 12u);
  EXPECT_NEAR(mesh->BoundsDiagonal(), 0.01 * std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(mesh->SurfaceArea(), 6e-4, 1e-9);
}

TEST(MeshImport, ReadsObj) {
  auto mesh = ImportMesh(kTriangleObj, MeshFileFormat::kObj, 1.0);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangles.size(), 1u);
}

TEST(MeshImport, RejectsEmptyGarbageAndDegenerateMeshes) {
  EXPECT_EQ(ImportMesh("", MeshFileFormat::kStl, 1.0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ImportMesh("this is not a mesh at all", MeshFileFormat::kStl, 1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ImportMesh("{\"asset\":", MeshFileFormat::kGltf, 1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
  // All three vertices on one line: zero area.
  EXPECT_EQ(ImportMesh("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", MeshFileFormat::kObj, 1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(MeshImport, RejectsMeshOverTheSizeLimit) {
  MeshImportLimits limits;
  limits.max_bytes = 16;
  EXPECT_EQ(ImportMesh(kCubeOff, MeshFileFormat::kOff, 1.0, limits).status().code(),
            absl::StatusCode::kResourceExhausted);
}

// The fuzz corpus holds the demo L pipe joint in every format (a first byte selects the format for the fuzzer).
std::string CorpusMesh(const std::string& name) {
  std::ifstream in(std::string(BINPICK_SOURCE_DIR) + "/tests/fuzz/corpus/mesh_import/" + name, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str().substr(1);
}

struct FormatFile {
  const char* name;
  MeshFileFormat format;
};
const FormatFile kDemoPartFiles[] = {
    {"l_pipe_joint.obj", MeshFileFormat::kObj},          {"l_pipe_joint_binary.stl", MeshFileFormat::kStl},
    {"l_pipe_joint_ascii.stl", MeshFileFormat::kStl},    {"l_pipe_joint.off", MeshFileFormat::kOff},
    {"l_pipe_joint_ascii.ply", MeshFileFormat::kPly},    {"l_pipe_joint_binary.ply", MeshFileFormat::kPly},
    {"l_pipe_joint.gltf", MeshFileFormat::kGltf},        {"l_pipe_joint.glb", MeshFileFormat::kGlb}};

TEST(MeshImport, ImportsTheDemoPartAlikeFromEveryFormat) {
  auto obj = ImportMesh(CorpusMesh("l_pipe_joint.obj"), MeshFileFormat::kObj, 1e-3);
  ASSERT_TRUE(obj.ok()) << obj.status();
  for (const FormatFile& file : kDemoPartFiles) {
    auto mesh = ImportMesh(CorpusMesh(file.name), file.format, 1e-3);
    ASSERT_TRUE(mesh.ok()) << file.name << ": " << mesh.status();
    EXPECT_EQ(mesh->triangles.size(), 24u) << file.name;
    EXPECT_NEAR(mesh->SurfaceArea(), obj->SurfaceArea(), 1e-9) << file.name;
  }
}

// Today's assimp aborts (ai_assert in TriangulateProcess), crashes (PLY loader past its buffer) or loops for minutes
// on these truncated files, which took the whole server down with one upload. Each runs in a child with a timer.
TEST(MeshImport, RefusesTruncatedMeshesInsteadOfCrashingOrHanging) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  for (const FormatFile& file : kDemoPartFiles) {
    const std::string bytes = CorpusMesh(file.name);
    for (size_t size : {bytes.size() / 2, bytes.size() / 10}) {
      EXPECT_EXIT(
          {
            alarm(20);
            testing::ExitWithStatusCode(ImportMesh(bytes.substr(0, size), file.format, 1e-3).status());
          },
          ::testing::ExitedWithCode(static_cast<int>(absl::StatusCode::kInvalidArgument)), "")
          << file.name << " cut to " << size << " bytes";
    }
  }
}

// A binary STL's facet count is checked as assimp reads it: 84 + 50 * count == size in uint32, so 2^31 + 1
// facets "fit" in 134 bytes and assimp allocated for 2^31 + 1 facets (and 3 * that vertices, wrapped).
TEST(MeshImport, RefusesDeclaredCountsOverTheTriangleLimitBeforeAssimpAllocates) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  std::string stl(134, '\0');
  const uint32_t facets = (1u << 31) + 1;
  std::memcpy(stl.data() + 80, &facets, 4);
  EXPECT_EXIT(
      {
        testing::LimitAddressSpaceToCurrentPlus(1ull << 30);
        testing::ExitWithStatusCode(ImportMesh(stl, MeshFileFormat::kStl, 1.0).status());
      },
      ::testing::ExitedWithCode(static_cast<int>(absl::StatusCode::kResourceExhausted)), "");
  MeshImportLimits limits;
  limits.max_triangles = 11;
  const absl::Status cube = ImportMesh(kCubeOff, MeshFileFormat::kOff, 1.0, limits).status();
  EXPECT_EQ(cube.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(cube.message().find("declares 12 faces"), std::string::npos) << cube;
}

// One triangle as glTF 2.0 whose buffer (3 float vertices + 3 uint16 indices + padding) is at `uri`.
std::string GltfTriangle(const std::string& uri) {
  return absl::StrCat(
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)",
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)",
      R"("buffers":[{"byteLength":44,"uri":")", uri, R"("}],)",
      R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)",
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},)",
      R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})");
}

std::string TriangleBuffer() {
  const float vertices[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint16_t indices[4] = {0, 1, 2, 0};
  std::string buffer(44, '\0');
  std::memcpy(buffer.data(), vertices, 36);
  std::memcpy(buffer.data() + 36, indices, 8);
  return buffer;
}

// assimp's ReadFileFromMemory hands every path but its own magic name to the real file system: a glTF buffer uri
// (or an OBJ mtllib) made the server read its own files into a part mesh. Only the uploaded bytes are served now.
TEST(MeshImport, ReadsNoFileButTheUploadedBytes) {
  char path[] = "/tmp/binpick_mesh_import_test_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  const std::string buffer = TriangleBuffer();
  ASSERT_EQ(write(fd, buffer.data(), buffer.size()), static_cast<ssize_t>(buffer.size()));
  close(fd);
  const absl::Status external = ImportMesh(GltfTriangle(path), MeshFileFormat::kGltf, 1.0).status();
  unlink(path);
  EXPECT_EQ(external.code(), absl::StatusCode::kInvalidArgument) << external;
  const std::string embedded =
      GltfTriangle(absl::StrCat("data:application/octet-stream;base64,", absl::Base64Escape(buffer)));
  auto mesh = ImportMesh(embedded, MeshFileFormat::kGltf, 1.0);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangles.size(), 1u);
  // An OBJ naming a material library still imports (without it).
  auto obj = ImportMesh(std::string("mtllib /etc/passwd\nusemtl a\n") + kTriangleObj, MeshFileFormat::kObj, 1.0);
  ASSERT_TRUE(obj.ok()) << obj.status();
  EXPECT_EQ(obj->triangles.size(), 1u);
}

// When the loader of the declared format refused the data, assimp tried its ~50 other loaders on it: an OBJ
// labelled glTF imported (through the OBJ loader). Only the declared format's loader runs now.
TEST(MeshImport, RunsOnlyTheLoaderOfTheDeclaredFormat) {
  EXPECT_TRUE(ImportMesh(kTriangleObj, MeshFileFormat::kObj, 1.0).ok());
  for (MeshFileFormat other : {MeshFileFormat::kGltf, MeshFileFormat::kGlb, MeshFileFormat::kOff}) {
    EXPECT_EQ(ImportMesh(kTriangleObj, other, 1.0).status().code(), absl::StatusCode::kInvalidArgument)
        << MeshFileExtension(other);
  }
}

TEST(MeshImport, RefusesFacesReferringToVerticesThatDoNotExist) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  for (const std::string& text : {std::string("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
                                  std::string("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")}) {
    const MeshFileFormat format = text[0] == 'v' ? MeshFileFormat::kObj : MeshFileFormat::kOff;
    EXPECT_EXIT(
        {
          alarm(20);
          const absl::StatusOr<TriangleMesh> mesh = ImportMesh(text, format, 1.0);
          // Either refused, or (OFF: assimp clamps the index) every index is in range.
          bool in_range = mesh.ok();
          for (const auto& t : mesh.ok() ? mesh->triangles : std::vector<std::array<int32_t, 3>>{}) {
            for (int32_t i : t) in_range &= i >= 0 && i < static_cast<int32_t>(mesh->vertices.size());
          }
          std::_Exit(in_range || mesh.status().code() == absl::StatusCode::kInvalidArgument ? 0 : 1);
        },
        ::testing::ExitedWithCode(0), "")
        << text;
  }
}

TEST(TriangleMesh, BoxHasOutwardNormals) {
  const TriangleMesh box = MakeBoxMesh({0.1, 0.2, 0.3});
  for (const auto& t : box.triangles) {
    const Eigen::Vector3d& a = box.vertices[t[0]];
    const Eigen::Vector3d n = (box.vertices[t[1]] - a).cross(box.vertices[t[2]] - a);
    const Eigen::Vector3d centroid = (a + box.vertices[t[1]] + box.vertices[t[2]]) / 3.0;
    EXPECT_GT(n.dot(centroid), 0.0);
  }
}

}  // namespace
}  // namespace binpick
