#include "server/serving_health.h"

#include <algorithm>
#include <string>
#include <utility>

#include <spdlog/spdlog.h>

namespace binpick::server {

ServingHealth::ServingHealth(grpc::HealthCheckServiceInterface* health, std::function<absl::Status()> probe,
                             ServingHealthOptions options)
    : health_(health), probe_(std::move(probe)), options_(options), last_ok_(std::chrono::steady_clock::now()) {
  health_->SetServingStatus("", true);
  health_->SetServingStatus(kLivenessService, true);
  prober_ = std::thread([this] { ProbeLoop(); });
  watchdog_ = std::thread([this] { Watchdog(); });
}

ServingHealth::~ServingHealth() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  wake_.notify_all();
  watchdog_.join();
  prober_.join();  // a probe in progress ends within the store's own timeouts (SQLite: the busy timeout)
}

void ServingHealth::Drain() {
  std::lock_guard<std::mutex> lock(mu_);
  draining_ = true;
  Publish(false, "draining (shutting down)");
}

bool ServingHealth::serving() const {
  std::lock_guard<std::mutex> lock(mu_);
  return published_serving_;
}

void ServingHealth::ProbeLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    lock.unlock();
    const absl::Status probed = probe_();
    lock.lock();
    if (probed.ok()) last_ok_ = std::chrono::steady_clock::now();
    if (!draining_) {
      Publish(probed.ok(), probed.ok() ? "the database answers" : "database probe failed: " + probed.ToString());
    }
    wake_.wait_for(lock, options_.period, [this] { return stopping_; });
  }
}

// A probe that hangs (a database host gone without a reset) never returns to say so: this thread notices instead.
void ServingHealth::Watchdog() {
  std::unique_lock<std::mutex> lock(mu_);
  const std::chrono::milliseconds tick = std::max(options_.period / 4, std::chrono::milliseconds(10));
  while (!wake_.wait_for(lock, tick, [this] { return stopping_; })) {
    const auto silent = std::chrono::steady_clock::now() - last_ok_;
    if (draining_ || silent <= options_.stale_after) continue;
    Publish(false, "no answer from the database for " +
                       std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(silent).count()) + " ms");
  }
}

void ServingHealth::Publish(bool serving, const std::string& why) {
  if (serving == published_serving_) return;
  published_serving_ = serving;
  health_->SetServingStatus("", serving);
  if (serving) {
    spdlog::info("health SERVING: {}", why);
  } else {
    spdlog::warn("health NOT_SERVING: {}", why);
  }
}

}  // namespace binpick::server
