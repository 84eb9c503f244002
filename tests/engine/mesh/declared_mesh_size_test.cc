#include "engine/mesh/declared_mesh_size.h"

#include <cstdint>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/match.h"

namespace binpick {
namespace {

TEST(DeclaredMeshSize, ReadsTheCountsEachFormatDeclares) {
  std::string binary_stl(84 + 2 * 50, '\0');
  const uint32_t two = 2;
  std::memcpy(binary_stl.data() + 80, &two, 4);
  struct Case {
    std::string data;
    MeshFileFormat format;
    int64_t vertices, triangles;
  };
  for (const Case& c : {
           Case{binary_stl, MeshFileFormat::kStl, 6, 2},
           Case{"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
                "endfacet\nendsolid s\n",
                MeshFileFormat::kStl, 3, 1},
           Case{"  # a square and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1 2 3 4\nf 1 2 3\n",
                MeshFileFormat::kObj, 4, 3},
           Case{"OFF\n# comment\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFileFormat::kOff, 3, 1},
           Case{"nOFF 3\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFileFormat::kOff, 3, 1},
           Case{"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                MeshFileFormat::kPly, 3, 1},
           Case{R"({"accessors":[{"count" : 30},{"count":99}]})", MeshFileFormat::kGltf, 99, 33}}) {
    absl::StatusOr<DeclaredMeshSize> size = ReadDeclaredMeshSize(c.data, c.format);
    ASSERT_TRUE(size.ok()) << c.data << ": " << size.status();
    EXPECT_EQ(size->vertices, c.vertices) << c.data;
    EXPECT_EQ(size->triangles, c.triangles) << c.data;
  }
}

TEST(DeclaredMeshSize, TakesABinaryStlCountAtFaceValueWhereAssimpWrapsIt) {
  std::string stl(134, '\0');
  const uint32_t facets = (1u << 31) + 1;  // 84 + 50 * facets == 134 (mod 2^32)
  std::memcpy(stl.data() + 80, &facets, 4);
  absl::StatusOr<DeclaredMeshSize> size = ReadDeclaredMeshSize(stl, MeshFileFormat::kStl);
  ASSERT_TRUE(size.ok());
  EXPECT_EQ(size->triangles, int64_t{facets});
}

TEST(DeclaredMeshSize, RefusesTruncatedOrMalformedHeadersAndOverlongLines) {
  const std::string long_line = "OFF\n3 1 0\n0 0 0" + std::string(5000, ' ') + "\n1 0 0\n0 1 0\n3 0 1 2\n";
  struct Case {
    std::string data;
    MeshFileFormat format;
  };
  for (const Case& c : {Case{"OFF\n3 1 0\n0 0 0\n1 0 0\n", MeshFileFormat::kOff},
                        Case{"OFF\n", MeshFileFormat::kOff}, Case{"COFF\nthree 1 0\n", MeshFileFormat::kOff},
                        Case{long_line, MeshFileFormat::kOff},
                        Case{"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n",
                             MeshFileFormat::kStl},
                        Case{"OFF\n3 4000000000 0\n0 0 0\n", MeshFileFormat::kOff},
                        Case{"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", MeshFileFormat::kPly},
                        Case{"ply\nformat binary_little_endian 1.0\nelement vertex 300\nproperty float x\nend_header\n"
                             "abcd",
                             MeshFileFormat::kPly}}) {
    EXPECT_EQ(ReadDeclaredMeshSize(c.data, c.format).status().code(), absl::StatusCode::kInvalidArgument) << c.data;
  }
}

// assimp's OBJ loader checks a face's vertex index only once it builds the meshes, throws, and leaks the mesh it was
// building when an earlier group's mesh came first (libFuzzer's leak, tests/fuzz/corpus/mesh_import/
// regression_leak_obj_index_out_of_range.obj); every corner is checked here instead.
TEST(DeclaredMeshSize, RefusesObjCornersThatAreNotTheIndexOfAVertex) {
  const std::string triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  for (const std::string& bad : {triangle + "f 1 2 3\ng a\nf 7 8 9\n", triangle + "f 1 2 4\n",
                                 triangle + "f 1 2 -4\n", triangle + "f 0 1 2\n", triangle + "f 1 2 x\n",
                                 triangle + "f 1/1 2/1 9/1\n", triangle + "l 1 5\n", triangle + "p 99\n",
                                 "f -1 -2 -3\n" + triangle,
                                 // assimp drops a vertex whose number starts with the point: then 3 is out of range
                                 std::string("v .5 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
                                 std::string("v 0 0 0\nv 1 0 0\nv 0 1 ,5\nf 1 2 3\n")}) {
    const absl::Status status = ReadDeclaredMeshSize(bad, MeshFileFormat::kObj).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_TRUE(absl::StrContains(status.message(), "vertex")) << status;
  }
  // Texture/normal references, negative (relative) indices and forward references are valid OBJ.
  for (const std::string& good : {triangle + "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\n", triangle + "f -3 -2 -1\n",
                                  std::string("v -.5 0 0\nv +.5 0 0\nv 0 1 0\nf 1 2 3\n"),
                                  triangle + "f 1//1 2//1 3//1\ng b\nf 3 2 1\n", "f 1 2 3\n" + triangle}) {
    absl::StatusOr<DeclaredMeshSize> size = ReadDeclaredMeshSize(good, MeshFileFormat::kObj);
    ASSERT_TRUE(size.ok()) << good << ": " << size.status();
    EXPECT_EQ(size->vertices, 3) << good;
  }
}

// assimp's OBJ loader drops a `v` line that has not 3, 4 or 6 numbers, so a later face index one past its vertices
// makes it throw and leak the mesh it was building (libFuzzer's leak of session 10, minimised by hand:
// tests/fuzz/corpus/mesh_import/regression_leak_obj_vertex_numbers.obj); it throws on a homogeneous weight of 0,
// and joins a line that ends in a backslash with the next, which the line scan here would not see.
TEST(DeclaredMeshSize, RefusesObjVerticesAssimpWouldDropOrThrowOn) {
  const std::string faces = "f 1 2 3\no b\nf 2 3 5\n";
  for (const std::string& bad : {"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1\nv 1 1 0\n" + faces,
                                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0 0 0\nv 1 1 0\n" + faces,
                                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1\nv 1 1 0\n" + faces,
                                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0 0\nv 1 1 0\n" + faces}) {
    const absl::Status status = ReadDeclaredMeshSize(bad, MeshFileFormat::kObj).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_TRUE(absl::StrContains(status.message(), "OBJ vertex 4 has")) << status;
  }
  const absl::Status continued =
      ReadDeclaredMeshSize("v 0 0 0\nv 1 0 0 \\\nv 0 1 0\nf 1 2 3\n", MeshFileFormat::kObj).status();
  EXPECT_EQ(continued.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(continued.message(), "backslash")) << continued;
  // x y z, homogeneous x y z w (w not 0), x y z r g b: what assimp keeps; a backslash inside a line is no continuation.
  for (const std::string& good : {"v 0 0 0\nv 2 0 0 2\nv 0 1 0 -1\nv 1 1 0 0.5 0.5 0.5\nv 1 1 0\n" + faces,
                                  "# C:\\parts\\a.obj\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 1 1 1\n" + faces}) {
    absl::StatusOr<DeclaredMeshSize> size = ReadDeclaredMeshSize(good, MeshFileFormat::kObj);
    ASSERT_TRUE(size.ok()) << good << ": " << size.status();
    EXPECT_EQ(size->vertices, 5) << good;
  }
}

// assimp's OBJ loader reads a line's statement from its first byte as the line stands: a line that starts with a blank
// is skipped and any line starting with f, l or p is an element whose corners follow its first word. Counted
// otherwise, a face index in range here was out of range for assimp, which threw and leaked the mesh it was building
// (libFuzzer's leaks of session 11: tests/fuzz/corpus/mesh_import/regression_leak_obj_face_statement.obj,
// regression_leak_obj_indented_vertex.obj); assimp skips a free-form (cstype) section's lines up to its `end`.
TEST(DeclaredMeshSize, CountsObjStatementsAsAssimpReadsThem) {
  const std::string triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  for (const std::string& bad : {triangle + "g a\nfxml 7 8 9\n", triangle + "g a\nl9 1 5\n",
                                 std::string("v 0 0 0\nv 1 0 0\n v 0 1 0\nf 1 2 3\ng a\nf 3 2 1\n"),
                                 std::string("v 0 0 0\nv 1 0 0\n\tv 0 1 0\nf 1 2 3\n")}) {
    const absl::Status status = ReadDeclaredMeshSize(bad, MeshFileFormat::kObj).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_TRUE(absl::StrContains(status.message(), "vertex")) << status;
  }
  const absl::Status curve =
      ReadDeclaredMeshSize(triangle + "cstype bspline\nv 1 1 0\nend\nf 1 2 4\n", MeshFileFormat::kObj).status();
  EXPECT_EQ(curve.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(curve.message(), "cstype")) << curve;
  // "fo 3 2 1" is a face for assimp as "f 3 2 1" is; an indented face is no face.
  absl::StatusOr<DeclaredMeshSize> size =
      ReadDeclaredMeshSize(triangle + "fo 3 2 1\n  f 1 2 3\n", MeshFileFormat::kObj);
  ASSERT_TRUE(size.ok()) << size.status();
  EXPECT_EQ(size->vertices, 3);
  EXPECT_EQ(size->triangles, 2);
}

}  // namespace
}  // namespace binpick
