#include "engine/grasp/suction_seal.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/geometry/angles.h"

namespace binpick {

SuctionSealResult TestSuctionSeal(const RayCloud& cloud, const Eigen::Isometry3d& X_WG, int picked_instance,
                                  double lip_radius_m, const SuctionSealParams& params) {
  SuctionSealResult result;
  const float r = static_cast<float>(lip_radius_m);
  const float r_in = static_cast<float>(params.inner_radius_fraction * lip_radius_m);
  const float above = static_cast<float>(params.above_m), below = static_cast<float>(params.below_m);
  const float flat = static_cast<float>(params.flatness_m);
  const int sectors = std::max(1, params.sectors);
  const Eigen::AlignedBox3f box_G(Eigen::Vector3f(-r, -r, -above), Eigen::Vector3f(r, r, below));
  const Eigen::Isometry3f X_GW = X_WG.inverse().cast<float>();
  const Eigen::Vector3f s_G = X_GW * cloud.p_WS().cast<float>();  // the sensor, in G (above the face: z < 0)
  std::vector<int> support(sectors, 0);
  if (!(s_G.z() < 0.0f)) return result;  // the face turns away from the sensor: nothing under the lip is seen
  cloud.ForEachPointWhoseRayMayReach(box_G, X_WG, [&](int32_t i) {
    // What the sensor sees where its line of sight through this point crosses the face plane.
    const Eigen::Vector3f p = X_GW * cloud.point_W(i);
    if (p.z() < -above || p.z() > below || !(p.z() - s_G.z() > 0.0f)) return true;
    const Eigen::Vector3f q = s_G + (-s_G.z() / (p.z() - s_G.z())) * (p - s_G);
    const float rho = std::hypot(q.x(), q.y());
    if (rho > r || rho < r_in) return true;
    ++result.points;
    if (std::abs(p.z()) <= flat && cloud.ExplainedBy(i, picked_instance)) {
      const double a = std::atan2(q.y(), q.x()) + kPi;  // [0, 2 pi]
      ++support[std::min(sectors - 1, static_cast<int>(a / (2.0 * kPi) * sectors))];
    } else {
      ++result.leaks;
    }
    return true;
  });
  result.sectors_supported = static_cast<int>(std::count_if(support.begin(), support.end(), [](int n) { return n > 0; }));
  result.seals = result.points > 0 && result.sectors_supported >= std::min(params.min_sectors, sectors) &&
                 result.leaks <= params.max_leak_fraction * result.points;
  return result;
}

}  // namespace binpick
