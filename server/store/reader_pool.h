#pragma once
// ReaderPool: read-only connections to one WAL database, handed out one per reader, so reads never wait behind
// the writer's connection (in WAL mode a reader sees the last commit while a write is under way).
// Thread-safe. Owns its connections; a Lease must not outlive the pool.

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "server/store/sqlite_db.h"

namespace binpick::store {

class ReaderPool {
 public:
  // `max_idle` connections are kept open between reads; more are opened when needed and closed on return.
  ReaderPool(std::string path, std::string vfs, int busy_timeout_ms, int max_idle = 8);

  // One connection for the lease's lifetime; finalize its statements before the lease ends.
  class Lease {
   public:
    Lease(Lease&& other) noexcept : pool_(other.pool_), db_(std::move(other.db_)) {}
    ~Lease();
    SqliteDb& db() { return *db_; }

   private:
    friend class ReaderPool;
    Lease(ReaderPool* pool, std::unique_ptr<SqliteDb> db) : pool_(pool), db_(std::move(db)) {}
    ReaderPool* pool_;
    std::unique_ptr<SqliteDb> db_;
  };

  // An idle connection, or a new one (query_only, busy timeout set). Errors as SqliteDb::Open.
  absl::StatusOr<Lease> Acquire();

 private:
  void Return(std::unique_ptr<SqliteDb> db);

  const std::string path_, vfs_;
  const int busy_timeout_ms_, max_idle_;
  std::mutex mu_;
  std::vector<std::unique_ptr<SqliteDb>> idle_;
};

}  // namespace binpick::store
