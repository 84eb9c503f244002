#include "server/store/pg_db.h"

#include <libpq-fe.h>
#include <poll.h>

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace binpick::store {
namespace {

void IgnoreNotice(void*, const char*) {}  // "relation already exists, skipping" and the like

std::string ErrorText(const pg_result* result, pg_conn* conn) {
  const char* text = result != nullptr ? PQresultErrorMessage(result) : PQerrorMessage(conn);
  std::string message = text != nullptr ? text : "";
  while (!message.empty() && std::isspace(static_cast<unsigned char>(message.back()))) message.pop_back();
  return message.empty() ? "no answer from the server" : message;
}

bool IsWordChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// Replaces the whole upper-case word `from` by `to` in `sql`.
void ReplaceWord(std::string& sql, std::string_view from, std::string_view to) {
  size_t at = 0;
  while ((at = sql.find(from, at)) != std::string::npos) {
    const bool starts = at == 0 || !IsWordChar(sql[at - 1]);
    const bool ends = at + from.size() == sql.size() || !IsWordChar(sql[at + from.size()]);
    if (starts && ends) {
      sql.replace(at, from.size(), to);
      at += to.size();
    } else {
      at += from.size();
    }
  }
}

}  // namespace

std::string PostgresDialect(std::string_view sql) {
  std::string out(sql);
  ReplaceWord(out, "INTEGER PRIMARY KEY AUTOINCREMENT", "BIGSERIAL PRIMARY KEY");
  ReplaceWord(out, "INTEGER", "BIGINT");
  ReplaceWord(out, "REAL", "DOUBLE PRECISION");
  ReplaceWord(out, "BLOB", "BYTEA");
  return out;
}

PgStatement::PgStatement(PgStatement&& other) noexcept
    : db_(other.db_), sql_(std::move(other.sql_)), params_(std::move(other.params_)),
      bind_status_(std::move(other.bind_status_)), result_(other.result_), row_(other.row_) {
  other.result_ = nullptr;
}
PgStatement::~PgStatement() {
  if (result_ != nullptr) PQclear(result_);
}

PgStatement& PgStatement::Set(int index, Param param) {
  if (index >= 1) {
    if (params_.size() < static_cast<size_t>(index)) params_.resize(index);
    params_[index - 1] = std::move(param);
  }
  return *this;
}
PgStatement& PgStatement::Bind(int index, std::string_view text) {
  if (text.find('\0') != std::string_view::npos && bind_status_.ok()) {
    bind_status_ = absl::InvalidArgumentError("a text with a NUL character cannot be stored in PostgreSQL");
  }
  return Set(index, {std::string(text), false});
}
PgStatement& PgStatement::BindBlob(int index, std::string_view bytes) {
  return Set(index, {std::string(bytes), true});
}
PgStatement& PgStatement::Bind(int index, int64_t value) { return Set(index, {std::to_string(value), false}); }
PgStatement& PgStatement::BindDouble(int index, double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);  // round-trips every double
  return Set(index, {std::string(text), false});
}
PgStatement& PgStatement::BindNull(int index) { return Set(index, {std::nullopt, false}); }

absl::StatusOr<bool> PgStatement::Step() {
  if (!bind_status_.ok()) return bind_status_;
  if (result_ == nullptr) {
    if (absl::Status s = db_->EnsureConnected(); !s.ok()) return s;
    std::vector<const char*> values(params_.size());
    std::vector<int> lengths(params_.size()), formats(params_.size());
    for (size_t i = 0; i < params_.size(); ++i) {
      values[i] = params_[i].value.has_value() ? params_[i].value->data() : nullptr;
      lengths[i] = params_[i].value.has_value() ? static_cast<int>(params_[i].value->size()) : 0;
      formats[i] = params_[i].binary ? 1 : 0;
    }
    result_ = PQexecParams(db_->conn_, sql_.c_str(), static_cast<int>(params_.size()), nullptr, values.data(),
                           lengths.data(), formats.data(), /*resultFormat=*/0);
    db_->TrackTransaction();
    const ExecStatusType status = result_ != nullptr ? PQresultStatus(result_) : PGRES_FATAL_ERROR;
    if (status != PGRES_TUPLES_OK && status != PGRES_COMMAND_OK) {
      absl::Status error = db_->Error(result_, sql_);
      if (result_ != nullptr) PQclear(result_);
      result_ = nullptr;
      return error;
    }
    db_->changes_ = std::atoll(PQcmdTuples(result_));
  }
  ++row_;
  return row_ < PQntuples(result_);
}

