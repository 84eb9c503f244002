#pragma once
// ReaderPool: read connections to one database, handed out one per reader, so reads never wait behind the
// writer's connection (SQLite in WAL mode, PostgreSQL with MVCC: a reader sees the last commit while a write is
// under way). `Db` is SqliteDb or PgDb.
// Thread-safe. Owns its connections; a Lease must not outlive the pool.

#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "absl/status/statusor.h"

namespace binpick::store {

template <class Db>
class ReaderPool {
 public:
  // Opens one new read connection (configured: query_only, busy timeout, ...).
  using Opener = std::function<absl::StatusOr<std::unique_ptr<Db>>()>;
  // `max_idle` connections are kept open between reads; more are opened when needed and closed on return.
  // `usable` says whether a returned connection may be kept (false: it is closed, e.g. a lost PostgreSQL link).
  ReaderPool(Opener open, std::function<bool(const Db&)> usable, int max_idle = 8)
      : open_(std::move(open)), usable_(std::move(usable)), max_idle_(max_idle) {}

  // One connection for the lease's lifetime; finalize its statements before the lease ends.
  class Lease {
   public:
    Lease(Lease&& other) noexcept : pool_(other.pool_), db_(std::move(other.db_)) {}
    ~Lease() {
      if (db_ != nullptr) pool_->Return(std::move(db_));
    }
    Db& db() { return *db_; }

   private:
    friend class ReaderPool;
    Lease(ReaderPool* pool, std::unique_ptr<Db> db) : pool_(pool), db_(std::move(db)) {}
    ReaderPool* pool_;
    std::unique_ptr<Db> db_;
  };

  // An idle connection, or a new one. Errors as the opener's.
  absl::StatusOr<Lease> Acquire() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!idle_.empty()) {
        std::unique_ptr<Db> db = std::move(idle_.back());
        idle_.pop_back();
        return Lease(this, std::move(db));
      }
    }
    absl::StatusOr<std::unique_ptr<Db>> db = open_();
    if (!db.ok()) return db.status();
    return Lease(this, *std::move(db));
  }

 private:
  void Return(std::unique_ptr<Db> db) {
    if (!usable_(*db)) return;
    std::lock_guard<std::mutex> lock(mu_);
    if (static_cast<int>(idle_.size()) < max_idle_) idle_.push_back(std::move(db));
  }

  const Opener open_;
  const std::function<bool(const Db&)> usable_;
  const int max_idle_;
  std::mutex mu_;
  std::vector<std::unique_ptr<Db>> idle_;
};

}  // namespace binpick::store
