#pragma once
// Cell regions: the parts of a cell the calibration services work over, decided here rather than in the server:
// the world X/Y rectangle a per-area calibration grids when the request names none, and the volume the drift
// check measures displacements over. Frames: W world, B bin, S sensor; metres. Free functions; thread-safe.

#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "engine/calibration/calibration_drift.h"
#include "engine/pick/cell_bin.h"

namespace binpick {

// The bin's inner floor as a world X/Y rectangle (the hull of its corners), else the bounding rectangle of the
// pattern points p_W (empty when there are none).
Eigen::AlignedBox2d PerAreaGridRectangle_W(const std::optional<CellBin>& bin, const std::vector<Eigen::Vector3d>& points_W);

// The bin's inside (floor to wall top), else a 1 m cube below the sensor (X_WS: the sensor in W).
WorkingVolume DriftWorkingVolume(const std::optional<CellBin>& bin, const Eigen::Isometry3d& X_WS);

}  // namespace binpick
