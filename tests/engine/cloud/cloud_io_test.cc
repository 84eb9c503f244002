#include "engine/cloud/cloud_io.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/engine/common/hostile_input.h"

namespace binpick {
namespace {

const char kAsciiPly[] =
    "ply\nformat ascii 1.0\ncomment two points in mm, one bad normal\nelement vertex 3\n"
    "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    "10 20 30 0 0 2\n-5 0 1000 0 3 4\n1 1 1 0 0 0\n3 0 1 2\n";

const char kAsciiPcd[] =
    "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
    "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n0.1 0.2 0.3\nnan nan nan\n-1 0 2.5\n";

TEST(CloudIo, LoadsAsciiPlyInMillimetresAsMetresWithUnitNormals) {
  auto loaded = LoadCloud(kAsciiPly, CloudFileFormat::kPly, 1e-3);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->file_points, 3);
  ASSERT_EQ(loaded->cloud.size(), 3u);
  EXPECT_TRUE(loaded->file_had_normals);
  ASSERT_TRUE(loaded->cloud.has_normals());
  EXPECT_NEAR(loaded->cloud.points[0].x(), 0.010f, 1e-7f);
  EXPECT_NEAR(loaded->cloud.points[1].z(), 1.0f, 1e-7f);
  EXPECT_NEAR(loaded->cloud.normals[0].z(), 1.0f, 1e-7f);   // (0, 0, 2) normalised
  EXPECT_NEAR(loaded->cloud.normals[1].y(), 0.6f, 1e-7f);   // (0, 3, 4) normalised
  EXPECT_EQ(loaded->dropped_bad_normals, 1);
  EXPECT_TRUE(std::isnan(loaded->cloud.normals[2].x()));
}

TEST(CloudIo, LoadsPcdInMetresAndDropsNonFinitePoints) {
  auto loaded = LoadCloud(kAsciiPcd, CloudFileFormat::kPcd, 1.0);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->file_points, 3);
  EXPECT_EQ(loaded->dropped_non_finite, 1);
  ASSERT_EQ(loaded->cloud.size(), 2u);
  EXPECT_FALSE(loaded->file_had_normals);
  EXPECT_FALSE(loaded->cloud.has_normals());
  EXPECT_NEAR(loaded->cloud.points[1].z(), 2.5f, 1e-7f);
}

