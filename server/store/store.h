#pragma once
// Store: the only code that touches the database. Holds resources (parts, grippers, cells, calibrations) as
// opaque serialized messages with their revision history, content-addressed mesh bytes, references between
// resources and cell tokens. Applies migrations/ at Open. Two backends behind this one interface, chosen by
// StoreOptions::path: a file path = SQLite (embedded, one server), postgresql://... = PostgreSQL (several
// servers sharing one catalog); both run the same SQL (server/store/sql_store.h).
// Thread-safe: one writer connection guarded by a mutex and a pool of reader connections, so reads never wait
// behind a write, however big. SQLite: WAL; cell and token writes and every delete are committed with
// synchronous=FULL (they grant or revoke access), as calibrations are. PostgreSQL: every commit is durable
// (synchronous_commit=on); an update locks the resource's row (SELECT ... FOR UPDATE), so of several writers on
// one revision exactly one wins and the others get Aborted, in this process or in another server.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace binpick::store {


// One migration: version N from migrations/000N_name.sql.
struct Migration {
  int version;
  std::string name;
  std::string sql;
};
// The migrations compiled into this binary, ascending by version.
const std::vector<Migration>& BuiltInMigrations();

struct StoreOptions {
  // SQLite file (created when missing), or a PostgreSQL URI "postgresql://user:password@host:port/database"
  // (libpq syntax; "postgres://" too; the database must exist, its tables are created).
  std::string path;
  int busy_timeout_ms = 5000;
  int migrate_up_to = 0;         // 0 = all built-in migrations (tests use lower values to make old databases)
  std::string vfs{};             // SQLite VFS name; "" = the default (tests name a fault-injecting one)
  int postgres_readers = 8;      // PostgreSQL: reader connections kept open (more are opened while busy)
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

// One grasp as a cell reported it: executed, or refused by the cell's own move check (attempted = false).
struct PickOutcome {
  std::string cell, part, grasp_point;
  bool success = false;
  std::string reason;
  double x_m = 0, y_m = 0, z_m = 0;  // TCP position in world
  int64_t time_us = 0;               // set by the store
  bool attempted = true;             // false: the cell did not send the move (NOT_ATTEMPTED); success is false
  std::string report_id;             // the client's id of the report; one row per (cell, report_id); "" = none
};

struct PickOutcomeCount {
  std::string part, grasp_point;
  int64_t attempts = 0, successes = 0;
  int64_t not_attempted = 0;  // reported NOT_ATTEMPTED: not in attempts
};

// The verdict of one drift check of a cell's active SENSOR_TO_WORLD calibration (VerifySensorToWorld): how far a
// new measurement of X_WS is from the active one. SI units.
struct DriftVerdict {
  std::string cell, calibration;  // the calibration that was checked, at calibration_revision
  int64_t calibration_revision = 0;
  double translation_m = 0, rotation_rad = 0, max_displacement_m = 0, rms_m = 0;
  bool alarm = false;             // over the drift thresholds: recalibrate
  int64_t time_us = 0;            // set by the store
};

// A cell's token hash as stored (the token itself is never stored).
struct CellToken {
  std::string cell, token_sha256;
  int64_t create_time_us = 0;
};

// The whole catalog of a database, for moving it to another one (binpick admin export/import).
struct Catalog {
  std::vector<StoredResource> resources;  // current revisions, parents before their children
  std::vector<StoredResource> history;    // every earlier revision (collection and parent as the current one)
  std::vector<MeshBlob> meshes;
  std::vector<std::pair<std::string, std::string>> refs;  // (from, to) as in ResourceWrite::refs
  std::vector<CellToken> tokens;
  std::vector<PickOutcome> outcomes;      // oldest first, with their time_us
  std::vector<DriftVerdict> drift_verdicts;  // each cell's last one, with its time_us, by cell
};

// `path` (StoreOptions::path) fit for a log: a PostgreSQL URI's password (user:PASSWORD@ or password=) as "***".
std::string DatabaseForLog(const std::string& path);

// Opened by Store::Open; the backend is named by StoreOptions::path.
class Store {
 public:
  // SQLite: opens the database, sets WAL (refused with FailedPrecondition when the file system cannot do WAL),
  // busy timeout and foreign keys, runs PRAGMA quick_check (DataLoss naming the file and what to do when it is
  // damaged). PostgreSQL: connects (Unavailable when the server cannot be reached) and takes an advisory lock
  // while it migrates, so servers starting together on an empty database apply each migration once. Both then
  // apply the missing migrations, each in its own transaction. FailedPrecondition when the database is newer
  // than this binary.
  static absl::StatusOr<std::unique_ptr<Store>> Open(const StoreOptions& options);
  virtual ~Store() = default;

