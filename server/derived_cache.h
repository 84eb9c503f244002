#pragma once
// DerivedCache: derived data (a part's voting model, a gripper's collision scene) keyed by content
// (server/derived_model_keys.h; an empty key is never cached). Entries are immutable and shared read-only; the cache
// may be dropped at any time. Thread-safe. Single flight: concurrent misses of one key build it once; the others
// wait for that build and share its result (its error or exception too); no lock is held while building.
// Deadlines and cancellation (Get with a StopCheck): the build runs on a thread of its own and each caller waits
// only as long as its own StopCheck lets it, then answers that status at once. The build goes on while a caller
// waits, and to its end for the cache once a caller left at its deadline (that caller's cell asks again, and then
// finds the model: a build longer than a cell's deadline would otherwise never finish); when every caller left
// cancelled (gone), the build is told to stop (its StopCheck answers CANCELLED) and nothing is stored.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "engine/common/stop_check.h"

namespace binpick::server {

template <typename T>
class DerivedCache {
 public:
  using Result = absl::StatusOr<std::shared_ptr<const T>>;
  // A build that can be stopped: it checks `stop` between its stages and returns its status when not OK.
  using StoppableBuild = std::function<Result(const StopCheck& stop)>;

  explicit DerivedCache(size_t max_entries = 32) : max_entries_(max_entries) {}
  // Tells the running builds to stop and waits for them to end.
  ~DerivedCache() {
    std::unique_lock<std::mutex> lock(mu_);
    destroying_ = true;
    builds_ended_.wait(lock, [this] { return running_ == 0; });
  }
  DerivedCache(const DerivedCache&) = delete;
  DerivedCache& operator=(const DerivedCache&) = delete;

  // A miss builds in the calling thread (so `build` may capture references); a caller waits for another's build
  // as long as it takes.
  Result Get(const std::string& key, const std::function<Result()>& build) {
    if (key.empty()) return build();  // no content key (e.g. a mesh without SHA-256): never cached
    Joined joined = Join(key);
    if (joined.hit) return joined.value;
    if (joined.lead) Complete(key, joined.flight, [&build](const StopCheck&) { return build(); });
    return joined.flight->result.get();  // rethrows the build's exception
  }

  // A miss builds on a thread of its own (so `build` must own what it uses: the caller may be gone while it runs);
  // the caller waits until the value is there or `stop` answers not OK (polled every few ms), and then returns
  // that status at once (see the top of the file for what the build does then). An empty `stop`: as Get above.
  Result Get(const std::string& key, StoppableBuild build, const StopCheck& stop) {
    if (key.empty()) return build(stop);
    Joined joined = Join(key);
    if (joined.hit) return joined.value;
    if (joined.lead && !stop) Complete(key, joined.flight, build);
    if (joined.lead && stop) StartBuild(key, joined.flight, std::move(build));
    return Wait(joined.flight, stop);
  }

  // Builds started since construction (misses that ran `build`), for tests and logs.
  int64_t builds() const {
    std::lock_guard<std::mutex> lock(mu_);
    return builds_;
  }
  // Keyed lookups since construction (hits = lookups - builds; a caller waiting on another's build is a hit).
  int64_t lookups() const {
    std::lock_guard<std::mutex> lock(mu_);
    return lookups_;
  }

 private:
  static constexpr std::chrono::milliseconds kStopPoll{5};

  struct Flight {
    std::promise<Result> promise;
    std::shared_future<Result> result = promise.get_future().share();
    int waiting = 0;         // callers waiting for it (mu_)
    bool for_cache = false;  // a caller left at its deadline: the build goes on to its end (mu_)
  };
  struct Joined {
    bool hit = false;
    std::shared_ptr<const T> value;  // the cached value, on a hit
    std::shared_ptr<Flight> flight;  // else the build this caller waits for
    bool lead = false;               // the caller started that flight: it runs or starts the build
  };

