#include "server/store/reader_pool.h"

#include <sqlite3.h>

namespace binpick::store {

ReaderPool::ReaderPool(std::string path, std::string vfs, int busy_timeout_ms, int max_idle)
    : path_(std::move(path)), vfs_(std::move(vfs)), busy_timeout_ms_(busy_timeout_ms), max_idle_(max_idle) {}

ReaderPool::Lease::~Lease() {
  if (db_ != nullptr) pool_->Return(std::move(db_));
}

absl::StatusOr<ReaderPool::Lease> ReaderPool::Acquire() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!idle_.empty()) {
      std::unique_ptr<SqliteDb> db = std::move(idle_.back());
      idle_.pop_back();
      return Lease(this, std::move(db));
    }
  }
  // Never creates: a database moved away must not be replaced by an empty one under the readers.
  absl::StatusOr<std::unique_ptr<SqliteDb>> db = SqliteDb::Open(path_, vfs_, /*create=*/false);
  if (!db.ok()) return db.status();
  sqlite3_busy_timeout((*db)->raw(), busy_timeout_ms_);
  if (absl::Status s = (*db)->Exec("PRAGMA query_only=ON"); !s.ok()) return s;
  return Lease(this, *std::move(db));
}

void ReaderPool::Return(std::unique_ptr<SqliteDb> db) {
  std::lock_guard<std::mutex> lock(mu_);
  if (static_cast<int>(idle_.size()) < max_idle_) idle_.push_back(std::move(db));
}

}  // namespace binpick::store
