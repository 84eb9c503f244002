#pragma once
// DerivedCache: derived data (a part's voting model, a gripper's collision scene) keyed by content
// (server/derived_model_keys.h; an empty key is never cached). Entries are immutable and shared read-only; the cache
// may be dropped at any time. Thread-safe. Single flight: concurrent misses of one key build it once; the others
// wait for that build and share its result (its error or exception too); no lock is held while building.

#include <cstdint>
#include <exception>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"

namespace binpick::server {

template <typename T>
class DerivedCache {
 public:
  using Result = absl::StatusOr<std::shared_ptr<const T>>;

  explicit DerivedCache(size_t max_entries = 32) : max_entries_(max_entries) {}

  Result Get(const std::string& key, const std::function<Result()>& build) {
    if (key.empty()) return build();  // no content key (e.g. a mesh without SHA-256): never cached
    std::shared_ptr<Flight> flight;
    bool lead = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++lookups_;
      if (auto it = entries_.find(key); it != entries_.end()) return it->second;
      auto [it, inserted] = in_flight_.try_emplace(key, nullptr);
      if (inserted) {
        it->second = std::make_shared<Flight>();
        ++builds_;
      }
      flight = it->second;
      lead = inserted;
    }
    if (!lead) return flight->result.get();  // another call builds this key: wait for it (rethrows its exception)
    return Lead(key, build, flight.get());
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
  struct Flight {
    std::promise<Result> promise;
    std::shared_future<Result> result = promise.get_future().share();
  };

  // Builds `key` for every caller waiting on `flight`, then stores it (a failure is not stored).
  Result Lead(const std::string& key, const std::function<Result()>& build, Flight* flight) {
    Result built = absl::UnknownError("not built");
    try {
      built = build();
    } catch (...) {
      Finish(key, nullptr);
      flight->promise.set_exception(std::current_exception());
      throw;
    }
    Finish(key, built.ok() ? &*built : nullptr);
    flight->promise.set_value(built);
    return built;
  }

  void Finish(const std::string& key, const std::shared_ptr<const T>* value) {
    std::lock_guard<std::mutex> lock(mu_);
    in_flight_.erase(key);
    if (value == nullptr) return;
    if (entries_.size() >= max_entries_) entries_.clear();
    entries_.emplace(key, *value);
  }

  size_t max_entries_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<const T>> entries_;
  std::map<std::string, std::shared_ptr<Flight>> in_flight_;
  int64_t builds_ = 0;
  int64_t lookups_ = 0;
};

}  // namespace binpick::server
