#pragma once
// PickStageClock: the stage timings of one PlanPicks and its deadline, checked between stages (DESIGN.md:
// DEADLINE_EXCEEDED is honoured inside the engine between stages). The caller (the server) starts it when the
// call arrives, marks its own stages (resolve, decode, model) and hands it to PlanPicks, which marks the rest.
// One per call; not thread-safe.

#include <chrono>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "engine/common/stopwatch.h"

namespace binpick {

// One stage's wall-clock time.
struct PickStageTiming {
  std::string stage;   // "resolve", "decode", "model", "detect.voting", ..., "total"
  double seconds = 0.0;
};

class PickStageClock {
 public:
  // Starts the clock now; `deadline` is the call's (system clock, as gRPC gives it; time_point::max() = none).
  explicit PickStageClock(std::chrono::system_clock::time_point deadline);

  // Records the time since the previous mark (or the start) as `stage`; DeadlineExceeded naming the stage when
  // the deadline has passed.
  absl::Status Done(const std::string& stage);
  // Records a sub-stage measured elsewhere (e.g. the detector's own figures); does not move the mark.
  void Add(const std::string& stage, double seconds);
  // Records "total": the time since the start.
  void Total();

  // Seconds from now to the deadline (negative when passed; huge without one).
  double SecondsLeft() const;
  // The deadline on the monotonic stage clock (for engine stages that take a steady deadline).
  StageClock::time_point SteadyDeadline() const;

  const std::vector<PickStageTiming>& timings() const { return timings_; }

 private:
  std::chrono::system_clock::time_point deadline_;
  StageClock::time_point start_, last_;
  std::vector<PickStageTiming> timings_;
};

}  // namespace binpick
