#pragma once
// Store: the only code that touches SQLite. Holds resources (parts, grippers, cells, calibrations) as opaque
// serialized messages with their revision history, content-addressed mesh bytes, references between
// resources and cell tokens. Applies migrations/ at Open.
// Thread-safe: one writer connection guarded by a mutex (SQLite serialises writers anyway) and a pool of reader
// connections (WAL), so reads never wait behind a write, however big. Cell and token writes and every delete
// are committed with synchronous=FULL (they grant or revoke access), as calibrations are.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace binpick::store {

class SqliteDb;
class ReaderPool;

// One migration: version N from migrations/000N_name.sql.
struct Migration {
  int version;
  std::string name;
  std::string sql;
};
// The migrations compiled into this binary, ascending by version.
const std::vector<Migration>& BuiltInMigrations();

struct StoreOptions {
  std::string path;              // SQLite file; created when missing
  int busy_timeout_ms = 5000;
  int migrate_up_to = 0;         // 0 = all built-in migrations (tests use lower values to make old databases)
  std::string vfs{};             // SQLite VFS name; "" = the default (tests name a fault-injecting one)
  // Retention (0 = keep): pick outcomes older than retain_days and revision history superseded more than
  // retain_days ago are deleted; of each cell's outcomes only the newest retain_per_cell are kept. Applied by Prune
  // (binpickd calls it at start) and after every kPruneEveryWrites writes.
  int retain_days = 0;
  int retain_per_cell = 0;
  // How long a token -> cell lookup is served from the cache. This process drops the cache on every token write
  // and delete; another binpickd on the same file deleting a cell is seen within this time.
  int token_cache_ttl_ms = 2000;
};

// Rows deleted by one Store::Prune.
struct PruneCounts {
  int64_t outcomes = 0;
  int64_t history = 0;
};

struct StoredResource {
  std::string name;        // "parts/p1", "cells/c1/calibrations/k1"
  std::string collection;  // "parts", "grippers", "cells", "calibrations"
  std::string parent;      // "" for top-level resources
  int64_t revision = 0;
  std::string body;        // serialized message, mesh bytes stripped
  int64_t create_time_us = 0;  // Unix epoch, microseconds
  int64_t update_time_us = 0;
};

struct MeshBlob {
  std::string sha256;  // hex
  std::string data;
};

// A write of one resource. On Update, `expected_revision` (> 0) must equal the stored revision.
struct ResourceWrite {
  StoredResource resource;          // name, collection, parent, body are used
  std::vector<MeshBlob> meshes;     // stored (once per sha256) in the same transaction
  std::vector<std::string> refs;    // resources this one names; they cannot be deleted while it does
  std::optional<std::string> token_sha256;  // cells: the token hash, written on create
  int64_t expected_revision = 0;
};

struct ListPage {
  std::vector<StoredResource> resources;
  std::string next_page_token;  // empty on the last page
};

// One executed grasp as a cell reported it.
struct PickOutcome {
  std::string cell, part, grasp_point;
  bool success = false;
  bool attempted = true;             // false: the cell did not send the move (NOT_ATTEMPTED); success is false
  std::string reason;
  double x_m = 0, y_m = 0, z_m = 0;  // TCP position in world
  int64_t time_us = 0;               // set by the store
};

struct PickOutcomeCount {
  std::string part, grasp_point;
  int64_t attempts = 0, successes = 0;
  int64_t not_attempted = 0;  // reported NOT_ATTEMPTED: not in attempts
};

class Store {
 public:
  // Opens the database, sets WAL (refused with FailedPrecondition when the file system cannot do WAL), busy
  // timeout and foreign keys, runs PRAGMA quick_check (DataLoss naming the file and what to do when it is
  // damaged) and applies missing migrations, each in its own transaction. FailedPrecondition when the database
  // is newer than this binary.
  static absl::StatusOr<std::unique_ptr<Store>> Open(const StoreOptions& options);
  ~Store();

  // Highest applied migration.
  int schema_version() const { return schema_version_; }

  // revision 0 = current. NotFound when the name or that revision does not exist.
  absl::StatusOr<StoredResource> Get(const std::string& name, int64_t revision = 0);
  // Resources of `collection` under `parent` ("" = top level), by name. page_size in 1..1000.
  absl::StatusOr<ListPage> List(const std::string& collection, const std::string& parent, int page_size,
                                const std::string& page_token);
  absl::StatusOr<std::string> GetMesh(const std::string& sha256);

  // Applies all writes in one transaction: each either creates (expected_revision == 0; AlreadyExists when taken,
  // NotFound when the parent is missing) or updates (Aborted on a revision mismatch, NotFound when missing) a
  // resource. Returns the resources as stored (revision, times). `durable` = synchronous=FULL for this commit.
  absl::StatusOr<std::vector<StoredResource>> Write(std::vector<ResourceWrite> writes, bool durable);

  // Deletes a resource and (cascading) its children, history and token. NotFound when missing;
  // FailedPrecondition (naming the referrer) when another resource refers to it.
  absl::Status Delete(const std::string& name);

  // Appends an outcome (NotFound when the cell does not exist).
  absl::Status RecordPickOutcome(const PickOutcome& outcome);
  // Attempts, successes and grasps not attempted per (part, grasp point) of a cell, ordered by part and grasp point.
  absl::StatusOr<std::vector<PickOutcomeCount>> CountPickOutcomes(const std::string& cell);
  // The cell's failed attempts reported since `since_us` (Unix epoch microseconds), newest first; grasps not
  // attempted are not failures.
  absl::StatusOr<std::vector<PickOutcome>> RecentFailures(const std::string& cell, int64_t since_us);

  // Applies the retention of StoreOptions now, in one transaction.
  absl::StatusOr<PruneCounts> Prune();
  static constexpr int kPruneEveryWrites = 100;

  // A consistent copy of the whole database written to the new file `out_path` (sqlite3 backup API on a
  // connection of its own, in one step: writes go on meanwhile and are not in the copy), checked with
  // PRAGMA quick_check before it is reported done. AlreadyExists when `out_path` exists.
  absl::Status Backup(const std::string& out_path);

  // The cell name whose token hashes to `token_sha256`, or NotFound. Cached for token_cache_ttl_ms; the cache
  // is dropped whenever a token is written or anything is deleted.
  absl::StatusOr<std::string> CellOfToken(const std::string& token_sha256);

 private:
  Store(std::unique_ptr<SqliteDb> db, const StoreOptions& options, int schema_version);
  absl::Status WriteOne(ResourceWrite& write, int64_t now_us, StoredResource* out);
  // Runs `body` in one transaction on the writer connection, with synchronous=FULL when `durable`.
  absl::Status WriteTransaction(bool durable, const std::function<absl::Status()>& body);
  void ForgetTokens();
  absl::StatusOr<PruneCounts> PruneLocked();  // mu_ held
  void CountWriteAndMaybePrune();             // mu_ held

  std::mutex mu_;                   // guards db_ (the writer connection)
  std::unique_ptr<SqliteDb> db_;
  std::unique_ptr<ReaderPool> readers_;
  int schema_version_;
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
};

}  // namespace binpick::store
