#include "server/store/sql_store.h"

#include <algorithm>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace binpick::store {

int64_t NowMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

namespace {

template <class Db>
absl::StatusOr<int> AppliedVersion(Db& db) {
  if (absl::Status s = db.Exec(Dialect(
          db, "CREATE TABLE IF NOT EXISTS schema_migrations (version INTEGER PRIMARY KEY, name TEXT NOT NULL, "
              "applied_time_us INTEGER NOT NULL)"));
      !s.ok()) {
    return s;
  }
  absl::StatusOr<typename Db::Stmt> q = db.Prepare("SELECT COALESCE(MAX(version), 0) FROM schema_migrations");
  if (!q.ok()) return q.status();
  absl::StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  return static_cast<int>(q->ColumnInt(0));
}

template <class Stmt>
StoredResource ReadResource(const Stmt& q) {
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

// Runs `q` and calls `each` for every row.
template <class Stmt, class Each>
absl::Status ForEachRow(Stmt& q, Each each) {
  for (;;) {
    absl::StatusOr<bool> row = q.Step();
    if (!row.ok()) return row.status();
    if (!*row) return absl::OkStatus();
    each(q);
  }
}

// Mesh bytes, stored once per sha256.
template <class Db>
absl::Status WriteMeshes(Db& db, const std::vector<MeshBlob>& meshes) {
  for (const MeshBlob& mesh : meshes) {
    absl::StatusOr<typename Db::Stmt> ins =
        db.Prepare("INSERT INTO meshes (sha256, data, size_bytes) VALUES (?, ?, ?) ON CONFLICT DO NOTHING");
    if (!ins.ok()) return ins.status();
    if (absl::Status s =
            ins->Bind(1, mesh.sha256).BindBlob(2, mesh.data).Bind(3, static_cast<int64_t>(mesh.data.size())).Run();
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

// Inserts `r` as it is (revision and times included) into resources.
template <class Db>
absl::Status InsertResourceRow(Db& db, const StoredResource& r) {
  absl::StatusOr<typename Db::Stmt> ins = db.Prepare(
      "INSERT INTO resources (name, collection, parent, revision, body, create_time_us, update_time_us) "
      "VALUES (?, ?, ?, ?, ?, ?, ?)");
  if (!ins.ok()) return ins.status();
  ins->Bind(1, r.name).Bind(2, r.collection).Bind(4, r.revision).BindBlob(5, r.body);
  ins->Bind(6, r.create_time_us).Bind(7, r.update_time_us);
  if (r.parent.empty()) ins->BindNull(3); else ins->Bind(3, r.parent);
  return ins->Run();
}

// A new resource at revision 1 (its parent must exist).
template <class Db>
absl::Status InsertFirstRevision(Db& db, int64_t now_us, StoredResource* r) {
  if (!r->parent.empty()) {
    absl::StatusOr<typename Db::Stmt> p = db.Prepare("SELECT 1 FROM resources WHERE name = ?");
    if (!p.ok()) return p.status();
    p->Bind(1, r->parent);
    absl::StatusOr<bool> found = p->Step();
    if (!found.ok()) return found.status();
    if (!*found) return absl::NotFoundError(absl::StrCat("parent ", r->parent, " does not exist"));
  }
  r->revision = 1;
  r->create_time_us = now_us;
  r->update_time_us = now_us;
  if (absl::Status s = InsertResourceRow(db, *r); !s.ok()) {
    if (absl::IsAlreadyExists(s)) return absl::AlreadyExistsError(absl::StrCat(r->name, " already exists"));
    // The parent was deleted between the check and the insert (another server).
    if (absl::IsFailedPrecondition(s)) return absl::NotFoundError(absl::StrCat("parent ", r->parent, " does not exist"));
    return s;
  }
  return absl::OkStatus();
}

template <class Db>
absl::Status InsertHistoryRow(Db& db, const std::string& name, int64_t revision, std::string_view body,
                              int64_t create_time_us, int64_t update_time_us) {
  absl::StatusOr<typename Db::Stmt> hist = db.Prepare(
      "INSERT INTO resource_history (name, revision, body, create_time_us, update_time_us) VALUES (?, ?, ?, ?, ?)");
  if (!hist.ok()) return hist.status();
  return hist->Bind(1, name).Bind(2, revision).BindBlob(3, body).Bind(4, create_time_us).Bind(5, update_time_us).Run();
}

// The stored revision (which must be `expected_revision`) moves to the history; *r becomes the next one and its
// references are rewritten by the caller. The row is read FOR UPDATE (PostgreSQL): a concurrent writer of the
// same resource waits for this transaction and then reads the revision it wrote.
template <class Db>
absl::Status WriteNextRevision(Db& db, int64_t expected_revision, int64_t now_us, StoredResource* r) {
  absl::StatusOr<typename Db::Stmt> cur = db.Prepare(absl::StrCat(
      "SELECT revision, body, create_time_us, update_time_us FROM resources WHERE name = ?", ForUpdate(db)));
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
  r->create_time_us = cur->ColumnInt(2);
  if (absl::Status s = InsertHistoryRow(db, r->name, revision, cur->ColumnBlob(1), r->create_time_us,
                                        cur->ColumnInt(3));
      !s.ok()) {
    return s;
  }
  absl::StatusOr<typename Db::Stmt> upd =
      db.Prepare("UPDATE resources SET revision = ?, body = ?, update_time_us = ? WHERE name = ?");
  if (!upd.ok()) return upd.status();
  if (absl::Status s = upd->Bind(1, revision + 1).BindBlob(2, r->body).Bind(3, now_us).Bind(4, r->name).Run();
      !s.ok()) {
    return s;
  }
  r->revision = revision + 1;
  r->update_time_us = now_us;
  absl::StatusOr<typename Db::Stmt> del = db.Prepare("DELETE FROM resource_refs WHERE from_name = ?");
  if (!del.ok()) return del.status();
  return del->Bind(1, r->name).Run();
}

// The resources `from` names (NotFound for one that does not exist).
template <class Db>
absl::Status WriteRefs(Db& db, const std::string& from, const std::vector<std::string>& refs) {
  for (const std::string& to : refs) {
    absl::StatusOr<typename Db::Stmt> ref =
        db.Prepare("INSERT INTO resource_refs (from_name, to_name) VALUES (?, ?) ON CONFLICT DO NOTHING");
    if (!ref.ok()) return ref.status();
    if (absl::Status s = ref->Bind(1, from).Bind(2, to).Run(); !s.ok()) {
      if (absl::IsFailedPrecondition(s)) return absl::NotFoundError(absl::StrCat(to, " does not exist"));
      return s;
    }
  }
  return absl::OkStatus();
}

template <class Db>
absl::Status WriteToken(Db& db, const CellToken& token) {
  absl::StatusOr<typename Db::Stmt> tok = db.Prepare(
      "INSERT INTO cell_tokens (cell, token_sha256, create_time_us) VALUES (?, ?, ?) ON CONFLICT (cell) DO UPDATE "
      "SET token_sha256 = excluded.token_sha256, create_time_us = excluded.create_time_us");
  if (!tok.ok()) return tok.status();
  return tok->Bind(1, token.cell).Bind(2, token.token_sha256).Bind(3, token.create_time_us).Run();
}

// The columns of a drift verdict, in the order DriftVerdictOfRow reads them.
constexpr char kSelectDriftVerdict[] =
    "SELECT cell, calibration, calibration_revision, translation_m, rotation_rad, max_displacement_m, rms_m, alarm, "
    "time_us FROM drift_verdicts";

template <class Row>
DriftVerdict DriftVerdictOfRow(const Row& q) {
  return DriftVerdict{q.ColumnText(0),   q.ColumnText(1),   q.ColumnInt(2),      q.ColumnDouble(3), q.ColumnDouble(4),
                      q.ColumnDouble(5), q.ColumnDouble(6), q.ColumnInt(7) != 0, q.ColumnInt(8)};
}

// Keeps `v` (with its time_us) as its cell's last drift verdict, replacing the one before.
template <class Db>
absl::Status WriteDriftVerdict(Db& db, const DriftVerdict& v) {
  absl::StatusOr<typename Db::Stmt> upsert = db.Prepare(
      "INSERT INTO drift_verdicts (cell, calibration, calibration_revision, translation_m, rotation_rad, "
      "max_displacement_m, rms_m, alarm, time_us) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT (cell) DO UPDATE "
      "SET calibration = excluded.calibration, calibration_revision = excluded.calibration_revision, "
      "translation_m = excluded.translation_m, rotation_rad = excluded.rotation_rad, "
      "max_displacement_m = excluded.max_displacement_m, rms_m = excluded.rms_m, alarm = excluded.alarm, "
      "time_us = excluded.time_us");
  if (!upsert.ok()) return upsert.status();
  upsert->Bind(1, v.cell).Bind(2, v.calibration).Bind(3, v.calibration_revision).BindDouble(4, v.translation_m);
  upsert->BindDouble(5, v.rotation_rad).BindDouble(6, v.max_displacement_m).BindDouble(7, v.rms_m);
  upsert->Bind(8, int64_t{v.alarm}).Bind(9, v.time_us);
  return upsert->Run();
}

// Inserts `o`; with `once`, nothing when the cell already has a row under o.report_id (the partial unique index of
// migration 6; PostgreSQL waits for a concurrent insert of the same key to commit, then does nothing).
template <class Db>
absl::Status InsertOutcome(Db& db, const PickOutcome& o, bool once = false) {
  absl::StatusOr<typename Db::Stmt> ins = db.Prepare(absl::StrCat(
      "INSERT INTO pick_outcomes (cell, part, grasp_point, success, reason, x_m, y_m, z_m, time_us, attempted, "
      "report_id) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      once ? " ON CONFLICT (cell, report_id) WHERE report_id <> '' DO NOTHING" : ""));
  if (!ins.ok()) return ins.status();
  ins->Bind(1, o.cell).Bind(2, o.part).Bind(3, o.grasp_point).Bind(4, int64_t{o.success && o.attempted});
  ins->Bind(5, o.reason).BindDouble(6, o.x_m).BindDouble(7, o.y_m).BindDouble(8, o.z_m).Bind(9, o.time_us);
  ins->Bind(10, int64_t{o.attempted}).Bind(11, o.report_id);
  return ins->Run();
}

// Records `o` (with a report_id) at most once: OK when the row under its id is this outcome (just inserted, or
// stored by an earlier attempt of the same report), AlreadyExists when it is another one.
template <class Db>
absl::Status InsertOutcomeOnce(Db& db, const PickOutcome& o) {
  if (absl::Status s = InsertOutcome(db, o, /*once=*/true); !s.ok()) return s;
  absl::StatusOr<typename Db::Stmt> q = db.Prepare(
      "SELECT part, grasp_point, success, reason, x_m, y_m, z_m, attempted FROM pick_outcomes "
      "WHERE cell = ? AND report_id = ?");
  if (!q.ok()) return q.status();
  q->Bind(1, o.cell).Bind(2, o.report_id);
  absl::StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::InternalError(absl::StrCat("the outcome ", o.report_id, " of ", o.cell, " was not stored"));
  const bool same = q->ColumnText(0) == o.part && q->ColumnText(1) == o.grasp_point &&
                    (q->ColumnInt(2) != 0) == (o.success && o.attempted) && q->ColumnText(3) == o.reason &&
                    q->ColumnDouble(4) == o.x_m && q->ColumnDouble(5) == o.y_m && q->ColumnDouble(6) == o.z_m &&
                    (q->ColumnInt(7) != 0) == o.attempted;
  if (same) return absl::OkStatus();
  return absl::AlreadyExistsError(absl::StrCat(
      o.cell, " already reported another outcome under report_id \"", o.report_id, "\" (", q->ColumnText(0), " ",
      q->ColumnText(1), ", success ", q->ColumnInt(2), ", attempted ", q->ColumnInt(7),
      "): a retry must send the same report, a new report needs a new report_id"));
}

// Applies the built-in migrations above the applied version up to `target`; returns the version reached.
// Each transaction reads the applied version again first: another server opening the same new database at the
// same time may have applied this migration since (SQLite's BEGIN IMMEDIATE, PostgreSQL's advisory lock
// serialise them; without the second look the later one failed with "table ... already exists").
template <class Db>
absl::StatusOr<int> ApplyMigrations(Db& sql, int applied, int target) {
  int version = applied;
  for (const Migration& m : BuiltInMigrations()) {
    if (m.version <= version || m.version > target) continue;
    absl::Status s = sql.InTransaction([&]() -> absl::Status {
      absl::StatusOr<typename Db::Stmt> done =
          sql.Prepare("SELECT COUNT(*) FROM schema_migrations WHERE version = ?");
      if (!done.ok()) return done.status();
      done->Bind(1, int64_t{m.version});
      if (absl::StatusOr<bool> row = done->Step(); !row.ok()) return row.status();
      if (done->ColumnInt(0) > 0) return absl::OkStatus();  // applied by the other server meanwhile
      if (absl::Status e = sql.Exec(Dialect(sql, m.sql)); !e.ok()) return e;
      absl::StatusOr<typename Db::Stmt> ins =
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

// Depth of a resource name ("parts/p" 1, "cells/c/calibrations/k" 3): parents sort before their children.
int Depth(const std::string& name) { return static_cast<int>(std::count(name.begin(), name.end(), '/')); }

}  // namespace

template <class Db>
absl::StatusOr<int> Migrate(Db& db, const StoreOptions& options, const std::string& where) {
  absl::StatusOr<int> applied = AppliedVersion(db);
  if (!applied.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("database '", where, "' is not a binpick database: ", applied.status().message()));
  }
  const std::vector<Migration>& migrations = BuiltInMigrations();
  const int known = migrations.empty() ? 0 : migrations.back().version;
  if (*applied > known) {
    return absl::FailedPreconditionError(absl::StrCat(
        "database '", where, "' has schema version ", *applied, " but this binpickd knows only up to ", known,
        ": it was written by a newer binpickd. Run that version, or point --db at another database"));
  }
  return ApplyMigrations(db, *applied, options.migrate_up_to > 0 ? options.migrate_up_to : known);
}

template <class Db>
SqlStore<Db>::SqlStore(std::unique_ptr<Db> writer, std::unique_ptr<ReaderPool<Db>> readers,
                       const StoreOptions& options, int schema_version)
    : db_(std::move(writer)),
      readers_(std::move(readers)),
      schema_version_(schema_version),
      retain_days_(options.retain_days),
      retain_per_cell_(options.retain_per_cell),
      token_cache_ttl_(options.token_cache_ttl_ms) {}

template <class Db>
absl::StatusOr<StoredResource> SqlStore<Db>::Get(const std::string& name, int64_t revision) {
  absl::StatusOr<typename ReaderPool<Db>::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  Db& db = reader->db();
  absl::StatusOr<typename Db::Stmt> q = db.Prepare(absl::StrCat(kSelectResource, " WHERE name = ?"));
  if (!q.ok()) return q.status();
  q->Bind(1, name);
  absl::StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::NotFoundError(absl::StrCat(name, " does not exist"));
  StoredResource current = ReadResource(*q);
  if (revision == 0 || revision == current.revision) return current;
  absl::StatusOr<typename Db::Stmt> h = db.Prepare(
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

template <class Db>
absl::StatusOr<ListPage> SqlStore<Db>::List(const std::string& collection, const std::string& parent, int page_size,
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
  absl::StatusOr<typename ReaderPool<Db>::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  absl::StatusOr<typename Db::Stmt> q = reader->db().Prepare(absl::StrCat(
      kSelectResource, " WHERE collection = ? AND COALESCE(parent, '') = ? AND name > ? ORDER BY name LIMIT ?"));
  if (!q.ok()) return q.status();
  q->Bind(1, collection).Bind(2, parent).Bind(3, after).Bind(4, int64_t{page_size} + 1);
  ListPage page;
  if (absl::Status s = ForEachRow(*q, [&](const auto& row) { page.resources.push_back(ReadResource(row)); });
      !s.ok()) {
    return s;
  }
  if (static_cast<int>(page.resources.size()) > page_size) {
    page.resources.pop_back();
    page.next_page_token =
        absl::WebSafeBase64Escape(absl::StrCat(collection, "\n", parent, "\n", page.resources.back().name));
  }
  return page;
}

template <class Db>
absl::StatusOr<std::string> SqlStore<Db>::GetMesh(const std::string& sha256) {
  absl::StatusOr<typename ReaderPool<Db>::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  absl::StatusOr<typename Db::Stmt> q = reader->db().Prepare("SELECT data FROM meshes WHERE sha256 = ?");
  if (!q.ok()) return q.status();
  q->Bind(1, sha256);
  absl::StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::DataLossError(absl::StrCat("mesh ", sha256, " is missing from the database"));
  return q->ColumnBlob(0);
}

template <class Db>
absl::Status SqlStore<Db>::WriteOne(ResourceWrite& write, int64_t now_us, StoredResource* out) {
  StoredResource& r = write.resource;
  if (absl::Status s = WriteMeshes(*db_, write.meshes); !s.ok()) return s;
  absl::Status written = write.expected_revision == 0 ? InsertFirstRevision(*db_, now_us, &r)
                                                      : WriteNextRevision(*db_, write.expected_revision, now_us, &r);
  if (!written.ok()) return written;
  if (absl::Status s = WriteRefs(*db_, r.name, write.refs); !s.ok()) return s;
  if (write.token_sha256.has_value()) {
    if (absl::Status s = WriteToken(*db_, {r.name, *write.token_sha256, now_us}); !s.ok()) return s;
  }
  *out = r;
  return absl::OkStatus();
}

template <class Db>
absl::Status SqlStore<Db>::WriteTransaction(bool durable, const std::function<absl::Status()>& body) {
  if (durable) {
    if (absl::Status s = SetDurable(*db_, true); !s.ok()) return s;
  }
  absl::Status status = db_->InTransaction(body);
  if (durable) SetDurable(*db_, false).IgnoreError();
  return status;
}

template <class Db>
absl::StatusOr<std::vector<StoredResource>> SqlStore<Db>::Write(std::vector<ResourceWrite> writes, bool durable) {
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
    return grants_access ? NotifyTokensChanged(*db_) : absl::OkStatus();
  });
  if (grants_access) ForgetTokens();
  if (!status.ok()) return status;
  CountWriteAndMaybePrune();
  return stored;
}

template <class Db>
absl::Status SqlStore<Db>::Delete(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  ForgetTokens();  // a deleted cell takes its token with it (before and after, as in Write)
  absl::Status status = WriteTransaction(/*durable=*/true, [&]() -> absl::Status {
    absl::StatusOr<typename Db::Stmt> refs = db_->Prepare(
        "SELECT from_name FROM resource_refs WHERE to_name = ? AND from_name <> ? ORDER BY from_name LIMIT 1");
    if (!refs.ok()) return refs.status();
    refs->Bind(1, name).Bind(2, name);
    absl::StatusOr<bool> referred = refs->Step();
    if (!referred.ok()) return referred.status();
    if (*referred) {
      return absl::FailedPreconditionError(absl::StrCat(name, " is used by ", refs->ColumnText(0),
                                                        ": change or delete that first"));
    }
    absl::StatusOr<typename Db::Stmt> del = db_->Prepare("DELETE FROM resources WHERE name = ?");
    if (!del.ok()) return del.status();
    if (absl::Status s = del->Bind(1, name).Run(); !s.ok()) return s;
    if (Changes(*db_) == 0) return absl::NotFoundError(absl::StrCat(name, " does not exist"));
    return NotifyTokensChanged(*db_);  // the resource may be a cell (or hold one): its token went with it
  });
  ForgetTokens();
  return status;
}

template <class Db>
absl::Status SqlStore<Db>::RecordPickOutcome(const PickOutcome& outcome) {
  std::lock_guard<std::mutex> lock(mu_);
  PickOutcome stamped = outcome;
  stamped.time_us = NowMicros();
  absl::Status s = stamped.report_id.empty()
                       ? InsertOutcome(*db_, stamped)
                       : WriteTransaction(/*durable=*/false, [&] { return InsertOutcomeOnce(*db_, stamped); });
  if (absl::IsFailedPrecondition(s)) return absl::NotFoundError(absl::StrCat(outcome.cell, " does not exist"));
  if (s.ok()) CountWriteAndMaybePrune();
  return s;
}

template <class Db>
absl::Status SqlStore<Db>::RecordDriftVerdict(const DriftVerdict& v) {
  if (schema_version_ < 5) return absl::FailedPreconditionError("this database's schema keeps no drift verdicts");
  std::lock_guard<std::mutex> lock(mu_);
  DriftVerdict stamped = v;
  stamped.time_us = NowMicros();
  absl::Status s = WriteDriftVerdict(*db_, stamped);
  if (absl::IsFailedPrecondition(s)) return absl::NotFoundError(absl::StrCat(v.cell, " does not exist"));
  return s;
}

template <class Db>
absl::StatusOr<std::optional<DriftVerdict>> SqlStore<Db>::LastDriftVerdict(const std::string& cell) {
  if (schema_version_ < 5) return std::optional<DriftVerdict>();
  absl::StatusOr<typename ReaderPool<Db>::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  absl::StatusOr<typename Db::Stmt> q =
      reader->db().Prepare(absl::StrCat(kSelectDriftVerdict, " WHERE cell = ?"));
  if (!q.ok()) return q.status();
  q->Bind(1, cell);
  std::optional<DriftVerdict> verdict;
  if (absl::Status s = ForEachRow(*q, [&](const auto& row) { verdict = DriftVerdictOfRow(row); }); !s.ok()) return s;
  return verdict;
}

template <class Db>
absl::StatusOr<std::vector<PickOutcomeCount>> SqlStore<Db>::CountPickOutcomes(const std::string& cell,
                                                                              int64_t since_us) {
  absl::StatusOr<typename ReaderPool<Db>::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  absl::StatusOr<typename Db::Stmt> q = reader->db().Prepare(
      "SELECT part, grasp_point, SUM(attempted), SUM(success), SUM(1 - attempted) FROM pick_outcomes "
      "WHERE cell = ? AND time_us >= ? GROUP BY part, grasp_point ORDER BY part, grasp_point");
  if (!q.ok()) return q.status();
  q->Bind(1, cell).Bind(2, since_us);
  std::vector<PickOutcomeCount> counts;
  if (absl::Status s = ForEachRow(*q, [&](const auto& row) {
        counts.push_back(
            {row.ColumnText(0), row.ColumnText(1), row.ColumnInt(2), row.ColumnInt(3), row.ColumnInt(4)});
      });
      !s.ok()) {
    return s;
  }
  return counts;
}

template <class Db>
absl::StatusOr<std::vector<PickOutcome>> SqlStore<Db>::RecentFailures(const std::string& cell, int64_t since_us) {
  absl::StatusOr<typename ReaderPool<Db>::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  absl::StatusOr<typename Db::Stmt> q = reader->db().Prepare(
      "SELECT part, grasp_point, reason, x_m, y_m, z_m, time_us FROM pick_outcomes "
      "WHERE cell = ? AND success = 0 AND attempted = 1 AND time_us >= ? ORDER BY time_us DESC LIMIT 100");
  if (!q.ok()) return q.status();
  q->Bind(1, cell).Bind(2, since_us);
  std::vector<PickOutcome> failures;
  if (absl::Status s = ForEachRow(*q, [&](const auto& row) {
        PickOutcome o;
        o.cell = cell;
        o.part = row.ColumnText(0);
        o.grasp_point = row.ColumnText(1);
        o.reason = row.ColumnText(2);
        o.x_m = row.ColumnDouble(3);
        o.y_m = row.ColumnDouble(4);
        o.z_m = row.ColumnDouble(5);
        o.time_us = row.ColumnInt(6);
        failures.push_back(std::move(o));
      });
      !s.ok()) {
    return s;
  }
  return failures;
}

template <class Db>
absl::StatusOr<std::string> SqlStore<Db>::CellOfToken(const std::string& token_sha256) {
  if (schema_version_ < 2) return absl::NotFoundError("no cell tokens in this schema");
  uint64_t generation = 0;  // a lookup that overlaps a ForgetTokens must not fill the cache with what it read
  {
    std::lock_guard<std::mutex> lock(token_mu_);
    const auto it = token_cells_.find(token_sha256);
    if (it != token_cells_.end() && std::chrono::steady_clock::now() < it->second.expires) return it->second.cell;
    generation = token_generation_;
  }
  absl::StatusOr<typename ReaderPool<Db>::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  absl::StatusOr<typename Db::Stmt> q = reader->db().Prepare("SELECT cell FROM cell_tokens WHERE token_sha256 = ?");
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

template <class Db>
absl::Status SqlStore<Db>::Backup(const std::string& out_path) {
  return BackupDatabase(*readers_, out_path);
}

template <class Db>
absl::StatusOr<PruneCounts> SqlStore<Db>::Prune() {
  std::lock_guard<std::mutex> lock(mu_);
  return PruneLocked();
}

template <class Db>
absl::StatusOr<PruneCounts> SqlStore<Db>::PruneLocked() {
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
      "(PARTITION BY cell ORDER BY id DESC) AS newer FROM pick_outcomes) AS ranked WHERE newer > ?)";
  absl::Status status = db_->InTransaction([&]() -> absl::Status {
    auto run = [&](const char* sql, int64_t value, int64_t* deleted) -> absl::Status {
      absl::StatusOr<typename Db::Stmt> q = db_->Prepare(sql);
      if (!q.ok()) return q.status();
      if (absl::Status s = q->Bind(1, value).Run(); !s.ok()) return s;
      *deleted += Changes(*db_);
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

template <class Db>
void SqlStore<Db>::CountWriteAndMaybePrune() {
  if (++writes_since_prune_ < kPruneEveryWrites) return;
  // A failed prune leaves the rows for the next one; the write it follows has committed already.
  PruneLocked().IgnoreError();
}

template <class Db>
void SqlStore<Db>::ForgetTokens() {
  std::lock_guard<std::mutex> lock(token_mu_);
  token_cells_.clear();
  ++token_generation_;
}

namespace {

// Runs `sql` on `db` and appends one `Row` per result row to `out`.
template <class Db, class Row, class Read>
absl::Status ReadAll(Db& db, const char* sql, std::vector<Row>* out, Read read) {
  absl::StatusOr<typename Db::Stmt> q = db.Prepare(sql);
  if (!q.ok()) return q.status();
  return ForEachRow(*q, [&](const auto& row) { out->push_back(read(row)); });
}

template <class Db>
absl::Status ReadCatalog(Db& db, Catalog* c) {
  absl::Status s = ReadAll(db, kSelectResource, &c->resources, [](const auto& q) { return ReadResource(q); });
  if (s.ok()) {
    s = ReadAll(db,
                "SELECT h.name, r.collection, COALESCE(r.parent, ''), h.revision, h.body, h.create_time_us, "
                "h.update_time_us FROM resource_history h JOIN resources r ON r.name = h.name "
                "ORDER BY h.name, h.revision",
                &c->history, [](const auto& q) { return ReadResource(q); });
  }
  if (s.ok()) {
    s = ReadAll(db, "SELECT sha256, data FROM meshes ORDER BY sha256", &c->meshes,
                [](const auto& q) { return MeshBlob{q.ColumnText(0), q.ColumnBlob(1)}; });
  }
  if (s.ok()) {
    s = ReadAll(db, "SELECT from_name, to_name FROM resource_refs ORDER BY from_name, to_name", &c->refs,
                [](const auto& q) { return std::make_pair(q.ColumnText(0), q.ColumnText(1)); });
  }
  if (s.ok()) {
    s = ReadAll(db, "SELECT cell, token_sha256, create_time_us FROM cell_tokens ORDER BY cell", &c->tokens,
                [](const auto& q) { return CellToken{q.ColumnText(0), q.ColumnText(1), q.ColumnInt(2)}; });
  }
  if (s.ok()) {
    s = ReadAll(db,
                "SELECT cell, part, grasp_point, success, reason, x_m, y_m, z_m, time_us, attempted, report_id "
                "FROM pick_outcomes ORDER BY id",
                &c->outcomes, [](const auto& q) {
                  return PickOutcome{q.ColumnText(0),   q.ColumnText(1),   q.ColumnText(2),
                                     q.ColumnInt(3) != 0, q.ColumnText(4), q.ColumnDouble(5),
                                     q.ColumnDouble(6), q.ColumnDouble(7), q.ColumnInt(8),
                                     q.ColumnInt(9) != 0, q.ColumnText(10)};
                });
  }
  if (s.ok()) {
    const std::string sql = absl::StrCat(kSelectDriftVerdict, " ORDER BY cell");
    s = ReadAll(db, sql.c_str(), &c->drift_verdicts, [](const auto& q) { return DriftVerdictOfRow(q); });
  }
  return s;
}

// FailedPrecondition unless resources, meshes and outcomes are all empty.
template <class Db>
absl::Status RequireEmpty(Db& db) {
  for (const char* table : {"resources", "meshes", "pick_outcomes"}) {
    absl::StatusOr<typename Db::Stmt> q = db.Prepare(absl::StrCat("SELECT COUNT(*) FROM ", table));
    if (!q.ok()) return q.status();
    absl::StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (q->ColumnInt(0) != 0) {
      return absl::FailedPreconditionError(absl::StrCat(
          "the database is not empty (table ", table, " has ", q->ColumnInt(0),
          " rows): a catalog is imported only into an empty database; point --db at a new one"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

template <class Db>
absl::StatusOr<Catalog> SqlStore<Db>::Export() {
  if (schema_version_ < BuiltInMigrations().back().version) {
    return absl::FailedPreconditionError("the database schema is older than this binpickd; restart it to migrate");
  }
  absl::StatusOr<typename ReaderPool<Db>::Lease> reader = readers_->Acquire();
  if (!reader.ok()) return reader.status();
  Db& db = reader->db();
  if (absl::Status s = BeginSnapshot(db); !s.ok()) return s;
  Catalog catalog;
  absl::Status s = ReadCatalog(db, &catalog);
  db.Exec("COMMIT").IgnoreError();  // read only: nothing to commit, ends the snapshot
  if (!s.ok()) return s;
  std::stable_sort(catalog.resources.begin(), catalog.resources.end(),
                   [](const StoredResource& a, const StoredResource& b) {
                     return std::make_pair(Depth(a.name), a.name) < std::make_pair(Depth(b.name), b.name);
                   });
  return catalog;
}

template <class Db>
absl::Status SqlStore<Db>::ImportLocked(const Catalog& c) {
  if (absl::Status s = RequireEmpty(*db_); !s.ok()) return s;
  if (absl::Status s = WriteMeshes(*db_, c.meshes); !s.ok()) return s;
  for (const StoredResource& r : c.resources) {
    if (absl::Status s = InsertResourceRow(*db_, r); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat("importing ", r.name, ": ", s.message()));
    }
  }
  for (const StoredResource& h : c.history) {
    absl::Status s = InsertHistoryRow(*db_, h.name, h.revision, h.body, h.create_time_us, h.update_time_us);
    if (!s.ok()) return absl::Status(s.code(), absl::StrCat("importing ", h.name, " revision ", h.revision, ": ",
                                                            s.message()));
  }
  for (const auto& [from, to] : c.refs) {
    if (absl::Status s = WriteRefs(*db_, from, {to}); !s.ok()) return s;
  }
  for (const CellToken& t : c.tokens) {
    if (absl::Status s = WriteToken(*db_, t); !s.ok()) return s;
  }
  for (const PickOutcome& o : c.outcomes) {
    if (absl::Status s = InsertOutcome(*db_, o); !s.ok()) return s;
  }
  for (const DriftVerdict& v : c.drift_verdicts) {
    if (absl::Status s = WriteDriftVerdict(*db_, v); !s.ok()) {
      return absl::Status(s.code(), absl::StrCat("importing the drift verdict of ", v.cell, ": ", s.message()));
    }
  }
  return absl::OkStatus();
}

template <class Db>
absl::Status SqlStore<Db>::Import(const Catalog& catalog) {
  if (schema_version_ < BuiltInMigrations().back().version) {
    return absl::FailedPreconditionError("the database schema is older than this binpickd; restart it to migrate");
  }
  std::lock_guard<std::mutex> lock(mu_);
  ForgetTokens();
  absl::Status status = WriteTransaction(/*durable=*/true, [&] {
    absl::Status s = ImportLocked(catalog);
    return s.ok() ? NotifyTokensChanged(*db_) : s;
  });
  ForgetTokens();
  return status;
}

template class SqlStore<SqliteDb>;
template class SqlStore<PgDb>;
template absl::StatusOr<int> Migrate(SqliteDb&, const StoreOptions&, const std::string&);
template absl::StatusOr<int> Migrate(PgDb&, const StoreOptions&, const std::string&);

}  // namespace binpick::store
