#pragma once
// The suction-cup seal test of the grasp planner (used when GraspPlannerInput::suction_lip_radius_m > 0).
// The lip is the annulus [inner_radius_fraction * r, r] about the grasp point G in G's x-y plane (the
// face the cup lands on; +Z_G into the part). Each cloud point (within `above_m` above and `below_m` below the
// plane) stands for the annulus location where the sensor's line of sight through it crosses the plane: what is
// seen there. A point explained by the picked instance within `flatness_m` of the plane supports its angular
// sector; any other seen there (another part above the face, the surface falling away beyond an edge or into a
// hole) is a leak. The lip seals when at least `min_sectors` of `sectors` are
// supported and at most `max_leak_fraction` of the annulus' points leak. No point in a sector (occluded, the lip
// beyond an edge with nothing within below_m) leaves it unsupported: unknown does not seal.
//
// Free function; thread-safe (inputs are read only); deterministic.

#include <Eigen/Geometry>

#include "engine/grasp/cloud_ray_collision.h"

namespace binpick {

struct SuctionSealParams {
  double inner_radius_fraction = 0.5;  // the annulus checked: [fraction * r, r]
  double flatness_m = 0.0025;          // supported: within this of G's x-y plane (depth noise + pose error)
  double above_m = 0.01;               // points this far above / below the plane are looked at
  double below_m = 0.2;
  int sectors = 8;
  int min_sectors = 7;
  double max_leak_fraction = 0.1;
  // Collision tests of the cup (grasp pose, approach, retreat; not the held part) ignore the points beyond the
  // face plane shifted this far out of the part (depth noise of a flush neighbour): the cup stays above the face.
  double above_plane_free_m = 0.0015;
};

struct SuctionSealResult {
  bool seals = false;
  int points = 0;             // cloud points in the annulus
  int leaks = 0;              // of which not on the picked part's face
  int sectors_supported = 0;
};

// The seal test alone (see the header comment); X_WG: the grasp frame on the part (X_WT * X_GT^-1).
SuctionSealResult TestSuctionSeal(const RayCloud& cloud, const Eigen::Isometry3d& X_WG, int picked_instance,
                                  double lip_radius_m, const SuctionSealParams& params = {});

}  // namespace binpick
