#include "engine/sim/belt_eval_images.h"

namespace binpick {

const char* BeltEvalConditionName(BeltEvalCondition condition) {
  switch (condition) {
    case BeltEvalCondition::kNone: return "none";
    case BeltEvalCondition::kTouching: return "touching";
    case BeltEvalCondition::kContact: return "contact";
    case BeltEvalCondition::kOverlapping: return "overlapping";
    case BeltEvalCondition::kDebris: return "debris";
    case BeltEvalCondition::kCut: return "cut";
    case BeltEvalCondition::kTouchingWithDebris: return "touching+debris";
  }
  return "?";
}

BeltEvalCondition BeltEvalConditionOf(int k) {
  if (k % 3 != 2) return BeltEvalCondition::kNone;
  return static_cast<BeltEvalCondition>(1 + (k / 3) % (kBeltEvalConditions - 1));
}

namespace {

// One part apart (num_parts) plus `condition`, under the cell's light.
SyntheticConveyorParams ConditionParams(int lamps, TimeOfDay time_of_day, BeltEvalCondition condition, int num_parts) {
  SyntheticConveyorParams params;
  params.lamps = lamps;
  params.time_of_day = time_of_day;
  params.num_parts = num_parts;
  ConveyorConditions& c = params.conditions;
  ConveyorDebrisParams& d = params.debris;
  switch (condition) {
    case BeltEvalCondition::kNone: break;
    case BeltEvalCondition::kTouching: c.touching_pairs = 1; break;
    case BeltEvalCondition::kContact: c.touching_pairs = 1; c.contact = true; break;
    case BeltEvalCondition::kOverlapping: c.overlapping_pairs = 1; break;
    case BeltEvalCondition::kDebris: d.specks = 4; d.threads = 3; d.dirt = 2; break;
    case BeltEvalCondition::kCut: c.cut_parts = 1; break;
    case BeltEvalCondition::kTouchingWithDebris: c.touching_pairs = 1; d.specks = 3; d.threads = 2; break;
  }
  return params;
}

}  // namespace

SyntheticConveyorParams BeltEvalImageParams(int lamps, TimeOfDay time_of_day, int k) {
  return ConditionParams(lamps, time_of_day, BeltEvalConditionOf(k), 1);
}

BeltEvalCondition BeltEvalAloneConditionOf(int j) {
  return static_cast<BeltEvalCondition>(1 + j % (kBeltEvalConditions - 1));
}

SyntheticConveyorParams BeltEvalAloneImageParams(int lamps, TimeOfDay time_of_day, int j) {
  return ConditionParams(lamps, time_of_day, BeltEvalAloneConditionOf(j), 0);
}

}  // namespace binpick