  // Highest applied migration.
  virtual int schema_version() const = 0;

  // revision 0 = current. NotFound when the name or that revision does not exist.
  virtual absl::StatusOr<StoredResource> Get(const std::string& name, int64_t revision = 0) = 0;
  // Resources of `collection` under `parent` ("" = top level), by name. page_size in 1..1000.
  virtual absl::StatusOr<ListPage> List(const std::string& collection, const std::string& parent, int page_size,
                                        const std::string& page_token) = 0;
  virtual absl::StatusOr<std::string> GetMesh(const std::string& sha256) = 0;

  // Applies all writes in one transaction: each either creates (expected_revision == 0; AlreadyExists when taken,
  // NotFound when the parent is missing) or updates (Aborted on a revision mismatch, NotFound when missing) a
  // resource. Returns the resources as stored (revision, times). `durable` = synchronous=FULL for this commit
  // (SQLite; PostgreSQL commits are always durable).
  virtual absl::StatusOr<std::vector<StoredResource>> Write(std::vector<ResourceWrite> writes, bool durable) = 0;

  // Deletes a resource and (cascading) its children, history and token. NotFound when missing;
  // FailedPrecondition (naming the referrer) when another resource refers to it.
  virtual absl::Status Delete(const std::string& name) = 0;

  // Appends an outcome (NotFound when the cell does not exist). With a report_id at most once: the same outcome
  // under an id the cell already used is OK and adds no row (a retried report, also one sent to another replica at
  // the same time); a different outcome under it is AlreadyExists.
  virtual absl::Status RecordPickOutcome(const PickOutcome& outcome) = 0;
  // Attempts, successes and grasps not attempted per (part, grasp point) of a cell reported since `since_us` (Unix
  // epoch microseconds; 0 = all), ordered by part and grasp point.
  virtual absl::StatusOr<std::vector<PickOutcomeCount>> CountPickOutcomes(const std::string& cell,
                                                                          int64_t since_us = 0) = 0;
  // The cell's failed attempts reported since `since_us` (Unix epoch microseconds), newest first; grasps not
  // attempted are not failures.
  virtual absl::StatusOr<std::vector<PickOutcome>> RecentFailures(const std::string& cell, int64_t since_us) = 0;

  // Keeps `verdict` as its cell's last drift verdict (replacing the one before; NotFound when the cell does not
  // exist). FailedPrecondition on a database older than schema 5.
  virtual absl::Status RecordDriftVerdict(const DriftVerdict& verdict) = 0;
  // The cell's last drift verdict, or nullopt when none was recorded (or the schema is older than 5).
  virtual absl::StatusOr<std::optional<DriftVerdict>> LastDriftVerdict(const std::string& cell) = 0;

  // Applies the retention of StoreOptions now, in one transaction.
  virtual absl::StatusOr<PruneCounts> Prune() = 0;
  static constexpr int kPruneEveryWrites = 100;

  // SQLite: a consistent copy of the whole database written to the new file `out_path` (sqlite3 backup API on a
  // connection of its own, in one step: writes go on meanwhile and are not in the copy), checked with
  // PRAGMA quick_check before it is reported done. AlreadyExists when `out_path` exists.
  // PostgreSQL: Unimplemented, saying to use pg_dump.
  virtual absl::Status Backup(const std::string& out_path) = 0;

  // The cell name whose token hashes to `token_sha256`, or NotFound. Cached for token_cache_ttl_ms; the cache
  // is dropped whenever a token is written or anything is deleted, by this process or (PostgreSQL: LISTEN/NOTIFY,
  // PgTokenListener) by another one on the same database; SQLite files shared by several processes rely on the TTL.
  virtual absl::StatusOr<std::string> CellOfToken(const std::string& token_sha256) = 0;

  // Everything in the database, read in one snapshot (writes go on meanwhile and are not in it).
  virtual absl::StatusOr<Catalog> Export() = 0;
  // Writes `catalog` into this database with its revisions, times, token hashes, outcomes and drift verdicts
  // unchanged, in one transaction. FailedPrecondition when the database holds any resource, mesh or outcome already.
  virtual absl::Status Import(const Catalog& catalog) = 0;
};

}  // namespace binpick::store