absl::Status PgStatement::Run() {
  absl::StatusOr<bool> row = Step();
  return row.ok() ? absl::OkStatus() : row.status();
}

std::string PgStatement::ColumnText(int column) const {
  return std::string(PQgetvalue(result_, row_, column), PQgetlength(result_, row_, column));
}
std::string PgStatement::ColumnBlob(int column) const {
  if (PQgetisnull(result_, row_, column)) return std::string();
  size_t length = 0;
  unsigned char* bytes =
      PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(result_, row_, column)), &length);
  if (bytes == nullptr) return std::string();
  std::string out(reinterpret_cast<const char*>(bytes), length);
  PQfreemem(bytes);
  return out;
}
int64_t PgStatement::ColumnInt(int column) const { return std::atoll(PQgetvalue(result_, row_, column)); }
double PgStatement::ColumnDouble(int column) const { return std::strtod(PQgetvalue(result_, row_, column), nullptr); }
bool PgStatement::ColumnIsNull(int column) const { return PQgetisnull(result_, row_, column) != 0; }

absl::StatusOr<std::unique_ptr<PgDb>> PgDb::Open(const std::string& uri) {
  pg_conn* conn = PQconnectdb(uri.c_str());
  if (conn == nullptr) return absl::ResourceExhaustedError("cannot allocate a PostgreSQL connection");
  const char* host = PQhost(conn);
  const char* port = PQport(conn);
  const char* name = PQdb(conn);
  std::string where = absl::StrCat(host != nullptr ? host : "?", ":", port != nullptr ? port : "?", "/",
                                   name != nullptr ? name : "?");
  if (PQstatus(conn) != CONNECTION_OK) {
    std::string message = ErrorText(nullptr, conn);
    PQfinish(conn);
    return absl::UnavailableError(absl::StrCat("cannot connect to PostgreSQL at ", where, ": ", message,
                                               "; check that the server runs and the --db URI (user, password, "
                                               "database)"));
  }
  PQsetNoticeProcessor(conn, IgnoreNotice, nullptr);
  return std::unique_ptr<PgDb>(new PgDb(conn, std::move(where)));
}

PgDb::~PgDb() { PQfinish(conn_); }

bool PgDb::connected() const { return PQstatus(conn_) == CONNECTION_OK; }

void PgDb::TrackTransaction() {
  if (!connected()) return;  // keeps the last known state
  const PGTransactionStatusType t = PQtransactionStatus(conn_);
  in_transaction_ = t == PQTRANS_INTRANS || t == PQTRANS_INERROR;
}

absl::Status PgDb::EnsureConnected() {
  if (connected()) return absl::OkStatus();
  if (in_transaction_) {
    return absl::UnavailableError(absl::StrCat("database: the connection to PostgreSQL at ", where_,
                                               " was lost inside a transaction (the server rolled it back); "
                                               "nothing of it was written, retry"));
  }
  PQreset(conn_);
  if (connected()) return absl::OkStatus();
  return absl::UnavailableError(absl::StrCat("database: the connection to PostgreSQL at ", where_,
                                             " is lost and could not be made again (", ErrorText(nullptr, conn_),
                                             "); nothing was written, retry"));
}

absl::StatusOr<PgStatement> PgDb::Prepare(std::string_view sql) {
  std::string rewritten;
  rewritten.reserve(sql.size() + 16);
  int next = 1;
  bool quoted = false;
  for (char c : sql) {
    if (c == '\'') quoted = !quoted;
    if (c == '?' && !quoted) {
      absl::StrAppend(&rewritten, "$", next++);
    } else {
      rewritten.push_back(c);
    }
  }
  return PgStatement(this, std::move(rewritten));
}

