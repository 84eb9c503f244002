#pragma once
// Independent detections: several picks from one scan. After a grasp on detection k is executed, the cell may take
// any other grasp that lists k as independent without scanning again. Free functions; thread-safe.

#include <vector>

#include <Eigen/Geometry>

#include "engine/grasp/grasp_candidates.h"

namespace binpick {

// 2D: parts on a belt lie apart, so picking one leaves the others: every detection of [0, detections) but
// `picked`.
std::vector<int> IndependentDetectionsOnBelt(int detections, int picked);

// 3D: the instances whose parts cannot touch the picked one: their centres (c_O, e.g. the mesh's bounding box
// centre in O, placed by each X_WO) farther from the picked one's than the part diameter + 10 mm. Ascending.
std::vector<int> IndependentDetectionsInBin(const std::vector<InstancePose>& instances, int picked,
                                            const Eigen::Vector3d& c_O, double diameter_m);

}  // namespace binpick
