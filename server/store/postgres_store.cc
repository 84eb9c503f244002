// The PostgreSQL backend of Store: connecting, migrating under an advisory lock, and its dialect hooks.

#include "absl/strings/str_cat.h"
#include "server/store/pg_token_listener.h"
#include "server/store/sql_store.h"

namespace binpick::store {
namespace {

// pg_advisory_lock key held while a server migrates ("binpick" in ASCII).
constexpr int64_t kMigrationLock = 0x62696e7069636b;

// A reader: its sessions refuse writes, as SQLite's query_only readers do.
absl::StatusOr<std::unique_ptr<PgDb>> OpenReader(const std::string& uri) {
  absl::StatusOr<std::unique_ptr<PgDb>> db = PgDb::Open(uri);
  if (!db.ok()) return db.status();
  if (absl::Status s = (*db)->Exec("SET default_transaction_read_only = on"); !s.ok()) return s;
  return db;
}

// Migrate under the advisory lock: a second server starting at the same time waits here, then finds the schema
// applied.
absl::StatusOr<int> MigrateLocked(PgDb& db, const StoreOptions& options) {
  if (absl::Status s = db.Exec(absl::StrCat("SELECT pg_advisory_lock(", kMigrationLock, ")")); !s.ok()) return s;
  absl::StatusOr<int> version = Migrate(db, options, db.where());
  absl::Status unlocked = db.Exec(absl::StrCat("SELECT pg_advisory_unlock(", kMigrationLock, ")"));
  if (!version.ok()) return version.status();
  if (!unlocked.ok()) return unlocked;
  return version;
}

}  // namespace

absl::Status SetDurable(PgDb&, bool) { return absl::OkStatus(); }  // synchronous_commit=on: every commit
int64_t Changes(PgDb& db) { return db.changes(); }
const char* ForUpdate(const PgDb&) { return " FOR UPDATE"; }
absl::Status NotifyTokensChanged(PgDb& db) { return db.Exec(absl::StrCat("NOTIFY ", PgTokenListener::kChannel)); }
absl::Status BeginSnapshot(PgDb& db) { return db.Exec("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY"); }
std::string Dialect(const PgDb&, std::string_view sql) { return PostgresDialect(sql); }

absl::Status BackupDatabase(ReaderPool<PgDb>&, const std::string&) {
  return absl::UnimplementedError(
      "BackupDatabase copies SQLite files; this binpickd runs on PostgreSQL: back it up with the database's own "
      "tools, e.g. pg_dump --format=custom --file=binpick.dump 'postgresql://...' (docs/scale-out.md, PostgreSQL), "
      "or move the catalog with binpick admin export");
}

absl::StatusOr<std::unique_ptr<Store>> OpenPostgresStore(const StoreOptions& options) {
  absl::StatusOr<std::unique_ptr<PgDb>> db = PgDb::Open(options.path);
  if (!db.ok()) return db.status();
  absl::StatusOr<int> version = MigrateLocked(**db, options);
  if (!version.ok()) return version.status();
  const std::string uri = options.path;
  auto readers = std::make_unique<ReaderPool<PgDb>>([uri] { return OpenReader(uri); },
                                                    [](const PgDb& reader) { return reader.connected(); },
                                                    options.postgres_readers);
  {
    absl::StatusOr<ReaderPool<PgDb>::Lease> reader = readers->Acquire();  // the readers can log in and read
    if (!reader.ok()) return reader.status();
    absl::StatusOr<PgStatement> q = reader->db().Prepare("SELECT COUNT(*) FROM schema_migrations");
    if (!q.ok()) return q.status();
    if (absl::StatusOr<bool> row = q->Step(); !row.ok()) return row.status();
  }
  auto store = std::make_unique<SqlStore<PgDb>>(*std::move(db), std::move(readers), options, *version);
  // Another replica's token write or cell delete drops this store's token cache at its commit (not after the TTL).
  store->WatchTokens([uri](std::function<void()> forget) -> std::unique_ptr<TokenWatcher> {
    return std::make_unique<PgTokenListener>(uri, std::move(forget));
  });
  return store;
}

}  // namespace binpick::store
