#pragma once
// Flat test parts for the 2D pick path: their outlines (polygons in the part frame O) and matching meshes.
// The L-shaped pipe joint is the seed 001 workpiece; the other two exercise the general template matcher.
// Free functions returning values; thread-safe.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "engine/mesh/triangle_mesh.h"

namespace binpick {

// A flat part's silhouette in O's XY plane (metres). rings[0] is the outer boundary (counter-clockwise), further
// rings are holes; filled with the even-odd rule.
struct PlanarShape {
  std::string name;
  std::vector<std::vector<cv::Point2d>> rings;  // metres, frame O
  TriangleMesh mesh_O;                          // the part's mesh in O (metres), Z up, lying on z = 0
  bool chiral = false;                          // true if the mirror image is not a rotation of the shape
};

// The seed's L-shaped water-pipe joint seen from above: two 70 x 26 mm arms at a right angle. O is the centre of
// the 70 x 70 mm bounding square (the seed's rotation point, which lies outside the part); +X along the arm on
// the y < 0 side, +Y along the other arm.
PlanarShape MakeLPipeJointShape();

// A T-bracket with an off-centre stem (chiral): bar 80 x 20 mm, stem 20 x 60 mm. O at the bar/stem joint.
PlanarShape MakeTBracketShape();

// A washer (outer radius 25 mm, hole radius 10 mm) with a radial notch 6 mm deep, 24 deg wide, centred on +X.
// O at the washer's centre.
PlanarShape MakeNotchedWasherShape();

// All three test shapes, L first.
std::vector<PlanarShape> MakeAllPlanarTestShapes();

}  // namespace binpick
