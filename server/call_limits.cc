#include "server/call_limits.h"

#include "absl/strings/str_cat.h"

namespace binpick::server {

CallLimits::Slot::~Slot() {
  if (limits_ != nullptr) limits_->Release(key_);
}

absl::StatusOr<CallLimits::Slot> CallLimits::AcquirePlanPicks(const std::string& cell) {
  std::lock_guard<std::mutex> lock(mu_);
  int& running = running_[cell];
  if (options_.max_plan_picks_per_cell > 0 && running >= options_.max_plan_picks_per_cell) {
    return absl::ResourceExhaustedError(absl::StrCat(
        cell, " already has ", running, " PlanPicks running (binpickd --max-picks-per-cell ",
        options_.max_plan_picks_per_cell, "): wait for a reply before sending the next call, then retry"));
  }
  ++running;
  return Slot(this, cell);
}

void CallLimits::Release(const std::string& cell) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = running_.find(cell);
  if (it == running_.end()) return;
  if (--it->second <= 0) running_.erase(it);
}

int CallLimits::Running(const std::string& cell) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = running_.find(cell);
  return it == running_.end() ? 0 : it->second;
}

std::chrono::system_clock::time_point CallLimits::Deadline(std::chrono::system_clock::time_point client_deadline,
                                                           std::chrono::system_clock::time_point now) const {
  if (options_.max_deadline.count() <= 0) return client_deadline;
  const auto capped = now + options_.max_deadline;
  return client_deadline < capped ? client_deadline : capped;
}

}  // namespace binpick::server
