#pragma once
// SqlStore<Db>: the Store over one SQL database, written once for both backends (Db = SqliteDb or PgDb, which
// have the same Prepare/Bind/Step/Exec/InTransaction shape). The SQL is the subset SQLite 3.40 and PostgreSQL 15
// share (`?` placeholders are rewritten for PostgreSQL by PgDb::Prepare; upserts are ON CONFLICT); what differs
// between the two is in the small overloads declared below (sqlite_store.cc, postgres_store.cc).
// Thread-safety as Store: writes go through one writer connection under a mutex, reads through a ReaderPool.

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>

#include "server/store/pg_db.h"
#include "server/store/reader_pool.h"
#include "server/store/sqlite_db.h"
#include "server/store/store.h"

namespace binpick::store {

// Something that tells a store another process changed the cell tokens (PostgreSQL: PgTokenListener); it stops
// when destroyed.
class TokenWatcher {
 public:
  virtual ~TokenWatcher() = default;
};

template <class Db>
class SqlStore final : public Store {
 public:
  // `writer` is migrated to `schema_version` already; `readers` opens connections to the same database.
  SqlStore(std::unique_ptr<Db> writer, std::unique_ptr<ReaderPool<Db>> readers, const StoreOptions& options,
           int schema_version);

  int schema_version() const override { return schema_version_; }
  absl::StatusOr<StoredResource> Get(const std::string& name, int64_t revision) override;
  absl::StatusOr<ListPage> List(const std::string& collection, const std::string& parent, int page_size,
                                const std::string& page_token) override;
  absl::StatusOr<std::string> GetMesh(const std::string& sha256) override;
  absl::StatusOr<std::vector<StoredResource>> Write(std::vector<ResourceWrite> writes, bool durable) override;
  absl::Status Delete(const std::string& name) override;
  absl::Status RecordPickOutcome(const PickOutcome& outcome) override;
  absl::StatusOr<std::vector<PickOutcomeCount>> CountPickOutcomes(const std::string& cell, int64_t since_us) override;
  absl::StatusOr<std::vector<PickOutcome>> RecentFailures(const std::string& cell, int64_t since_us) override;
  absl::Status RecordDriftVerdict(const DriftVerdict& verdict) override;
  absl::StatusOr<std::optional<DriftVerdict>> LastDriftVerdict(const std::string& cell) override;
  absl::StatusOr<PruneCounts> Prune() override;
  absl::Status Backup(const std::string& out_path) override;
  absl::StatusOr<std::string> CellOfToken(const std::string& token_sha256) override;
  absl::StatusOr<Catalog> Export() override;
  absl::Status Import(const Catalog& catalog) override;

  // Starts `start(forget)`, whose watcher calls `forget` (the token cache is dropped) whenever another process
  // changed a token; it is stopped before the cache goes. Once, right after construction.
  void WatchTokens(const std::function<std::unique_ptr<TokenWatcher>(std::function<void()> forget)>& start) {
    token_watcher_ = start([this] { ForgetTokens(); });
  }

 private:
  absl::Status WriteOne(ResourceWrite& write, int64_t now_us, StoredResource* out);
  // Runs `body` in one transaction on the writer connection, with synchronous=FULL when `durable` (SQLite).
  absl::Status WriteTransaction(bool durable, const std::function<absl::Status()>& body);
  void ForgetTokens();
  absl::StatusOr<PruneCounts> PruneLocked();  // mu_ held
  void CountWriteAndMaybePrune();             // mu_ held
  absl::Status ImportLocked(const Catalog& catalog);  // mu_ held, inside the writer's transaction

  std::mutex mu_;                   // guards db_ (the writer connection)
  std::unique_ptr<Db> db_;
  std::unique_ptr<ReaderPool<Db>> readers_;
  const int schema_version_;
  const int retain_days_, retain_per_cell_;
  int writes_since_prune_ = 0;      // guarded by mu_
  std::mutex token_mu_;             // guards token_cells_ and token_generation_
  uint64_t token_generation_ = 0;   // bumped by ForgetTokens
  struct CachedCell {
    std::string cell;
    std::chrono::steady_clock::time_point expires;
  };
  const std::chrono::milliseconds token_cache_ttl_;
  std::unordered_map<std::string, CachedCell> token_cells_;  // token sha256 -> cell name
  std::unique_ptr<TokenWatcher> token_watcher_;  // last: destroyed (stopped) first
};

// Applies the built-in migrations missing from `db` (up to options.migrate_up_to when set), each in its own
// transaction; returns the version reached. FailedPrecondition when the database is newer than this binary.
// `where` names the database in messages.
template <class Db>
absl::StatusOr<int> Migrate(Db& db, const StoreOptions& options, const std::string& where);

// What differs between the backends.
// SQLite: PRAGMA synchronous=FULL (durable) or NORMAL for the next commits; PostgreSQL: nothing (always durable).
absl::Status SetDurable(SqliteDb& db, bool durable);
absl::Status SetDurable(PgDb& db, bool durable);
// Rows changed by the last statement.
int64_t Changes(SqliteDb& db);
int64_t Changes(PgDb& db);
// Appended to the SELECT of the row an update replaces: PostgreSQL locks it (SQLite's BEGIN IMMEDIATE already
// holds the only write lock).
const char* ForUpdate(const SqliteDb& db);
const char* ForUpdate(const PgDb& db);
// A read transaction that sees one snapshot for all its statements (Export).
absl::Status BeginSnapshot(SqliteDb& db);
absl::Status BeginSnapshot(PgDb& db);
// Inside a transaction that wrote or deleted a cell token: tells the other processes on the database at its commit
// (PostgreSQL: NOTIFY binpick_tokens, heard by their PgTokenListener); SQLite: nothing (the TTL bounds it).
absl::Status NotifyTokensChanged(SqliteDb& db);
absl::Status NotifyTokensChanged(PgDb& db);
// DDL of migrations/ (written for SQLite) for this backend.
std::string Dialect(const SqliteDb& db, std::string_view sql);
std::string Dialect(const PgDb& db, std::string_view sql);
// Store::Backup of each backend.
absl::Status BackupDatabase(ReaderPool<SqliteDb>& readers, const std::string& out_path);
absl::Status BackupDatabase(ReaderPool<PgDb>& readers, const std::string& out_path);

// Store::Open of each backend.
absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const StoreOptions& options);
absl::StatusOr<std::unique_ptr<Store>> OpenPostgresStore(const StoreOptions& options);

int64_t NowMicros();

}  // namespace binpick::store
