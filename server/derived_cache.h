#pragma once
// DerivedCache: derived data (a part's voting model, a gripper's collision scene) keyed by content
// (server/derived_model_keys.h; an empty key is never cached). Entries are immutable and shared read-only; the cache may be dropped at any time.
// Thread-safe. Two concurrent misses of one key both build; the first stored wins (harmless, no lock held while
// building).

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"

namespace binpick::server {

template <typename T>
class DerivedCache {
 public:
  explicit DerivedCache(size_t max_entries = 32) : max_entries_(max_entries) {}

  absl::StatusOr<std::shared_ptr<const T>> Get(const std::string& key,
                                               const std::function<absl::StatusOr<std::shared_ptr<const T>>()>& build) {
    if (key.empty()) return build();  // no content key (e.g. a mesh without SHA-256): never cached
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (auto it = entries_.find(key); it != entries_.end()) return it->second;
    }
    absl::StatusOr<std::shared_ptr<const T>> built = build();
    if (!built.ok()) return built.status();
    std::lock_guard<std::mutex> lock(mu_);
    if (entries_.size() >= max_entries_) entries_.clear();
    return entries_.emplace(key, *built).first->second;
  }

 private:
  size_t max_entries_;
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<const T>> entries_;
};

}  // namespace binpick::server
