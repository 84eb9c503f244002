#include "engine/mesh/ascii_stl_scan.h"

#include <string>

#include <gtest/gtest.h>

namespace binpick {
namespace {

const char kFacet[] = "facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 1 0\n endloop\nendfacet\n";

TEST(AsciiStlScan, CountsTheVerticesOfEverySolidAsAssimpReadsThem) {
  const std::string one = std::string("solid a\n") + kFacet + kFacet + "endsolid a\n";
  EXPECT_EQ(*ScanAsciiStl(one), 6);
  EXPECT_EQ(*ScanAsciiStl(one + "solid b\n" + kFacet + "endsolid b\n"), 9);
  // Numbers as assimp's fast_atoreal_move reads them: signs, exponents, a decimal comma, nan and inf.
  EXPECT_EQ(*ScanAsciiStl("solid\nfacet normal -0 +1e-3 .5\nouter loop\nvertex 1,5 nan -Infinity\n"
                          "vertex 1. 2E+2 3\nvertex 99999999999999999999999 0 0\nendloop\nendfacet\nendsolid\n"),
            3);
}

// Each of these makes assimp's STL loader throw while it owns meshes it has not handed over: they leaked.
TEST(AsciiStlScan, RefusesWhatAssimpsLoaderWouldThrowOn) {
  for (const std::string& text : {
           std::string("solid a\nfacet normal 0 0 -1dloop\n") + kFacet + "endsolid\n",  // the fuzzer's leak
           std::string("solid a\nfacet normal 0 0\n1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"),
           std::string("solid a\nfacet normal 0 0 1\nvertex 0 0 0\nvertex 1 0 1e\nvertex 0 1 0\nendsolid\n"),
           std::string("solid a\nfacet normal 0 0 1\nvertex 0 0 0\nvertex 1 0 0\nendfacet\nendsolid\n"),
           std::string("solid a\nfacet\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendsolid\n"),
           std::string("solid a\nfacet normal"), std::string("solid a\nfacet normal 0 0 1\nvertex"),
           "solid " + std::string(1024, 'n') + "\n" + kFacet + "endsolid\n"}) {
    EXPECT_EQ(ScanAsciiStl(text).status().code(), absl::StatusCode::kInvalidArgument) << text.substr(0, 80);
  }
}

}  // namespace
}  // namespace binpick
