#include "engine/mesh/declared_mesh_size.h"

#include <cstdint>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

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
           Case{"# a square and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\n  v 0 1 0\nvn 0 0 1\nf 1 2 3 4\nf 1 2 3\n",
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

}  // namespace
}  // namespace binpick
