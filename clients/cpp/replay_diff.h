#pragma once
// What changed between a recorded PlanPicks answer (binpick.v1.RecordedPlanPicks, written by binpickd --record) and
// the answer the same request gets now: `binpick replay`'s comparison (docs/replay.md). Stateless.
//
// Detections are paired old <-> new by the position of their pose (nearest first, within match_distance_mm), grasps
// the same way among grasps of the same grasp point. A pair whose poses differ by more than position_mm or
// rotation_deg is a moved detection / grasp; an unpaired old one was removed, an unpaired new one added. A change of
// the gRPC status, of the pick status, of the reply's frame or of a paired grasp's rank is a change too. Timings,
// resource revisions and rejection counts are reported as notes: they explain a change, they are not one.

#include <string>
#include <vector>

#include "binpick/v1/recording.pb.h"

namespace binpick::client {

struct ReplayTolerance {
  double position_mm = 1.0;         // paired poses further apart than this moved
  double rotation_deg = 1.0;        // or turned more than this
  double match_distance_mm = 25.0;  // further apart than this they are not the same detection / grasp
};

struct ReplayDiff {
  std::vector<std::string> changes;  // one line each; empty: the answer is the same
  std::vector<std::string> notes;    // revisions, rejection counts, failure memory
  int detections_added = 0, detections_removed = 0, detections_moved = 0;
  int grasps_added = 0, grasps_removed = 0, grasps_moved = 0, grasps_reranked = 0;
  bool status_changed = false;
  double old_ms = 0, new_ms = 0;  // server time of the call: the sum of the reply's stage timings (0: none)
};

// Compares `recorded`'s answer with the new one (`code` and `message` of the new call; `now` read only when OK).
ReplayDiff CompareReplay(const binpick::v1::RecordedPlanPicks& recorded, int code, const std::string& message,
                         const binpick::v1::PlanPicksResponse& now, const ReplayTolerance& tolerance);

}  // namespace binpick::client
