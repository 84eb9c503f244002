#pragma once
// CallLimits: how much of binpickd one caller may hold at a time, so one cell cannot starve the others.
//  - Concurrent PlanPicks per cell: a call over the limit is refused at once with RESOURCE_EXHAUSTED (retryable)
//    instead of waiting: a waiting call would hold one of the server's threads, the very thing the limit protects,
//    and a cell loop is sequential (one scan, one PlanPicks), so a second concurrent call from one cell is a client
//    bug or a flood, not a queue to serve.
//  - A server-side maximum deadline: a call without a deadline, or with a longer one, gets this one (the engine
//    checks it between stages, engine/pick/pick_stage_clock.h).
// Thread-safe.

#include <chrono>
#include <map>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"

namespace binpick::server {

struct CallLimitsOptions {
  int max_plan_picks_per_cell = 2;                  // concurrent PlanPicks per cell (0 = no limit)
  std::chrono::milliseconds max_deadline{30000};    // applied when the client sets none or a longer one (0 = none)
};

class CallLimits {
 public:
  // A held PlanPicks slot; releases it when destroyed. Movable.
  class Slot {
   public:
    Slot(Slot&& other) noexcept : limits_(other.limits_), key_(std::move(other.key_)) { other.limits_ = nullptr; }
    Slot& operator=(Slot&&) = delete;
    Slot(const Slot&) = delete;
    ~Slot();

   private:
    friend class CallLimits;
    Slot(CallLimits* limits, std::string key) : limits_(limits), key_(std::move(key)) {}
    CallLimits* limits_;
    std::string key_;
  };

  explicit CallLimits(CallLimitsOptions options) : options_(options) {}

  // A PlanPicks slot of `cell` (the cell the call is for, "cells/x", or the caller's name when it names none);
  // RESOURCE_EXHAUSTED when that cell already runs max_plan_picks_per_cell calls.
  absl::StatusOr<Slot> AcquirePlanPicks(const std::string& cell);

  // The deadline a call started at `now` runs to: the client's, capped at now + max_deadline.
  std::chrono::system_clock::time_point Deadline(std::chrono::system_clock::time_point client_deadline,
                                                 std::chrono::system_clock::time_point now) const;

  // PlanPicks running for `cell` now (for tests and logs).
  int Running(const std::string& cell) const;

  const CallLimitsOptions& options() const { return options_; }

 private:
  void Release(const std::string& cell);

  const CallLimitsOptions options_;
  mutable std::mutex mu_;
  std::map<std::string, int> running_;  // cell -> PlanPicks in flight (entries removed at 0)
};

}  // namespace binpick::server
