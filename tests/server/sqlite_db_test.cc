// SqliteDb on a real SQLite file: a transaction is never left open, whatever way its body ends.

#include "server/store/sqlite_db.h"

#include <sqlite3.h>

#include <filesystem>
#include <stdexcept>

#include <gtest/gtest.h>

namespace binpick::store {
namespace {

class SqliteDbTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / "binpick-sqlite-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
    auto db = SqliteDb::Open(dir_ + "/t.db");
    ASSERT_TRUE(db.ok()) << db.status();
    db_ = std::move(*db);
    ASSERT_TRUE(db_->Exec("CREATE TABLE t (v INTEGER)").ok());
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  int64_t Rows() {
    auto q = db_->Prepare("SELECT COUNT(*) FROM t");
    EXPECT_TRUE(q.ok());
    EXPECT_TRUE(*q->Step());
    return q->ColumnInt(0);
  }
  std::string dir_;
  std::unique_ptr<SqliteDb> db_;
};

TEST_F(SqliteDbTest, TransactionCommitsWhenTheBodySucceeds) {
  ASSERT_TRUE(db_->InTransaction([&] { return db_->Exec("INSERT INTO t VALUES (1)"); }).ok());
  EXPECT_EQ(Rows(), 1);
  EXPECT_NE(sqlite3_get_autocommit(db_->raw()), 0);  // no transaction open
}

TEST_F(SqliteDbTest, TransactionRollsBackWhenTheBodyFails) {
  const absl::Status s = db_->InTransaction([&] {
    EXPECT_TRUE(db_->Exec("INSERT INTO t VALUES (1)").ok());
    return absl::AbortedError("stale revision");
  });
  EXPECT_EQ(s.code(), absl::StatusCode::kAborted);
  EXPECT_EQ(Rows(), 0);
  EXPECT_NE(sqlite3_get_autocommit(db_->raw()), 0);
}

// An exception in the body (std::bad_alloc in a handler) left the connection inside BEGIN IMMEDIATE: every later
// write of the server failed ("cannot start a transaction within a transaction") and the lock stayed held.
TEST_F(SqliteDbTest, TransactionRollsBackWhenTheBodyThrowsAndTheNextOneWorks) {
  EXPECT_THROW(db_->InTransaction([&]() -> absl::Status {
    EXPECT_TRUE(db_->Exec("INSERT INTO t VALUES (1)").ok());
    throw std::runtime_error("thrown mid-write");
  }),
               std::runtime_error);
  EXPECT_NE(sqlite3_get_autocommit(db_->raw()), 0);
  EXPECT_EQ(Rows(), 0);
  EXPECT_TRUE(db_->InTransaction([&] { return db_->Exec("INSERT INTO t VALUES (2)"); }).ok());
  EXPECT_EQ(Rows(), 1);
}

}  // namespace
}  // namespace binpick::store
