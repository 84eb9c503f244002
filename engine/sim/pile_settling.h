#pragma once
// Settling of the synthetic bin's pile under gravity, e.g. after some parts were taken out: lowering and tipping
// over support edges, nothing slides. Frames W, B, O as in SyntheticBinParams; metres, radians. Free function;
// thread-safe; deterministic.

#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/sim/synthetic_bin_params.h"

namespace binpick {

// Settling after parts were taken out: gravity, as far as a pick disturbs a pile.
struct SettleParams {
  double min_drop_m = 2e-4;  // a part that can fall at most this far (beyond the contact gap) stays where it is
  int max_passes = 8;        // bottom-up passes over all parts; stops early after a pass in which nothing moved
  // Tipping: a part whose centre of mass (uniform density), seen from above, lies more than stability_margin_m
  // outside its support polygon (the convex hull of where it touches what is under it, within contact_reach_m of
  // the contact gap) turns about the nearest edge of that polygon by tip_step_rad at a time (smaller when a full
  // step would enter something or a wall) and is lowered again, until it is stable, wedged, or max_tip_steps.
  // Nothing slides. false = lowered only, orientation kept.
  bool tip = true;
  double stability_margin_m = 0.0005;
  double contact_reach_m = 0.001;
  double tip_step_rad = 0.1745;  // 10 deg
  int max_tip_steps = 40;
};
// What SettleInstances did.
struct SettleResult {
  int moved = 0;             // parts that were lowered or turned
  int tip_steps = 0;         // turns made
  int passes = 0;            // passes made (the last one moved nothing unless max_passes was reached)
  double max_drop_m = 0.0;   // the largest single lowering
  double settle_s = 0.0;     // wall-clock seconds
};

// Gravity for the parts in a bin (instances of part_mesh_O at X_WO_instances, W; modified in place), e.g. after
// some were taken out: every part that lost its support is lowered straight down until it touches the bin floor or
// another part (with bin.contact_gap_m kept), using the drop's contact search (ray casts both ways from dense
// surface samples, then point-in-mesh checks of the samples; an edge-edge contact the rays missed makes it stop
// higher); with settle.tip a part that then rests unstably (centre of mass beside its support) tips over its
// support's edge onto a stable pose (see SettleParams). Parts are processed bottom-up (lowest point first) in
// passes until a pass moves nothing. A part that rests stably does not move; nothing slides. Resolution: surfaces
// may come closer than the gap where the samples (diagonal / 50 apart) miss the closest point, rarely by up to
// ~0.1 mm into each other. The bin is bin.bin_inner_size_m / bin.bin_wall_thickness_m at bin.X_WB, the gap
// bin.contact_gap_m (the other fields of `bin` are ignored but must be valid). Deterministic. InvalidArgument as
// ValidateSyntheticBinParams, or for a non-finite pose.
absl::StatusOr<SettleResult> SettleInstances(const TriangleMesh& part_mesh_O, const SyntheticBinParams& bin,
                                             std::vector<Eigen::Isometry3d>* X_WO_instances,
                                             const SettleParams& settle = {});

}  // namespace binpick