absl::Status PgDb::Exec(const std::string& sql) {
  if (absl::Status s = EnsureConnected(); !s.ok()) return s;
  pg_result* result = PQexec(conn_, sql.c_str());
  TrackTransaction();
  const ExecStatusType status = result != nullptr ? PQresultStatus(result) : PGRES_FATAL_ERROR;
  absl::Status out = status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK ? absl::OkStatus() : Error(result, sql);
  if (result != nullptr) PQclear(result);
  return out;
}

absl::Status PgDb::InTransaction(const std::function<absl::Status()>& body) {
  if (absl::Status s = Exec("BEGIN"); !s.ok()) return s;
  struct RollbackUnlessCommitted {
    PgDb* db;
    bool committed = false;
    ~RollbackUnlessCommitted() {
      if (!committed && db->connected()) db->Exec("ROLLBACK").IgnoreError();
      db->in_transaction_ = false;  // ended either way: a lost connection may be made again now
    }
  } guard{this};
  absl::Status status = body();
  if (status.ok()) status = Exec("COMMIT");
  guard.committed = status.ok();
  return status;
}

absl::Status PgDb::Error(const pg_result* result, std::string_view what) const {
  const char* state = result != nullptr ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  const std::string sqlstate = state != nullptr ? state : "";
  const std::string message = absl::StrCat("database: ", ErrorText(result, conn_), " (SQLSTATE ",
                                           sqlstate.empty() ? "none" : sqlstate, "; ", std::string(what), ")");
  if (sqlstate.empty() || !connected() || absl::StartsWith(sqlstate, "08") || absl::StartsWith(sqlstate, "57P")) {
    return absl::UnavailableError(absl::StrCat(message, ": the connection to PostgreSQL at ", where_,
                                               " is lost or the server is shutting down; nothing was written, retry"));
  }
  if (sqlstate == "23505") return absl::AlreadyExistsError(message);
  if (absl::StartsWith(sqlstate, "23")) return absl::FailedPreconditionError(message);
  if (sqlstate == "40001" || sqlstate == "40P01" || sqlstate == "55P03" || sqlstate == "53300" ||
      sqlstate == "57014") {
    return absl::UnavailableError(absl::StrCat(message, ": the database is busy; nothing was written, retry"));
  }
  if (absl::StartsWith(sqlstate, "53")) {
    return absl::ResourceExhaustedError(absl::StrCat(
        message, ": the PostgreSQL server is out of disk or memory; nothing was written; free space and retry"));
  }
  if (sqlstate == "XX001" || sqlstate == "XX002") {
    return absl::DataLossError(absl::StrCat(message, ": PostgreSQL reports damaged data; restore from a pg_dump "
                                                     "backup (docs/scale-out.md, PostgreSQL)"));
  }
  if (sqlstate == "25006" || sqlstate == "42501" || absl::StartsWith(sqlstate, "28")) {
    return absl::FailedPreconditionError(absl::StrCat(
        message, ": the database cannot be written by this user (read-only server or missing privilege)"));
  }
  if (absl::StartsWith(sqlstate, "58")) {
    return absl::UnavailableError(absl::StrCat(message, ": I/O error on the PostgreSQL server; retry"));
  }
  return absl::InternalError(message);
}

absl::StatusOr<int> PgDb::WaitForNotifications(std::chrono::milliseconds timeout) {
  const auto lost = [&] { return absl::UnavailableError(absl::StrCat("lost the connection to ", where_)); };
  const auto take = [&] {
    int n = 0;
    for (PGnotify* note = PQnotifies(conn_); note != nullptr; note = PQnotifies(conn_)) {
      PQfreemem(note);
      ++n;
    }
    return n;
  };
  if (PQconsumeInput(conn_) == 0) return lost();
  if (const int n = take(); n > 0) return n;
  pollfd fd{PQsocket(conn_), POLLIN, 0};
  if (fd.fd < 0) return lost();
  const int ready = poll(&fd, 1, static_cast<int>(timeout.count()));
  if (ready < 0) return errno == EINTR ? 0 : absl::StatusOr<int>(lost());
  if (ready == 0) return 0;
  if (PQconsumeInput(conn_) == 0 || PQstatus(conn_) != CONNECTION_OK) return lost();
  return take();
}

}  // namespace binpick::store