  Joined Join(const std::string& key) {
    std::lock_guard<std::mutex> lock(mu_);
    ++lookups_;
    Joined joined;
    if (auto it = entries_.find(key); it != entries_.end()) {
      joined.hit = true;
      joined.value = it->second;
      return joined;
    }
    auto [it, inserted] = in_flight_.try_emplace(key, nullptr);
    if (inserted) {
      it->second = std::make_shared<Flight>();
      ++builds_;
    }
    ++it->second->waiting;
    joined.flight = it->second;
    joined.lead = inserted;
    return joined;
  }

  // Runs `build` for every caller waiting on `flight`, stores a success and hands the result (or the exception)
  // to the waiters.
  void Complete(const std::string& key, const std::shared_ptr<Flight>& flight, const StoppableBuild& build) {
    const StopCheck stop = [this, &key, &flight]() { return StopFor(key, flight); };
    Result built = absl::UnknownError("not built");
    try {
      built = build(stop);
    } catch (...) {
      Finish(key, flight, nullptr);
      flight->promise.set_exception(std::current_exception());
      return;
    }
    Finish(key, flight, built.ok() ? &*built : nullptr);
    flight->promise.set_value(std::move(built));
  }

  void StartBuild(const std::string& key, const std::shared_ptr<Flight>& flight, StoppableBuild build) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++running_;
    }
    try {
      std::thread([this, key, flight, build = std::move(build)]() mutable {
        Complete(key, flight, build);
        build = nullptr;  // what it owns goes before the cache may
        std::lock_guard<std::mutex> lock(mu_);
        --running_;
        builds_ended_.notify_all();
      }).detach();
    } catch (...) {  // no thread to be had: the waiters get the exception (INTERNAL at the RPC boundary)
      Finish(key, flight, nullptr);
      flight->promise.set_exception(std::current_exception());
      std::lock_guard<std::mutex> lock(mu_);
      --running_;
    }
  }

  // The build's StopCheck: CANCELLED when the cache is destroyed, or when nobody waits for it and nobody left at a
  // deadline; the flight then ends at once, so a caller that comes later starts a build of its own.
  absl::Status StopFor(const std::string& key, const std::shared_ptr<Flight>& flight) {
    std::lock_guard<std::mutex> lock(mu_);
    if (destroying_) return absl::CancelledError("binpickd is shutting down; the model build stopped");
    if (flight->waiting > 0 || flight->for_cache) return absl::OkStatus();
    EndFlight(key, flight);
    return absl::CancelledError("every call waiting for this model build was cancelled; it stopped");
  }

  Result Wait(const std::shared_ptr<Flight>& flight, const StopCheck& stop) {
    if (stop) {
      while (flight->result.wait_for(kStopPoll) != std::future_status::ready) {
        absl::Status stopped = stop();
        if (stopped.ok()) continue;
        std::lock_guard<std::mutex> lock(mu_);
        --flight->waiting;
        if (stopped.code() == absl::StatusCode::kDeadlineExceeded) flight->for_cache = true;
        return stopped;
      }
    }
    return flight->result.get();  // rethrows the build's exception
  }

  // Ends `flight` (a later miss of `key` starts a new one); stores `value` when not null.
  void Finish(const std::string& key, const std::shared_ptr<Flight>& flight, const std::shared_ptr<const T>* value) {
    std::lock_guard<std::mutex> lock(mu_);
    EndFlight(key, flight);
    if (value == nullptr) return;
    if (entries_.size() >= max_entries_) entries_.clear();
    entries_.insert_or_assign(key, *value);
  }

  // With mu_ held: `flight` no longer takes callers (unless a newer flight of `key` replaced it already).
  void EndFlight(const std::string& key, const std::shared_ptr<Flight>& flight) {
    if (auto it = in_flight_.find(key); it != in_flight_.end() && it->second == flight) in_flight_.erase(it);
  }

  size_t max_entries_;
  mutable std::mutex mu_;
  std::condition_variable builds_ended_;
  std::map<std::string, std::shared_ptr<const T>> entries_;
  std::map<std::string, std::shared_ptr<Flight>> in_flight_;
  int64_t builds_ = 0;
  int64_t lookups_ = 0;
  int running_ = 0;          // builds on threads of their own
  bool destroying_ = false;  // the destructor runs: every build is told to stop
};

}  // namespace binpick::server
