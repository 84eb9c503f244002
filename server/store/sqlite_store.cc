// The SQLite backend of Store: opening and checking the file (WAL, quick_check), backup, and its dialect hooks.

#include <sqlite3.h>

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "server/store/sql_store.h"

namespace binpick::store {
namespace {

absl::Status NotUsable(const std::string& path, const absl::Status& s) {
  return absl::FailedPreconditionError(absl::StrCat("database '", path, "' is not usable: ", s.message()));
}

// journal_mode=WAL answers the mode it set: anything else (a file system without shared memory, a read-only
// directory) is refused, since readers on their own connections and crash safety rest on WAL.
absl::Status SetWalMode(SqliteDb& db, const std::string& path) {
  absl::StatusOr<Statement> q = db.Prepare("PRAGMA journal_mode=WAL");
  if (!q.ok()) return NotUsable(path, q.status());
  absl::StatusOr<bool> row = q->Step();
  if (!row.ok()) return NotUsable(path, row.status());
  const std::string mode = *row ? q->ColumnText(0) : std::string();
  if (mode == "wal") return absl::OkStatus();
  return absl::FailedPreconditionError(absl::StrCat(
      "database '", path, "': journal_mode=WAL could not be set (the file is in mode '", mode,
      "'); binpickd needs WAL: put --db on a local disk (not a network file system) in a writable directory"));
}

// PRAGMA quick_check: a damaged file is refused before anything is served from it or written to it.
absl::Status QuickCheck(SqliteDb& db, const std::string& path) {
  std::string problems;
  absl::StatusOr<Statement> q = db.Prepare("PRAGMA quick_check(5)");
  if (!q.ok()) return NotUsable(path, q.status());
  for (;;) {
    absl::StatusOr<bool> row = q->Step();
    if (!row.ok()) {
      if (!absl::IsDataLoss(row.status())) return NotUsable(path, row.status());
      absl::StrAppend(&problems, problems.empty() ? "" : "; ", "the check itself stopped on a malformed page");
      break;
    }
    if (!*row) break;
    const std::string line = q->ColumnText(0);
    if (line != "ok") absl::StrAppend(&problems, problems.empty() ? "" : "; ", line);
  }
  if (problems.empty()) return absl::OkStatus();
  return absl::DataLossError(absl::StrCat(
      "database '", path, "' is damaged (PRAGMA quick_check: ", problems,
      "). binpickd will not use it: stop every binpickd on it, move the file (with its -wal and -shm files) "
      "aside, then restore the latest backup to that path (README, Backup and restore) or start on a new file"));
}

// WAL, foreign keys, synchronous, integrity. Every failure names the file.
absl::Status ConfigureWriter(SqliteDb& db, const StoreOptions& options) {
  sqlite3_busy_timeout(db.raw(), options.busy_timeout_ms);
  if (absl::Status s = SetWalMode(db, options.path); !s.ok()) return s;
  for (const char* pragma : {"PRAGMA foreign_keys=ON", "PRAGMA synchronous=NORMAL"}) {
    if (absl::Status s = db.Exec(pragma); !s.ok()) return NotUsable(options.path, s);
  }
  return QuickCheck(db, options.path);
}

// A read-only connection. Never creates: a database moved away must not be replaced by an empty one under the
// readers.
absl::StatusOr<std::unique_ptr<SqliteDb>> OpenReader(const StoreOptions& options) {
  absl::StatusOr<std::unique_ptr<SqliteDb>> db = SqliteDb::Open(options.path, options.vfs, /*create=*/false);
  if (!db.ok()) return db.status();
  sqlite3_busy_timeout((*db)->raw(), options.busy_timeout_ms);
  if (absl::Status s = (*db)->Exec("PRAGMA query_only=ON"); !s.ok()) return s;
  return db;
}

}  // namespace

absl::Status SetDurable(SqliteDb& db, bool durable) {
  return db.Exec(durable ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL");
}
int64_t Changes(SqliteDb& db) { return sqlite3_changes(db.raw()); }
const char* ForUpdate(const SqliteDb&) { return ""; }
absl::Status NotifyTokensChanged(SqliteDb&) { return absl::OkStatus(); }  // no channel: the token TTL bounds it
absl::Status BeginSnapshot(SqliteDb& db) { return db.Exec("BEGIN"); }
std::string Dialect(const SqliteDb&, std::string_view sql) { return std::string(sql); }

absl::Status BackupDatabase(ReaderPool<SqliteDb>& readers, const std::string& out_path) {
  if (std::filesystem::exists(out_path)) return absl::AlreadyExistsError(absl::StrCat(out_path, " exists"));
  absl::StatusOr<ReaderPool<SqliteDb>::Lease> reader = readers.Acquire();
  if (!reader.ok()) return reader.status();
  absl::StatusOr<std::unique_ptr<SqliteDb>> copy = SqliteDb::Open(out_path);
  if (!copy.ok()) return copy.status();
  sqlite3_backup* backup = sqlite3_backup_init((*copy)->raw(), "main", reader->db().raw(), "main");
  if (backup == nullptr) return (*copy)->Error(sqlite3_errcode((*copy)->raw()), "backup");
  const int stepped = sqlite3_backup_step(backup, -1);  // all pages in one read transaction: one snapshot
  const int finished = sqlite3_backup_finish(backup);
  absl::Status status = absl::OkStatus();
  if (stepped != SQLITE_DONE) {
    status = (*copy)->Error(stepped, "backup");
  } else if (finished != SQLITE_OK) {
    status = (*copy)->Error(finished, "backup");
  } else {
    status = QuickCheck(**copy, out_path);
  }
  copy->reset();
  if (!status.ok()) {
    std::error_code ignored;
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(out_path + suffix, ignored);
  }
  return status;
}

absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const StoreOptions& options) {
  absl::StatusOr<std::unique_ptr<SqliteDb>> db = SqliteDb::Open(options.path, options.vfs);
  if (!db.ok()) return db.status();
  if (absl::Status s = ConfigureWriter(**db, options); !s.ok()) return s;
  absl::StatusOr<int> version = Migrate(**db, options, options.path);
  if (!version.ok()) return version.status();
  auto readers = std::make_unique<ReaderPool<SqliteDb>>([options] { return OpenReader(options); },
                                                        [](const SqliteDb&) { return true; });
  // One reader opened and used now (then kept idle): readers can open and read the file, and single-threaded use
  // needs no other connection.
  {
    absl::StatusOr<ReaderPool<SqliteDb>::Lease> reader = readers->Acquire();
    if (!reader.ok()) return reader.status();
    absl::StatusOr<Statement> q = reader->db().Prepare("SELECT COUNT(*) FROM schema_migrations");
    if (!q.ok()) return q.status();
    if (absl::StatusOr<bool> row = q->Step(); !row.ok()) return row.status();
  }
  return std::make_unique<SqlStore<SqliteDb>>(*std::move(db), std::move(readers), options, *version);
}

}  // namespace binpick::store
