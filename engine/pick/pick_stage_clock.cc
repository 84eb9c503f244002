#include "engine/pick/pick_stage_clock.h"

#include "absl/strings/str_cat.h"

namespace binpick {

PickStageClock::PickStageClock(std::chrono::system_clock::time_point deadline)
    : deadline_(deadline), start_(StageClock::now()), last_(start_) {}

absl::Status PickStageClock::Done(const std::string& stage) {
  const StageClock::time_point now = StageClock::now();
  Add(stage, std::chrono::duration<double>(now - last_).count());
  last_ = now;
  if (deadline_ < std::chrono::system_clock::now()) {
    return absl::DeadlineExceededError(absl::StrCat("deadline passed after stage '", stage,
                                                    "': give the call more time"));
  }
  return absl::OkStatus();
}

void PickStageClock::Add(const std::string& stage, double seconds) { timings_.push_back({stage, seconds}); }

void PickStageClock::Total() { Add("total", SecondsSince(start_)); }

double PickStageClock::SecondsLeft() const {
  return std::chrono::duration<double>(deadline_ - std::chrono::system_clock::now()).count();
}

StageClock::time_point PickStageClock::SteadyDeadline() const {
  return StageClock::now() +
         std::chrono::duration_cast<StageClock::duration>(deadline_ - std::chrono::system_clock::now());
}

}  // namespace binpick
