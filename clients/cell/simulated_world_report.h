#pragma once
// The last lines of a simulated cell's run (binpick-cell with the synthetic belt or bin): what the simulated world
// saw, as README.md quotes them. Stateless.

#include <string>

#include "clients/cell/sensor_source.h"
#include "clients/cell/synthetic_bin_source.h"

namespace binpick::cell {

// "synthetic belt: F fed, D delivered, B left on the belt, W not fed\n".
std::string SimulatedBeltReport(const SyntheticBeltSource& belt);

// One line per gripper close that held nothing (with the physical rule its cause and what was measured, else the
// TCP's distance to the nearest part), then "synthetic bin: N dropped, D delivered, ...; S shakes, R settling
// moves\n", then with the physical rule "synthetic bin: failed grasps by cause: no_seal 2, ...\n" when any failed.
std::string SimulatedBinReport(const SyntheticBinSource& bin);

}  // namespace binpick::cell
