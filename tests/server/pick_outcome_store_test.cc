// Grasps a cell did not attempt (ReportPickOutcome outcome NOT_ATTEMPTED) on a real SQLite file: counted apart from
// attempts, never a failure in the statistics or in the failed-grasp memory (RecentFailures), and outcomes
// reported before schema 4 stay attempts.

#include <sqlite3.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "server/store/store.h"

namespace binpick::store {
namespace {

class PickOutcomeStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / "binpick-outcomes-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
    path_ = dir_ + "/store.db";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static absl::Status CreateCell(Store& store) {
    ResourceWrite w;
    w.resource.name = "cells/a";
    w.resource.collection = "cells";
    w.resource.body = "cell";
    return store.Write({w}, false).status();
  }
  static PickOutcome Outcome(const std::string& grasp_point, bool success, bool attempted) {
    PickOutcome o;
    o.cell = "cells/a";
    o.part = "parts/p";
    o.grasp_point = grasp_point;
    o.success = success;
    o.attempted = attempted;
    o.reason = attempted ? (success ? "" : "empty gripper") : "move refused: TCP outside the workspace";
    o.x_m = 0.1;
    return o;
  }
  std::string dir_, path_;
};

TEST_F(PickOutcomeStoreTest, NotAttemptedIsNeitherAnAttemptNorAFailure) {
  auto store = Store::Open({path_});
  ASSERT_TRUE(store.ok()) << store.status();
  ASSERT_TRUE(CreateCell(**store).ok());
  ASSERT_TRUE((*store)->RecordPickOutcome(Outcome("g1", true, true)).ok());
  ASSERT_TRUE((*store)->RecordPickOutcome(Outcome("g1", false, true)).ok());
  ASSERT_TRUE((*store)->RecordPickOutcome(Outcome("g1", false, false)).ok());
  ASSERT_TRUE((*store)->RecordPickOutcome(Outcome("g2", false, false)).ok());
  // A contradictory row (success but not attempted) is stored as not attempted, never as a success.
  ASSERT_TRUE((*store)->RecordPickOutcome(Outcome("g2", true, false)).ok());
  auto counts = (*store)->CountPickOutcomes("cells/a");
  ASSERT_TRUE(counts.ok()) << counts.status();
  ASSERT_EQ(counts->size(), 2u);
  EXPECT_EQ((*counts)[0].grasp_point, "g1");
  EXPECT_EQ((*counts)[0].attempts, 2);
  EXPECT_EQ((*counts)[0].successes, 1);
  EXPECT_EQ((*counts)[0].not_attempted, 1);
  EXPECT_EQ((*counts)[1].grasp_point, "g2");
  EXPECT_EQ((*counts)[1].attempts, 0);
  EXPECT_EQ((*counts)[1].successes, 0);
  EXPECT_EQ((*counts)[1].not_attempted, 2);
  // The failed-grasp memory sees the one executed failure only.
  auto failures = (*store)->RecentFailures("cells/a", 0);
  ASSERT_TRUE(failures.ok()) << failures.status();
  ASSERT_EQ(failures->size(), 1u);
  EXPECT_EQ((*failures)[0].grasp_point, "g1");
  EXPECT_EQ((*failures)[0].reason, "empty gripper");
}

TEST_F(PickOutcomeStoreTest, OutcomesReportedBeforeSchema4StayAttempts) {
  {
    StoreOptions old_binary{path_};
    old_binary.migrate_up_to = 3;
    auto store = Store::Open(old_binary);
    ASSERT_TRUE(store.ok()) << store.status();
    ASSERT_EQ((*store)->schema_version(), 3);
    ASSERT_TRUE(CreateCell(**store).ok());
  }
  {  // what a schema-3 binpickd wrote: no attempted column
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "INSERT INTO pick_outcomes (cell, part, grasp_point, success, reason, x_m, y_m, z_m, "
                           "time_us) VALUES ('cells/a', 'parts/p', 'g1', 0, 'dropped', 0, 0, 0, 1), "
                           "('cells/a', 'parts/p', 'g1', 1, '', 0, 0, 0, 2)",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  auto store = Store::Open({path_});
  ASSERT_TRUE(store.ok()) << store.status();
  ASSERT_GE((*store)->schema_version(), 4);
  auto counts = (*store)->CountPickOutcomes("cells/a");
  ASSERT_TRUE(counts.ok()) << counts.status();
  ASSERT_EQ(counts->size(), 1u);
  EXPECT_EQ((*counts)[0].attempts, 2);
  EXPECT_EQ((*counts)[0].successes, 1);
  EXPECT_EQ((*counts)[0].not_attempted, 0);
  auto failures = (*store)->RecentFailures("cells/a", 0);
  ASSERT_TRUE(failures.ok());
  EXPECT_EQ(failures->size(), 1u);
}

}  // namespace
}  // namespace binpick::store
