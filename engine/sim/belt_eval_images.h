#pragma once
// The image schedule of the 2D evaluation (binpick-eval-2d, issue 17): seed 001's grid of 4 lamp levels x day /
// noon / night, N images per cell; in every cell, every third image (k % 3 == 2) also shows one of issue 17's
// belt conditions, in turn: a touching pair 0..2 mm apart, a pair in contact, an overlapping pair, debris
// (specks, threads, dirt), a part cut by the border, a touching pair with debris. The other images are the seed
// experiment's (one part, no condition), bit for bit as before the conditions existed. Used by the evaluation and
// by the load-determinism test, so both see the same images. Free functions; thread-safe.

#include <cstdint>
#include <string>

#include "engine/sim/synthetic_conveyor_image.h"

namespace binpick {

// The belt conditions of the schedule.
enum class BeltEvalCondition { kNone = 0, kTouching, kContact, kOverlapping, kDebris, kCut, kTouchingWithDebris };
inline constexpr int kBeltEvalConditions = 7;
// "none", "touching", "contact", "overlapping", "debris", "cut", "touching+debris".
const char* BeltEvalConditionName(BeltEvalCondition condition);

// The condition of image k (0-based) of a cell.
BeltEvalCondition BeltEvalConditionOf(int k);

// The renderer's parameters of image k of the cell (lamps, time_of_day): one part apart plus the condition.
SyntheticConveyorParams BeltEvalImageParams(int lamps, TimeOfDay time_of_day, int k);

// The conditions alone (issue 17): images whose only parts are a condition's (a touching pair, a pair in contact,
// an overlapping pair, a part cut by the border, a touching pair with debris) or with debris and no part at all,
// so that "no NO_PARTS with a part in view" is not met by the part placed apart. Image j (0-based) of a cell
// shows condition 1 + j % 6 (touching ... touching+debris); their seeds start above kBeltEvalAloneSeedBase, away
// from the grid's.
inline constexpr uint32_t kBeltEvalAloneSeedBase = 100000;
BeltEvalCondition BeltEvalAloneConditionOf(int j);
SyntheticConveyorParams BeltEvalAloneImageParams(int lamps, TimeOfDay time_of_day, int j);

}  // namespace binpick
