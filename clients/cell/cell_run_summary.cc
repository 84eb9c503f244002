#include "clients/cell/cell_run_summary.h"

namespace binpick::cell {

const char* StopReasonName(StopReason reason) {
  switch (reason) {
    case StopReason::kBeltEmpty: return "belt_empty";
    case StopReason::kNothingPickable: return "nothing_pickable";
    case StopReason::kReplayFinished: return "replay_finished";
    case StopReason::kMaxCycles: return "max_cycles";
    case StopReason::kTooManyFailedGrasps: return "too_many_failed_grasps";
    case StopReason::kRobotError: return "robot_error";
    case StopReason::kVisionError: return "vision_error";
    case StopReason::kSensorError: return "sensor_error";
  }
  return "?";
}

bool IsErrorStop(StopReason reason) {
  return reason != StopReason::kBeltEmpty && reason != StopReason::kReplayFinished && reason != StopReason::kMaxCycles;
}

}  // namespace binpick::cell
