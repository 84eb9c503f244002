#pragma once
// Wall-clock timing of engine stages: one helper for every "seconds since" in the code base.

#include <chrono>

namespace binpick {

// Monotonic clock of every stage timing (never the system clock: it can jump).
using StageClock = std::chrono::steady_clock;

// Seconds elapsed on StageClock since `start`.
inline double SecondsSince(StageClock::time_point start) {
  return std::chrono::duration<double>(StageClock::now() - start).count();
}

// Milliseconds elapsed on StageClock since `start`.
inline double MillisecondsSince(StageClock::time_point start) { return 1e3 * SecondsSince(start); }

}  // namespace binpick
