#include "engine/cloud/pcd_header.h"

#include <string>

#include <gtest/gtest.h>

namespace binpick {
namespace {

TEST(PcdHeader, ParsesThePointLayoutCountsAndBodyOffset) {
  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb normal\nSIZE 4 4 4 4 8\nTYPE F F F U F\nCOUNT 1 1 1 1 3\n"
      "WIDTH 640\nHEIGHT 480\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 307200\nDATA binary\n";
  absl::StatusOr<PcdHeader> pcd = ReadPcdHeader(header + "body", "scan.pcd");
  ASSERT_TRUE(pcd.ok()) << pcd.status();
  EXPECT_EQ(pcd->fields, 5);
  EXPECT_EQ(pcd->point_bytes, 4 + 4 + 4 + 4 + 24);
  EXPECT_EQ(pcd->values, 7);
  EXPECT_EQ(pcd->width, 640);
  EXPECT_EQ(pcd->height, 480);
  EXPECT_EQ(pcd->points, 307200);
  EXPECT_EQ(pcd->data, PcdData::kBinary);
  EXPECT_EQ(pcd->header_bytes, header.size());
}

TEST(PcdHeader, DefaultsToOneValueAFieldAndOneRowWithoutCountOrHeight) {
  absl::StatusOr<PcdHeader> pcd = ReadPcdHeader("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nDATA ascii\n", "c");
  ASSERT_TRUE(pcd.ok()) << pcd.status();
  EXPECT_EQ(pcd->point_bytes, 12);
  EXPECT_EQ(pcd->height, 1);
  EXPECT_EQ(pcd->points, -1);
}

TEST(PcdHeader, RefusesHeadersPclWouldCrashOnOrMisread) {
  for (const char* text : {"FIELDS x y z\nWIDTH 1\nDATA ascii\n", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n",
                           "FIELDS x\nSIZE 3\nTYPE F\nWIDTH 1\nDATA ascii\n", "FIELDS x\nSIZE 4\nTYPE F\nWIDTH -1\nDATA ascii\n",
                           "FIELDS x\nSIZE 4\nTYPE F\nWIDTH 1\nDATA zip\n", "FIELDS x\nSIZE 4\nTYPE F\nWIDTH 1\n",
                           "FIELDS x\nSIZE 4\nTYPE F\nCOUNT 1 1\nWIDTH 1\nDATA ascii\n",
                           "FIELDS x\nSIZE 4\nTYPE F\nWIDTH 1\nCOLOUR red\nDATA ascii\n"}) {
    EXPECT_EQ(ReadPcdHeader(text, "c").status().code(), absl::StatusCode::kInvalidArgument) << text;
  }
}

}  // namespace
}  // namespace binpick
