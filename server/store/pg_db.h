#pragma once
// Minimal RAII wrapper over libpq (PostgreSQL's C client library): one connection and one-shot parameterised
// statements with checked results, with the same shape as SqliteDb/Statement so the store's SQL code serves both.
// Not thread-safe: the owner (the store) serialises all use of one PgDb.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

struct pg_conn;
struct pg_result;

namespace binpick::store {

class PgDb;

// A statement run once with its bound parameters when first stepped; the whole result is held in memory.
// Bind parameters are 1-based (the SQL says `?`, rewritten to $1, $2, ... by PgDb::Prepare); columns 0-based.
class PgStatement {
 public:
  PgStatement(PgStatement&&) noexcept;
  ~PgStatement();
  PgStatement& Bind(int index, std::string_view text);      // Step fails InvalidArgument for a NUL in it
  PgStatement& BindBlob(int index, std::string_view bytes);  // sent in binary format (bytea)
  PgStatement& Bind(int index, int64_t value);
  PgStatement& BindDouble(int index, double value);
  PgStatement& BindNull(int index);
  // Runs the statement on the first call; true while a row is available.
  absl::StatusOr<bool> Step();
  // Runs the statement (for writes).
  absl::Status Run();
  std::string ColumnText(int column) const;
  std::string ColumnBlob(int column) const;  // a bytea column, unescaped
  int64_t ColumnInt(int column) const;
  double ColumnDouble(int column) const;
  bool ColumnIsNull(int column) const;

 private:
  friend class PgDb;
  PgStatement(PgDb* db, std::string sql) : db_(db), sql_(std::move(sql)) {}
  struct Param {
    std::optional<std::string> value;  // nullopt = NULL
    bool binary = false;
  };
  PgStatement& Set(int index, Param param);

  PgDb* db_;
  std::string sql_;
  std::vector<Param> params_;
  absl::Status bind_status_;  // InvalidArgument for a text PostgreSQL cannot hold (a NUL character)
  pg_result* result_ = nullptr;
  int row_ = -1;
};

class PgDb {
 public:
  using Stmt = PgStatement;
  // Connects to `uri` (postgresql://user@host:port/db?...). Unavailable (naming the server, never the password)
  // when the server cannot be reached or refuses the login.
  static absl::StatusOr<std::unique_ptr<PgDb>> Open(const std::string& uri);
  ~PgDb();
  // `?` placeholders outside quoted literals become $1, $2, ... in order.
  absl::StatusOr<PgStatement> Prepare(std::string_view sql);
  // Runs one or more statements without parameters or results.
  absl::Status Exec(const std::string& sql);
  // Runs `body` inside BEGIN ... COMMIT (READ COMMITTED; the store takes row locks with FOR UPDATE). Rolled back
  // on every other exit, as SqliteDb::InTransaction.
  absl::Status InTransaction(const std::function<absl::Status()>& body);
  // Rows changed by the last statement run.
  int64_t changes() const { return changes_; }
  // False once the connection is lost; a pooled connection in that state is dropped, the writer reconnects.
  bool connected() const;
  // Reconnects a lost connection; Unavailable when the server is still unreachable, or when the connection was
  // lost inside a transaction that has not ended yet (the server rolled it back; the owner ends it first).
  absl::Status EnsureConnected();
  // Maps a failed result (SQLSTATE) to a status: unique violation -> AlreadyExists; foreign key and other
  // integrity violations -> FailedPrecondition; lost connection, server shutting down, serialization failure,
  // deadlock, lock timeout, too many connections -> Unavailable (nothing was written, retry); disk full / out
  // of memory -> ResourceExhausted; data corrupted -> DataLoss; read-only server or missing privilege ->
  // FailedPrecondition; everything else -> Internal. `what` says which operation failed.
  absl::Status Error(const pg_result* result, std::string_view what) const;
  // On a connection that ran LISTEN: waits up to `timeout` for notifications and consumes them; the number
  // received (0 when the time ran out). Unavailable when the connection is lost.
  absl::StatusOr<int> WaitForNotifications(std::chrono::milliseconds timeout);
  // The server as "host:port/database", for messages.
  const std::string& where() const { return where_; }

 private:
  friend class PgStatement;
  PgDb(pg_conn* conn, std::string where) : conn_(conn), where_(std::move(where)) {}
  // After each command: whether the session is inside a transaction (a connection lost there is not silently
  // replaced, so later statements of that transaction cannot run outside it).
  void TrackTransaction();
  pg_conn* conn_;
  std::string where_;
  int64_t changes_ = 0;
  bool in_transaction_ = false;
};

// `sql` written for SQLite (the dialect of migrations/) rewritten for PostgreSQL: INTEGER -> BIGINT (SQLite's
// integers are 64-bit), REAL -> DOUBLE PRECISION, BLOB -> BYTEA, INTEGER PRIMARY KEY AUTOINCREMENT -> BIGSERIAL
// PRIMARY KEY. Whole upper-case words only.
std::string PostgresDialect(std::string_view sql);

}  // namespace binpick::store
