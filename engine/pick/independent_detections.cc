#include "engine/pick/independent_detections.h"

namespace binpick {
namespace {

// Room kept between two parts' bounding spheres before they count as apart (metres).
constexpr double kApartMarginM = 0.010;

}  // namespace

std::vector<int> IndependentDetectionsOnBelt(int detections, int picked) {
  std::vector<int> out;
  for (int d = 0; d < detections; ++d) {
    if (d != picked) out.push_back(d);
  }
  return out;
}

std::vector<int> IndependentDetectionsInBin(const std::vector<InstancePose>& instances, int picked,
                                            const Eigen::Vector3d& c_O, double diameter_m) {
  std::vector<int> out;
  const Eigen::Vector3d p_W = instances[picked].X_WO * c_O;
  for (size_t k = 0; k < instances.size(); ++k) {
    if (static_cast<int>(k) == picked) continue;
    if ((instances[k].X_WO * c_O - p_W).norm() > diameter_m + kApartMarginM) out.push_back(static_cast<int>(k));
  }
  return out;
}

}  // namespace binpick
