#include "server/store/store.h"

#include <chrono>
#include <filesystem>

#include <sqlite3.h>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "server/store/reader_pool.h"
#include "server/store/sqlite_db.h"

namespace binpick::store {
namespace {

int64_t NowMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

absl::StatusOr<int> AppliedVersion(SqliteDb& db) {
  if (absl::Status s = db.Exec(
          "CREATE TABLE IF NOT EXISTS schema_migrations (version INTEGER PRIMARY KEY, name TEXT NOT NULL, "
          "applied_time_us INTEGER NOT NULL)");
      !s.ok()) {
    return s;
  }
  absl::StatusOr<Statement> q = db.Prepare("SELECT COALESCE(MAX(version), 0) FROM schema_migrations");
  if (!q.ok()) return q.status();
  absl::StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  return static_cast<int>(q->ColumnInt(0));
}

StoredResource ReadResource(const Statement& q) {
  StoredResource r;
  r.name = q.ColumnText(0);
  r.collection = q.ColumnText(1);
  r.parent = q.ColumnText(2);
  r.revision = q.ColumnInt(3);
  r.body = q.ColumnBlob(4);
  r.create_time_us = q.ColumnInt(5);
  r.update_time_us = q.ColumnInt(6);
  return r;
}

constexpr char kSelectResource[] =
    "SELECT name, collection, COALESCE(parent, ''), revision, body, create_time_us, update_time_us FROM resources";

// Mesh bytes, stored once per sha256.
absl::Status WriteMeshes(SqliteDb& db, const std::vector<MeshBlob>& meshes) {
  for (const MeshBlob& mesh : meshes) {
    absl::StatusOr<Statement> ins =
        db.Prepare("INSERT OR IGNORE INTO meshes (sha256, data, size_bytes) VALUES (?, ?, ?)");
    if (!ins.ok()) return ins.status();
    if (absl::Status s =
            ins->Bind(1, mesh.sha256).BindBlob(2, mesh.data).Bind(3, static_cast<int64_t>(mesh.data.size())).Run();
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

// A new resource at revision 1 (its parent must exist).
absl::Status InsertFirstRevision(SqliteDb& db, int64_t now_us, StoredResource* r) {
  if (!r->parent.empty()) {
    absl::StatusOr<Statement> p = db.Prepare("SELECT 1 FROM resources WHERE name = ?");
    if (!p.ok()) return p.status();
    p->Bind(1, r->parent);
    absl::StatusOr<bool> found = p->Step();
    if (!found.ok()) return found.status();
    if (!*found) return absl::NotFoundError(absl::StrCat("parent ", r->parent, " does not exist"));
  }
  absl::StatusOr<Statement> ins = db.Prepare(
      "INSERT INTO resources (name, collection, parent, revision, body, create_time_us, update_time_us) "
      "VALUES (?, ?, ?, 1, ?, ?, ?)");
  if (!ins.ok()) return ins.status();
  ins->Bind(1, r->name).Bind(2, r->collection).BindBlob(4, r->body).Bind(5, now_us).Bind(6, now_us);
  if (r->parent.empty()) ins->BindNull(3); else ins->Bind(3, r->parent);
  if (absl::Status s = ins->Run(); !s.ok()) {
    if (absl::IsAlreadyExists(s)) return absl::AlreadyExistsError(absl::StrCat(r->name, " already exists"));
    return s;
  }
  r->revision = 1;
  r->create_time_us = now_us;
  return absl::OkStatus();
}

// The stored revision (which must be `expected_revision`) moves to the history; *r becomes the next one and its
// references are rewritten by the caller.
absl::Status WriteNextRevision(SqliteDb& db, int64_t expected_revision, int64_t now_us, StoredResource* r) {
  absl::StatusOr<Statement> cur =
      db.Prepare("SELECT revision, body, create_time_us, update_time_us FROM resources WHERE name = ?");
  if (!cur.ok()) return cur.status();
  cur->Bind(1, r->name);
  absl::StatusOr<bool> found = cur->Step();
  if (!found.ok()) return found.status();
  if (!*found) return absl::NotFoundError(absl::StrCat(r->name, " does not exist"));
  const int64_t revision = cur->ColumnInt(0);
  if (revision != expected_revision) {
    return absl::AbortedError(absl::StrCat(r->name, " is at revision ", revision, ", not ", expected_revision,
                                           ": someone else changed it; read it again and retry"));
  }
  absl::StatusOr<Statement> hist = db.Prepare(
      "INSERT INTO resource_history (name, revision, body, create_time_us, update_time_us) VALUES (?, ?, ?, ?, ?)");
  if (!hist.ok()) return hist.status();
  r->create_time_us = cur->ColumnInt(2);
  if (absl::Status s = hist->Bind(1, r->name)
                           .Bind(2, revision)
                           .BindBlob(3, cur->ColumnBlob(1))
                           .Bind(4, r->create_time_us)
                           .Bind(5, cur->ColumnInt(3))
                           .Run();
      !s.ok()) {
    return s;
  }
  absl::StatusOr<Statement> upd =
      db.Prepare("UPDATE resources SET revision = ?, body = ?, update_time_us = ? WHERE name = ?");
  if (!upd.ok()) return upd.status();
  if (absl::Status s = upd->Bind(1, revision + 1).BindBlob(2, r->body).Bind(3, now_us).Bind(4, r->name).Run();
      !s.ok()) {
    return s;
  }
  r->revision = revision + 1;
  absl::StatusOr<Statement> del = db.Prepare("DELETE FROM resource_refs WHERE from_name = ?");
  if (!del.ok()) return del.status();
  return del->Bind(1, r->name).Run();
}

// The resources `from` names (NotFound for one that does not exist).
absl::Status WriteRefs(SqliteDb& db, const std::string& from, const std::vector<std::string>& refs) {
  for (const std::string& to : refs) {
    absl::StatusOr<Statement> ref = db.Prepare("INSERT OR IGNORE INTO resource_refs (from_name, to_name) VALUES (?, ?)");
    if (!ref.ok()) return ref.status();
    if (absl::Status s = ref->Bind(1, from).Bind(2, to).Run(); !s.ok()) {
      if (absl::IsFailedPrecondition(s)) return absl::NotFoundError(absl::StrCat(to, " does not exist"));
      return s;
    }
  }
  return absl::OkStatus();
}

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

// Applies the built-in migrations above the applied version up to `target`; returns the version reached.
absl::StatusOr<int> ApplyMigrations(SqliteDb& sql, int applied, int target) {
  int version = applied;
  for (const Migration& m : BuiltInMigrations()) {
    if (m.version <= version || m.version > target) continue;
    absl::Status s = sql.InTransaction([&]() -> absl::Status {
      if (absl::Status e = sql.Exec(m.sql); !e.ok()) return e;
      absl::StatusOr<Statement> ins =
          sql.Prepare("INSERT INTO schema_migrations (version, name, applied_time_us) VALUES (?, ?, ?)");
      if (!ins.ok()) return ins.status();
      return ins->Bind(1, int64_t{m.version}).Bind(2, m.name).Bind(3, NowMicros()).Run();
    });
    if (!s.ok()) {
      return absl::InternalError(absl::StrCat("migration ", m.name, " failed and was rolled back: ", s.message()));
    }
    version = m.version;
  }
  return version;
}

}  // namespace

Store::Store(std::unique_ptr<SqliteDb> db, const StoreOptions& options, int schema_version)
    : db_(std::move(db)),
      readers_(std::make_unique<ReaderPool>(options.path, options.vfs, options.busy_timeout_ms)),
      schema_version_(schema_version),
      retain_days_(options.retain_days),
      retain_per_cell_(options.retain_per_cell),
      token_cache_ttl_(options.token_cache_ttl_ms) {}
Store::~Store() = default;

absl::StatusOr<std::unique_ptr<Store>> Store::Open(const StoreOptions& options) {
  absl::StatusOr<std::unique_ptr<SqliteDb>> db = SqliteDb::Open(options.path, options.vfs);
  if (!db.ok()) return db.status();
  SqliteDb& sql = **db;
  if (absl::Status s = ConfigureWriter(sql, options); !s.ok()) return s;
  absl::StatusOr<int> applied = AppliedVersion(sql);
  if (!applied.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("database '", options.path, "' is not a binpick database: ", applied.status().message()));
  }
  const std::vector<Migration>& migrations = BuiltInMigrations();
  const int known = migrations.empty() ? 0 : migrations.back().version;
  if (*applied > known) {
    return absl::FailedPreconditionError(absl::StrCat(
        "database '", options.path, "' has schema version ", *applied, " but this binpickd knows only up to ", known,
        ": it was written by a newer binpickd. Run that version, or point --db at another file"));
  }
  absl::StatusOr<int> version =
      ApplyMigrations(sql, *applied, options.migrate_up_to > 0 ? options.migrate_up_to : known);
  if (!version.ok()) return version.status();
  std::unique_ptr<Store> store(new Store(std::move(*db), options, *version));
  // One reader opened and used now (then kept idle): readers can open and read the file, and single-threaded use
  // needs no other connection.
  absl::StatusOr<ReaderPool::Lease> reader = store->readers_->Acquire();
  if (!reader.ok()) return reader.status();
  {
    absl::StatusOr<Statement> q = reader->db().Prepare("SELECT COUNT(*) FROM schema_migrations");
    if (!q.ok()) return q.status();
    if (absl::StatusOr<bool> row = q->Step(); !row.ok()) return row.status();
  }
  reader = absl::UnavailableError("released");
  return store;
}

absl::StatusOr<StoredResource> Store::Get(const std::string& name, int64_t revision) {
  absl::StatusOr<ReaderPool::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  SqliteDb& db = reader->db();
  absl::StatusOr<Statement> q = db.Prepare(absl::StrCat(kSelectResource, " WHERE name = ?"));
  if (!q.ok()) return q.status();
  q->Bind(1, name);
  absl::StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::NotFoundError(absl::StrCat(name, " does not exist"));
  StoredResource current = ReadResource(*q);
  if (revision == 0 || revision == current.revision) return current;
  absl::StatusOr<Statement> h = db.Prepare(
      "SELECT body, create_time_us, update_time_us FROM resource_history WHERE name = ? AND revision = ?");
  if (!h.ok()) return h.status();
  h->Bind(1, name).Bind(2, revision);
  row = h->Step();
  if (!row.ok()) return row.status();
  if (!*row) {
    return absl::NotFoundError(
        absl::StrCat(name, " has no revision ", revision, " (current revision is ", current.revision, ")"));
  }
  current.revision = revision;
  current.body = h->ColumnBlob(0);
  current.create_time_us = h->ColumnInt(1);
  current.update_time_us = h->ColumnInt(2);
  return current;
}

absl::StatusOr<ListPage> Store::List(const std::string& collection, const std::string& parent, int page_size,
                                     const std::string& page_token) {
  std::string after;
  if (!page_token.empty()) {
    std::string decoded;
    std::vector<std::string> parts;
    if (absl::WebSafeBase64Unescape(page_token, &decoded)) parts = absl::StrSplit(decoded, '\n');
    if (parts.size() != 3 || parts[0] != collection || parts[1] != parent) {
      return absl::InvalidArgumentError("page_token is not a token of this listing; start again without it");
    }
    after = parts[2];
  }
  absl::StatusOr<ReaderPool::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  SqliteDb& db = reader->db();
  absl::StatusOr<Statement> q = db.Prepare(absl::StrCat(
      kSelectResource, " WHERE collection = ? AND COALESCE(parent, '') = ? AND name > ? ORDER BY name LIMIT ?"));
  if (!q.ok()) return q.status();
  q->Bind(1, collection).Bind(2, parent).Bind(3, after).Bind(4, int64_t{page_size} + 1);
  ListPage page;
  for (;;) {
    absl::StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    page.resources.push_back(ReadResource(*q));
  }
  if (static_cast<int>(page.resources.size()) > page_size) {
    page.resources.pop_back();
    page.next_page_token =
        absl::WebSafeBase64Escape(absl::StrCat(collection, "\n", parent, "\n", page.resources.back().name));
  }
  return page;
}

absl::StatusOr<std::string> Store::GetMesh(const std::string& sha256) {
  absl::StatusOr<ReaderPool::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  SqliteDb& db = reader->db();
  absl::StatusOr<Statement> q = db.Prepare("SELECT data FROM meshes WHERE sha256 = ?");
  if (!q.ok()) return q.status();
  q->Bind(1, sha256);
  absl::StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::DataLossError(absl::StrCat("mesh ", sha256, " is missing from the database"));
  return q->ColumnBlob(0);
}

absl::Status Store::WriteOne(ResourceWrite& write, int64_t now_us, StoredResource* out) {
  StoredResource& r = write.resource;
  if (absl::Status s = WriteMeshes(*db_, write.meshes); !s.ok()) return s;
  absl::Status written = write.expected_revision == 0 ? InsertFirstRevision(*db_, now_us, &r)
                                                      : WriteNextRevision(*db_, write.expected_revision, now_us, &r);
  if (!written.ok()) return written;
  if (absl::Status s = WriteRefs(*db_, r.name, write.refs); !s.ok()) return s;
  if (write.token_sha256.has_value()) {
    absl::StatusOr<Statement> tok =
        db_->Prepare("INSERT OR REPLACE INTO cell_tokens (cell, token_sha256, create_time_us) VALUES (?, ?, ?)");
    if (!tok.ok()) return tok.status();
    if (absl::Status s = tok->Bind(1, r.name).Bind(2, *write.token_sha256).Bind(3, now_us).Run(); !s.ok()) return s;
  }
  r.update_time_us = now_us;
  *out = r;
  return absl::OkStatus();
}

absl::Status Store::WriteTransaction(bool durable, const std::function<absl::Status()>& body) {
  if (durable) {
    if (absl::Status s = db_->Exec("PRAGMA synchronous=FULL"); !s.ok()) return s;
  }
  absl::Status status = db_->InTransaction(body);
  if (durable) db_->Exec("PRAGMA synchronous=NORMAL").IgnoreError();
  return status;
}

absl::StatusOr<std::vector<StoredResource>> Store::Write(std::vector<ResourceWrite> writes, bool durable) {
  bool grants_access = false;  // a cell or its token: synchronous=FULL like calibrations
  for (const ResourceWrite& w : writes) {
    grants_access = grants_access || w.token_sha256.has_value() || w.resource.collection == "cells";
  }
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<StoredResource> stored(writes.size());
  const int64_t now_us = NowMicros();
  // The token cache is dropped before and after: no lookup in between can keep a replaced token.
  if (grants_access) ForgetTokens();
  absl::Status status = WriteTransaction(durable || grants_access, [&]() -> absl::Status {
    for (size_t i = 0; i < writes.size(); ++i) {
      if (absl::Status s = WriteOne(writes[i], now_us, &stored[i]); !s.ok()) return s;
    }
    return absl::OkStatus();
  });
  if (grants_access) ForgetTokens();
  if (!status.ok()) return status;
  CountWriteAndMaybePrune();
  return stored;
}

absl::Status Store::Delete(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  ForgetTokens();  // a deleted cell takes its token with it (before and after, as in Write)
  absl::Status status = WriteTransaction(/*durable=*/true, [&]() -> absl::Status {
    absl::StatusOr<Statement> refs = db_->Prepare(
        "SELECT from_name FROM resource_refs WHERE to_name = ? AND from_name <> ? ORDER BY from_name LIMIT 1");
    if (!refs.ok()) return refs.status();
    refs->Bind(1, name).Bind(2, name);
    absl::StatusOr<bool> referred = refs->Step();
    if (!referred.ok()) return referred.status();
    if (*referred) {
      return absl::FailedPreconditionError(absl::StrCat(name, " is used by ", refs->ColumnText(0),
                                                        ": change or delete that first"));
    }
    absl::StatusOr<Statement> del = db_->Prepare("DELETE FROM resources WHERE name = ?");
    if (!del.ok()) return del.status();
    if (absl::Status s = del->Bind(1, name).Run(); !s.ok()) return s;
    if (sqlite3_changes(db_->raw()) == 0) return absl::NotFoundError(absl::StrCat(name, " does not exist"));
    return absl::OkStatus();
  });
  ForgetTokens();
  return status;
}

absl::Status Store::RecordPickOutcome(const PickOutcome& o) {
  std::lock_guard<std::mutex> lock(mu_);
  absl::StatusOr<Statement> ins = db_->Prepare(
      "INSERT INTO pick_outcomes (cell, part, grasp_point, success, reason, x_m, y_m, z_m, time_us, attempted) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  if (!ins.ok()) return ins.status();
  ins->Bind(1, o.cell).Bind(2, o.part).Bind(3, o.grasp_point).Bind(4, int64_t{o.success && o.attempted});
  ins->Bind(5, o.reason).BindDouble(6, o.x_m).BindDouble(7, o.y_m).BindDouble(8, o.z_m).Bind(9, NowMicros());
  ins->Bind(10, int64_t{o.attempted});
  absl::Status s = ins->Run();
  if (absl::IsFailedPrecondition(s)) return absl::NotFoundError(absl::StrCat(o.cell, " does not exist"));
  if (s.ok()) CountWriteAndMaybePrune();
  return s;
}

absl::StatusOr<std::vector<PickOutcomeCount>> Store::CountPickOutcomes(const std::string& cell) {
  absl::StatusOr<ReaderPool::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  SqliteDb& db = reader->db();
  absl::StatusOr<Statement> q = db.Prepare(
      "SELECT part, grasp_point, SUM(attempted), SUM(success), SUM(1 - attempted) FROM pick_outcomes "
      "WHERE cell = ? "
      "GROUP BY part, grasp_point ORDER BY part, grasp_point");
  if (!q.ok()) return q.status();
  q->Bind(1, cell);
  std::vector<PickOutcomeCount> counts;
  for (;;) {
    absl::StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    counts.push_back({q->ColumnText(0), q->ColumnText(1), q->ColumnInt(2), q->ColumnInt(3), q->ColumnInt(4)});
  }
  return counts;
}

absl::StatusOr<std::vector<PickOutcome>> Store::RecentFailures(const std::string& cell, int64_t since_us) {
  absl::StatusOr<ReaderPool::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  SqliteDb& db = reader->db();
  absl::StatusOr<Statement> q = db.Prepare(
      "SELECT part, grasp_point, reason, x_m, y_m, z_m, time_us FROM pick_outcomes "
      "WHERE cell = ? AND success = 0 AND attempted = 1 AND time_us >= ? ORDER BY time_us DESC LIMIT 100");
  if (!q.ok()) return q.status();
  q->Bind(1, cell).Bind(2, since_us);
  std::vector<PickOutcome> failures;
  for (;;) {
    absl::StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    PickOutcome o;
    o.cell = cell;
    o.part = q->ColumnText(0);
    o.grasp_point = q->ColumnText(1);
    o.reason = q->ColumnText(2);
    o.x_m = q->ColumnDouble(3);
    o.y_m = q->ColumnDouble(4);
    o.z_m = q->ColumnDouble(5);
    o.time_us = q->ColumnInt(6);
    failures.push_back(std::move(o));
  }
  return failures;
}

absl::StatusOr<std::string> Store::CellOfToken(const std::string& token_sha256) {
  if (schema_version_ < 2) return absl::NotFoundError("no cell tokens in this schema");
  uint64_t generation = 0;  // a lookup that overlaps a ForgetTokens must not fill the cache with what it read
  {
    std::lock_guard<std::mutex> lock(token_mu_);
    const auto it = token_cells_.find(token_sha256);
    if (it != token_cells_.end() && std::chrono::steady_clock::now() < it->second.expires) return it->second.cell;
    generation = token_generation_;
  }
  absl::StatusOr<ReaderPool::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  SqliteDb& db = reader->db();
  absl::StatusOr<Statement> q = db.Prepare("SELECT cell FROM cell_tokens WHERE token_sha256 = ?");
  if (!q.ok()) return q.status();
  q->Bind(1, token_sha256);
  absl::StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::NotFoundError("unknown token");
  std::string cell = q->ColumnText(0);
  std::lock_guard<std::mutex> lock(token_mu_);
  if (generation == token_generation_) {
    token_cells_[token_sha256] = {cell, std::chrono::steady_clock::now() + token_cache_ttl_};
  }
  return cell;
}

absl::Status Store::Backup(const std::string& out_path) {
  if (std::filesystem::exists(out_path)) return absl::AlreadyExistsError(absl::StrCat(out_path, " exists"));
  absl::StatusOr<ReaderPool::Lease> reader = readers_->Acquire();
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

absl::StatusOr<PruneCounts> Store::Prune() {
  std::lock_guard<std::mutex> lock(mu_);
  return PruneLocked();
}

absl::StatusOr<PruneCounts> Store::PruneLocked() {
  writes_since_prune_ = 0;
  PruneCounts counts;
  if ((retain_days_ <= 0 && retain_per_cell_ <= 0) || schema_version_ < 3) return counts;
  const int64_t cutoff_us = NowMicros() - int64_t{retain_days_} * 86400 * 1000000;
  // A history row is the revision before another; it was superseded when that next revision was written.
  constexpr char kOldHistory[] =
      "DELETE FROM resource_history AS h WHERE COALESCE("
      "(SELECT n.update_time_us FROM resource_history n WHERE n.name = h.name AND n.revision = h.revision + 1), "
      "(SELECT r.update_time_us FROM resources r WHERE r.name = h.name AND r.revision = h.revision + 1)) < ?";
  constexpr char kBeyondPerCell[] =
      "DELETE FROM pick_outcomes WHERE id IN (SELECT id FROM (SELECT id, ROW_NUMBER() OVER "
      "(PARTITION BY cell ORDER BY id DESC) AS newer FROM pick_outcomes) WHERE newer > ?)";
  absl::Status status = db_->InTransaction([&]() -> absl::Status {
    auto run = [&](const char* sql, int64_t value, int64_t* deleted) -> absl::Status {
      absl::StatusOr<Statement> q = db_->Prepare(sql);
      if (!q.ok()) return q.status();
      if (absl::Status s = q->Bind(1, value).Run(); !s.ok()) return s;
      *deleted += sqlite3_changes(db_->raw());
      return absl::OkStatus();
    };
    absl::Status s = absl::OkStatus();
    if (retain_days_ > 0) s = run("DELETE FROM pick_outcomes WHERE time_us < ?", cutoff_us, &counts.outcomes);
    if (s.ok() && retain_days_ > 0) s = run(kOldHistory, cutoff_us, &counts.history);
    if (s.ok() && retain_per_cell_ > 0) s = run(kBeyondPerCell, retain_per_cell_, &counts.outcomes);
    return s;
  });
  if (!status.ok()) return status;
  return counts;
}

void Store::CountWriteAndMaybePrune() {
  if (++writes_since_prune_ < kPruneEveryWrites) return;
  // A failed prune leaves the rows for the next one; the write it follows has committed already.
  PruneLocked().IgnoreError();
}

void Store::ForgetTokens() {
  std::lock_guard<std::mutex> lock(token_mu_);
  token_cells_.clear();
  ++token_generation_;
}

}  // namespace binpick::store