TEST(CloudIo, RejectsEmptyCorruptAndPointFreeData) {
  EXPECT_EQ(LoadCloud("", CloudFileFormat::kPly, 1.0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadCloud("", CloudFileFormat::kPcd, 1.0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadCloud("not a point cloud", CloudFileFormat::kPly, 1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadCloud("not a point cloud", CloudFileFormat::kPcd, 1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
  // A truncated header.
  EXPECT_EQ(LoadCloud("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", CloudFileFormat::kPly, 1.0)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  // A valid header without vertices.
  EXPECT_EQ(LoadCloud("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n",
                      CloudFileFormat::kPly, 1.0)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  // PCD headers missing SIZE/TYPE (PCL itself crashes on these), and binary data shorter than the header says.
  EXPECT_EQ(LoadCloud("FIELDS x y z\nWIDTH 1\nDATA ascii\n1 2 3\n", CloudFileFormat::kPcd, 1.0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadCloud("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 100\nHEIGHT 1\n"
                      "POINTS 100\nDATA binary\nabcdefgh",
                      CloudFileFormat::kPcd, 1.0)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadCloud(kAsciiPly, CloudFileFormat::kPly, 0.0).status().code(), absl::StatusCode::kInvalidArgument);
  CloudLoadLimits limits;
  limits.max_bytes = 10;
  EXPECT_EQ(LoadCloud(kAsciiPly, CloudFileFormat::kPly, 1.0, limits).status().code(),
            absl::StatusCode::kResourceExhausted);
  limits = {};
  limits.max_points = 2;
  EXPECT_EQ(LoadCloud(kAsciiPly, CloudFileFormat::kPly, 1.0, limits).status().code(),
            absl::StatusCode::kResourceExhausted);
}

// PCL resizes its point buffer to the declared count before reading the body: a 200-byte file declaring 2e9
// points made it allocate (and zero) 24 GB or throw std::bad_alloc out of LoadCloud. The header is checked first
// now. Each case runs in a child whose address space may grow by 1 GiB only.
TEST(CloudIo, RefusesHeadersDeclaringMorePointsThanTheLimitsBeforePclAllocates) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  struct Case {
    const char* name;
    std::string data;
    CloudFileFormat format;
  };
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  const std::string pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  for (const Case& c : {Case{"ascii PLY", "ply\nformat ascii 1.0\nelement vertex 2000000000\n" + xyz +
                                              "end_header\n" + std::string(200, '1'), CloudFileFormat::kPly},
                        Case{"binary PLY", "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\n" + xyz +
                                               "end_header\n" + std::string(200, '\0'), CloudFileFormat::kPly},
                        Case{"ascii PCD", pcd + "WIDTH 2000000000\nHEIGHT 1\nPOINTS 2000000000\nDATA ascii\n1 2 3\n",
                             CloudFileFormat::kPcd},
                        Case{"binary PCD", pcd + "WIDTH 50000\nHEIGHT 40000\nDATA binary\n" + std::string(200, '\0'),
                             CloudFileFormat::kPcd}}) {
    EXPECT_EXIT(
        {
          testing::LimitAddressSpaceToCurrentPlus(1ull << 30);
          testing::ExitWithStatusCode(LoadCloud(c.data, c.format, 1.0).status());
        },
        ::testing::ExitedWithCode(static_cast<int>(absl::StatusCode::kResourceExhausted)), "")
        << c.name;
  }
}

// A binary_compressed PCD states its compressed and uncompressed sizes; PCL resized to the latter and read the
// former from the mapped file, past its end.
TEST(CloudIo, RefusesCompressedPcdsWhoseStatedSizesTheFileCannotHold) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::string header =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 10\nHEIGHT 1\nPOINTS 10\n"
      "DATA binary_compressed\n";
  auto sizes = [](uint32_t compressed, uint32_t uncompressed) {
    std::string s(8, '\0');
    std::memcpy(s.data(), &compressed, 4);
    std::memcpy(s.data() + 4, &uncompressed, 4);
    return s;
  };
  for (const std::string& data : {header + sizes(1u << 30, 120) + std::string(64, 'x'),
                                  header + sizes(16, 0xFFFFFFF0u) + std::string(64, 'x'), header + "abc"}) {
    EXPECT_EXIT(
        {
          testing::LimitAddressSpaceToCurrentPlus(1ull << 30);
          testing::ExitWithStatusCode(LoadCloud(data, CloudFileFormat::kPcd, 1.0).status());
        },
        ::testing::ExitedWithCode(static_cast<int>(absl::StatusCode::kInvalidArgument)), "");
  }
}

TEST(CloudIo, RefusesPlyBodiesShorterThanTheirDeclaredRecords) {
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  EXPECT_TRUE(LoadCloud(header + std::string(120, '\0'), CloudFileFormat::kPly, 1.0).ok());
  const absl::Status status = LoadCloud(header + std::string(119, '\0'), CloudFileFormat::kPly, 1.0).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("truncated"), std::string::npos) << status;
}

TEST(CloudIo, ReportsMissingFilesAndUnknownExtensions) {
  EXPECT_EQ(LoadCloudFile("/nonexistent/scan.ply", 1.0).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(LoadCloudFile("/nonexistent/scan.xyz", 1.0).status().code(), absl::StatusCode::kInvalidArgument);
}

// Real laser scans made by others (Debian opencv-doc): a model in mm with normals and two cluttered scenes.
TEST(CloudIo, ReadsOpencvDocScansWithTheirPointCountsAndNormals) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/surface_matching/data/";
  struct Expected {
    const char* file;
    int64_t points;
    Eigen::Vector3f first_point_mm;  // from the file's first vertex line
  };
  for (const Expected& expected : {
       Expected{"parasaurolophus_6700.ply", 6700, {-47.1494f, -13.58f, -686.019f}},
       Expected{"rs1_normals.ply", 114373, {-160.32f, 129.02f, -588.31f}},
       Expected{"rs22_proc2.ply", 113732, {-144.86f, 127.76f, -582.64f}}}) {
    const std::string path = dir + expected.file;
    if (!std::ifstream(path).good()) GTEST_SKIP() << path << " is missing (apt-get install opencv-doc)";
    auto loaded = LoadCloudFile(path, 1e-3);
    ASSERT_TRUE(loaded.ok()) << loaded.status();
    EXPECT_EQ(loaded->file_points, expected.points) << expected.file;
    EXPECT_EQ(static_cast<int64_t>(loaded->cloud.size()), expected.points) << expected.file;
    ASSERT_TRUE(loaded->cloud.has_normals()) << expected.file;
    for (size_t i = 0; i < loaded->cloud.size(); i += 97) {
      if (std::isnan(loaded->cloud.normals[i].x())) continue;
      ASSERT_NEAR(loaded->cloud.normals[i].norm(), 1.0f, 1e-5f) << expected.file << " point " << i;
    }
    // In metres: the scans are about 0.6 m from the scanner and a few decimetres across.
    Eigen::AlignedBox3f bounds;
    for (const auto& p : loaded->cloud.points) bounds.extend(p);
    EXPECT_GT(bounds.diagonal().norm(), 0.05f) << expected.file;
    EXPECT_LT(bounds.diagonal().norm(), 1.0f) << expected.file;
    EXPECT_LT((loaded->cloud.points[0] - 1e-3f * expected.first_point_mm).norm(), 1e-6f) << expected.file;
  }
}

}  // namespace
}  // namespace binpick
