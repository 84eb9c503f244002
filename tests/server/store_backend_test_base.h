#pragma once
// StoreBackendTest: a test fixture parameterised over the store's backends, each test on a new empty database:
// a temporary SQLite file, or a new database on the PostgreSQL server of this test process (SharedPostgres;
// skipped with the reason only when PostgreSQL is not installed). Instantiate with
//   INSTANTIATE_TEST_SUITE_P(Backends, MyTest, ::testing::ValuesIn(kStoreBackends), StoreBackendName);

#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "server/store/pg_db.h"
#include "server/store/store.h"
#include "tests/server/postgres_fixture.h"
#include "tests/server/sqlite_probe.h"

namespace binpick::testing {

enum class StoreBackend { kSqlite, kPostgres };
inline constexpr StoreBackend kStoreBackends[] = {StoreBackend::kSqlite, StoreBackend::kPostgres};

inline std::string StoreBackendName(const ::testing::TestParamInfo<StoreBackend>& info) {
  return info.param == StoreBackend::kSqlite ? "Sqlite" : "Postgres";
}

class StoreBackendTest : public ::testing::TestWithParam<StoreBackend> {
 protected:
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / "binpick-store-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
    if (GetParam() == StoreBackend::kSqlite) {
      db_ = dir_ + "/store.db";
      return;
    }
    std::string why;
    bool installed = false;
    pg_ = SharedPostgres(&why, &installed);
    if (!installed) GTEST_SKIP() << "PostgreSQL backend not tested: " << why;
    ASSERT_NE(pg_, nullptr) << why;
    absl::StatusOr<std::string> uri = pg_->CreateDatabase();
    ASSERT_TRUE(uri.ok()) << uri.status();
    db_ = *uri;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  store::StoreOptions Options() const {
    store::StoreOptions options;
    options.path = db_;
    return options;
  }
  // Runs `sql` on the test's database from a connection of its own (to plant rows the store would not write).
  void ExecSql(const std::string& sql) {
    if (GetParam() == StoreBackend::kPostgres) {
      absl::Status s = pg_->Exec(db_, sql);
      ASSERT_TRUE(s.ok()) << s;
      return;
    }
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_.c_str(), &db), SQLITE_OK);
    const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr);
    std::string error = sqlite3_errmsg(db);
    sqlite3_close(db);
    ASSERT_EQ(rc, SQLITE_OK) << error;
  }

  // The first column of the first row of `sql` as an integer (a connection of its own); -1 when it fails.
  int64_t CountRows(const std::string& sql) {
    if (GetParam() == StoreBackend::kSqlite) return binpick::testing::CountRows(db_, sql);
    absl::StatusOr<std::unique_ptr<store::PgDb>> db = store::PgDb::Open(db_);
    if (!db.ok()) return -1;
    absl::StatusOr<store::PgStatement> q = (*db)->Prepare(sql);
    if (!q.ok()) return -1;
    absl::StatusOr<bool> row = q->Step();
    return row.ok() && *row ? q->ColumnInt(0) : -1;
  }

  std::string dir_;  // temporary directory of the test
  std::string db_;   // StoreOptions::path of the test's database
  PostgresServer* pg_ = nullptr;
};

}  // namespace binpick::testing
