#include "engine/common/real_number_syntax.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

TEST(RealNumberSyntax, AcceptsTheNumbersAssimpReads) {
  for (const char* token : {"0", "-12", "+3.25", ".5", "1,5", "7.", "1e3", "2.5E-7", "-nan", "NaN", "inf", "-Infinity"}) {
    EXPECT_TRUE(IsRealNumber(token)) << token;
  }
}

TEST(RealNumberSyntax, RefusesWhatAssimpThrowsOnOrStopsShortOf) {
  // 30 digits overflow uint64: assimp reads 0 and does not move on. "\xC2\x39" is a UTF-8 lead byte, then "9".
  for (const char* token : {"", "-", "e5", "1e", "1e+", ".", "x1", "1.5x", "--1", "0x10", "\xC2\x39",
                            "123456789012345678901234567890"}) {
    EXPECT_FALSE(IsRealNumber(token)) << token;
  }
}

TEST(RealNumberSyntax, EndsWhereAssimpStopsReading) {
  EXPECT_EQ(RealNumberEnd("1.5 2", 0), 3u);
  EXPECT_EQ(RealNumberEnd("1.5 2", 4), 5u);
  EXPECT_EQ(RealNumberEnd("nanx", 0), 3u);
  EXPECT_EQ(RealNumberEnd("x", 0), kNotARealNumber);
  EXPECT_EQ(RealNumberEnd("1", 5), kNotARealNumber);  // past the end reads as '\0'
}

}  // namespace
}  // namespace binpick
