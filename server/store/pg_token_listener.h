#pragma once
// PgTokenListener: the PostgreSQL side of the token cache's invalidation across replicas. Every transaction that
// writes or deletes a cell token (on any replica) sends NOTIFY binpick_tokens with its commit; this listener, on a
// connection of its own, LISTENs to that channel and calls `on_change` for every notification, so a revoked token
// is refused by every replica at once instead of within the cache's TTL. It calls `on_change` too whenever its
// connection was (re)established (notifications sent while it was away are lost), and while the server cannot be
// reached it retries every `retry`; the TTL stays as the bound for that time.
// Thread-safe; owns one thread, stopped and joined by the destructor (within about 100 ms).

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "server/store/sql_store.h"

namespace binpick::store {

class PgTokenListener final : public TokenWatcher {
 public:
  // The channel binpick's token writes notify.
  static constexpr char kChannel[] = "binpick_tokens";

  PgTokenListener(std::string uri, std::function<void()> on_change,
                  std::chrono::milliseconds retry = std::chrono::seconds(1));
  ~PgTokenListener() override;

 private:
  void Run();
  // Connects and LISTENs; nullptr while the server cannot be reached.
  std::unique_ptr<PgDb> Listen() const;

  const std::string uri_;
  const std::function<void()> on_change_;
  const std::chrono::milliseconds retry_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace binpick::store
