#include "engine/common/ply_header.h"

#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/escaping.h"
#include "absl/strings/match.h"

namespace binpick {
namespace {

const char kMeshHeader[] =
    "ply\r\nformat binary_little_endian 1.0\ncomment made by hand\nelement vertex 3\nproperty float x\n"
    "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

std::string Floats(int n) { return std::string(4 * n, '\0'); }

TEST(PlyHeader, ParsesElementsPropertiesAndTheBodyOffset) {
  absl::StatusOr<PlyHeader> header = ReadPlyHeader(std::string(kMeshHeader) + "body");
  ASSERT_TRUE(header.ok()) << header.status();
  EXPECT_EQ(header->format, PlyFormat::kBinaryLittleEndian);
  ASSERT_EQ(header->elements.size(), 2u);
  EXPECT_EQ(header->elements[0].name, "vertex");
  EXPECT_EQ(header->elements[0].count, 3);
  ASSERT_EQ(header->elements[0].properties.size(), 3u);
  EXPECT_EQ(header->elements[0].properties[2].value_bytes, 4);
  const PlyProperty& list = header->elements[1].properties[0];
  EXPECT_EQ(list.list_count_bytes, 1);
  EXPECT_EQ(list.value_bytes, 4);
  EXPECT_FALSE(list.list_count_signed);
  EXPECT_EQ(header->header_bytes, std::string(kMeshHeader).size());
  EXPECT_EQ(FindPlyElement(*header, "face")->count, 1);
  EXPECT_EQ(FindPlyElement(*header, "edge"), nullptr);
  // 3 vertices of 12 bytes, one face of at least its 1-byte length.
  EXPECT_EQ(MinimumPlyBodyBytes(*header), 37);
}

TEST(PlyHeader, RefusesMalformedHeaders) {
  for (const char* text : {"", "plx\nformat ascii 1.0\nend_header\n", "ply\nformat ascii 1.0\nelement vertex 3\n",
                           "ply\nelement vertex 3\nend_header\n", "ply\nformat ascii 1.0\nproperty float x\nend_header\n",
                           "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n",
                           "ply\nformat ascii 1.0\nelement vertex 99999999999999999999\nend_header\n",
                           "ply\nformat ascii 1.0\nelement vertex 3\nproperty float128 x\nend_header\n",
                           "ply\nformat ebcdic 1.0\nend_header\n", "ply\nformat ascii 1.0\nfrobnicate\nend_header\n"}) {
    EXPECT_EQ(ReadPlyHeader(text).status().code(), absl::StatusCode::kInvalidArgument) << text;
  }
}

// assimp takes the format from the line after "ply" and skips a later format line, so this check would read the body
// of "ascii, then binary" as binary and assimp as text (libFuzzer's leak of session 11,
// tests/fuzz/corpus/mesh_import/regression_leak_ply_second_format.ply).
TEST(PlyHeader, TakesTheFormatOnlyFromTheLineAfterPly) {
  for (const char* text : {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nformat binary_little_endian "
                           "1.0\nend_header\n",
                           "ply\ncomment made by hand\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                           "end_header\n"}) {
    const absl::Status status = ReadPlyHeader(text).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << text;
    EXPECT_TRUE(absl::StrContains(status.message(), "format line")) << status;
  }
}

TEST(PlyHeader, SaturatesTheMinimumBodyOfHugeCounts) {
  absl::StatusOr<PlyHeader> header = ReadPlyHeader(
      "ply\nformat binary_big_endian 1.0\nelement vertex 9000000000000000000\nproperty double x\nend_header\n");
  ASSERT_TRUE(header.ok()) << header.status();
  EXPECT_EQ(MinimumPlyBodyBytes(*header), INT64_MAX);
}

TEST(PlyHeader, WalksBinaryBodiesAndRefusesTruncatedOrNegativeLists) {
  absl::StatusOr<PlyHeader> header = ReadPlyHeader(kMeshHeader);
  ASSERT_TRUE(header.ok()) << header.status();
  const std::string face = std::string("\x03", 1) + std::string(12, '\0');
  EXPECT_TRUE(CheckPlyBody(*header, Floats(9) + face).ok());
  EXPECT_FALSE(CheckPlyBody(*header, Floats(9) + face.substr(0, 12)).ok());
  EXPECT_FALSE(CheckPlyBody(*header, Floats(8)).ok());
  std::string long_list = Floats(9) + std::string("\xFF", 1) + std::string(12, '\0');
  EXPECT_FALSE(CheckPlyBody(*header, long_list).ok());

  absl::StatusOr<PlyHeader> signed_lists = ReadPlyHeader(
      "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list int int vertex_indices\nend_header\n");
  ASSERT_TRUE(signed_lists.ok());
  EXPECT_TRUE(CheckPlyBody(*signed_lists, std::string("\0\0\0\1", 4) + std::string(4, '\0')).ok());
  EXPECT_EQ(CheckPlyBody(*signed_lists, std::string("\xFF\xFF\xFF\xFF", 4) + std::string(4, '\0')).code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(PlyHeader, WalksAsciiBodiesOneRecordALine) {
  absl::StatusOr<PlyHeader> header = ReadPlyHeader(
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n");
  ASSERT_TRUE(header.ok()) << header.status();
  EXPECT_TRUE(CheckPlyBody(*header, "1 2\n\n3 4\n3 0 1 1\n").ok());
  EXPECT_FALSE(CheckPlyBody(*header, "1 2\n3 4\n").ok());             // the face is missing
  EXPECT_FALSE(CheckPlyBody(*header, "1 2\n3\n3 0 1 1\n").ok());      // a vertex lacks y
  EXPECT_FALSE(CheckPlyBody(*header, "1 2\n3 4\n4000000000 0 1\n").ok());  // a list longer than its line
  EXPECT_FALSE(CheckPlyBody(*header, "1 2\n3 4\n-1 0 1\n").ok());
  // assimp throws (and leaked its mesh) on a float it cannot read; integers must be integers.
  EXPECT_FALSE(CheckPlyBody(*header, "1 2\n3 \x82" "4\n3 0 1 1\n").ok());
  EXPECT_FALSE(CheckPlyBody(*header, "1 2\n3 4\n3 0 1 x\n").ok());
  EXPECT_TRUE(CheckPlyBody(*header, "1e2 -nan\n.5 4,5\n3 0 1 +1\n").ok());
}

// Records split as assimp's line reader splits them: it ends a line at NUL, form feed and a lone carriage return
// too, skips one line end after a record's and reads a second blank line as an empty record. Read otherwise, a
// record here was another record for assimp (libFuzzer's leak of session 12: a NUL inside a vertex record,
// tests/fuzz/corpus/mesh_import/regression_leak_ply_nul_inside_a_record.ply).
TEST(PlyHeader, SplitsAsciiRecordsAsTheImporterDoes) {
  absl::StatusOr<PlyHeader> header = ReadPlyHeader(
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n");
  ASSERT_TRUE(header.ok()) << header.status();
  EXPECT_TRUE(CheckPlyBody(*header, "\n\n1 2\r\n3 4\r\n3 0 1 1\r\n").ok());
  for (const std::string& bad : {std::string("1 2 \0 9\n3 4\n3 0 1 1\n", 20), std::string("1 2\f3 4\n3 0 1 1\n"),
                                 std::string("1 2\r3 4\n3 0 1 1\n"), std::string("1 2\n\n\n3 4\n3 0 1 1\n"),
                                 std::string("1 2\r\n\r\n3 4\r\n3 0 1 1\r\n")}) {
    EXPECT_EQ(CheckPlyBody(*header, bad).code(), absl::StatusCode::kInvalidArgument) << absl::CHexEscape(bad);
  }
  EXPECT_EQ(ReadPlyHeader("ply\nformat ascii 1.0\ncomment a\relement vertex 9\nend_header\n").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadPlyHeader(std::string("ply\nformat ascii 1.0\ncomment a\0element vertex 9\nend_header\n", 59))
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
