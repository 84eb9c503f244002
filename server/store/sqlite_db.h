#pragma once
// Minimal RAII wrapper over the SQLite C API: a connection and prepared statements with checked results.
// Not thread-safe: the owner (Store) serialises all use of one SqliteDb.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

struct sqlite3;
struct sqlite3_stmt;

namespace binpick::store {

class SqliteDb;

// A prepared statement. Bind parameters are 1-based; columns 0-based.
class Statement {
 public:
  Statement(Statement&&) noexcept;
  ~Statement();
  Statement& Bind(int index, std::string_view text);
  Statement& BindBlob(int index, std::string_view bytes);
  Statement& Bind(int index, int64_t value);
  Statement& BindDouble(int index, double value);
  Statement& BindNull(int index);
  // Steps once: true when a row is available, false when done.
  absl::StatusOr<bool> Step();
  // Steps to completion (for writes).
  absl::Status Run();
  std::string ColumnText(int column) const;
  std::string ColumnBlob(int column) const;
  int64_t ColumnInt(int column) const;
  double ColumnDouble(int column) const;
  bool ColumnIsNull(int column) const;

 private:
  friend class SqliteDb;
  Statement(SqliteDb* db, sqlite3_stmt* stmt);
  SqliteDb* db_;
  sqlite3_stmt* stmt_;
  absl::Status bind_status_;
};

class SqliteDb {
 public:
  using Stmt = Statement;
  // Opens (creating if missing) the database file at `path` through the SQLite VFS named `vfs` ("" = the
  // default one; tests name a fault-injecting one). `create` = false: only an existing file (readers).
  static absl::StatusOr<std::unique_ptr<SqliteDb>> Open(const std::string& path, const std::string& vfs = "",
                                                        bool create = true);
  ~SqliteDb();
  absl::StatusOr<Statement> Prepare(std::string_view sql);
  // Runs one or more statements without results.
  absl::Status Exec(const std::string& sql);
  // Maps an SQLite result code (extended or primary) to a status: constraint violations ->
  // AlreadyExists/FailedPrecondition; BUSY/LOCKED and I/O errors -> Unavailable (nothing was written, retry);
  // FULL -> ResourceExhausted; CORRUPT/NOTADB -> DataLoss; READONLY/CANTOPEN -> FailedPrecondition;
  // everything else -> Internal. `what` says which operation failed.
  absl::Status Error(int rc, std::string_view what) const;
  sqlite3* raw() { return db_; }
  // Runs `body` inside BEGIN IMMEDIATE ... COMMIT. Rolled back on every other exit: a failed status, a failed
  // COMMIT, or an exception (which is then rethrown), so the connection is never left inside a transaction.
  absl::Status InTransaction(const std::function<absl::Status()>& body);

 private:
  explicit SqliteDb(sqlite3* db) : db_(db) {}
  sqlite3* db_;
};

}  // namespace binpick::store
