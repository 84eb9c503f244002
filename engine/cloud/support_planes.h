#pragma once
// Support planes: the floor or table a scan's parts lie on, found when no bin is known (a pick without a cell, or a
// cell without a bin), so the search can leave it out as it leaves a known bin's floor out (a floor is larger than
// any face of a part and matches all of them; with it left out, the coplanar pairs of a part lying flat may vote).
// RANSAC plane segmentation (PCL SACSegmentation, bounded iterations, PCL's fixed seed) on an evenly strided sample
// of the cloud, repeated on the points left over (at most 2 max_planes times: refused planes, such as a bin's rims,
// come before walls). The first support (the floor) must be larger than the part in
// both directions (a big flat face of one part is not a floor); later ones are walls, upright on the floor and
// longer than the part (a bin seen without its cell: its walls match flat faces as its floor does). Every support
// has almost nothing in view behind it (the common top plane of a layer of flat parts has the floor behind it).
// Stateless free function; thread-safe; deterministic (the same cloud gives the same planes bit for bit).

#include <vector>

#include <Eigen/Geometry>

#include "engine/cloud/point_cloud.h"

namespace binpick {

struct SupportPlaneParams {
  int max_planes = 5;              // supports returned at most: a floor and up to four walls
  int max_sample_points = 20000;   // the cloud's finite points are strided down to at most this many
  int max_iterations = 200;        // RANSAC iterations per plane
  double distance_m = 0.0015;      // inlier band: points within this of the plane (and the clearance below)
  double min_extent_m = 0.1;       // the inliers' extent along both in-plane principal axes must exceed this
  double min_inlier_fraction = 0.1;  // of the sample: the floor
  // Walls (planes after the floor): at most this |cosine| between their normal and the floor's, and at least this
  // share of the sample; only their longer extent must exceed min_extent_m (a wall seen from above is a strip).
  double max_wall_cosine = 0.2;
  double min_wall_inlier_fraction = 0.02;
  double max_behind_fraction = 0.02; // of the sample: points farther than 3 distance_m behind the plane (sensor side
                                     // is in front)
};

// The support planes of cloud_S (metres, S, the sensor at the origin), the floor first, each with its normal toward
// the sensor (n . p + d > 0 on the sensor's side, d > 0), as DetectionParams::bin_planes_S takes them. Empty when
// the cloud has too few finite points or no plane passes the tests.
std::vector<Eigen::Hyperplane<double, 3>> EstimateSupportPlanes_S(const PointCloud& cloud_S,
                                                                  const SupportPlaneParams& params = {});

}  // namespace binpick
