// Store retention on both backends (a real SQLite file, a real PostgreSQL server): old outcomes and superseded revisions are deleted by policy, the newest N
// outcomes of each cell are kept, and pruning also happens as writes go on.

#include <gtest/gtest.h>

#include "server/store/store.h"
#include "tests/server/store_backend_test_base.h"

namespace binpick::store {
namespace {

class StoreRetentionTest : public binpick::testing::StoreBackendTest {
 protected:
  std::unique_ptr<Store> OpenStore(int retain_days, int retain_per_cell) {
    StoreOptions options = Options();
    options.retain_days = retain_days;
    options.retain_per_cell = retain_per_cell;
    absl::StatusOr<std::unique_ptr<Store>> store = Store::Open(options);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? *std::move(store) : nullptr;
  }
  static void CreateCell(Store& store, const std::string& name) {
    ResourceWrite w;
    w.resource.name = name;
    w.resource.collection = "cells";
    w.resource.body = "cell";
    ASSERT_TRUE(store.Write({w}, false).ok());
  }
  static void Report(Store& store, const std::string& cell, int n) {
    for (int i = 0; i < n; ++i) {
      PickOutcome o;
      o.cell = cell;
      o.part = "parts/p";
      o.grasp_point = "g" + std::to_string(i);
      o.success = i % 2 == 0;
      ASSERT_TRUE(store.RecordPickOutcome(o).ok());
    }
  }
  // Three revisions of parts/p: history holds 1 and 2.
  static void WriteThreeRevisions(Store& store) {
    ResourceWrite w;
    w.resource.name = "parts/p";
    w.resource.collection = "parts";
    for (int64_t expected : {0, 1, 2}) {
      w.resource.body = "revision after " + std::to_string(expected);
      w.expected_revision = expected;
      ASSERT_TRUE(store.Write({w}, false).ok());
    }
  }
};

TEST_P(StoreRetentionTest, DeletesOutcomesAndSupersededRevisionsOlderThanTheRetention) {
  {
    std::unique_ptr<Store> store = OpenStore(0, 0);
    ASSERT_NE(store, nullptr);
    CreateCell(*store, "cells/c");
    Report(*store, "cells/c", 10);
    WriteThreeRevisions(*store);
  }
  // 4 outcomes 100 days old; revision 1 was superseded (by revision 2) 100 days ago, revision 2 only now.
  ExecSql("UPDATE pick_outcomes SET time_us = time_us - 100 * 86400000000 WHERE id <= 4");
  ExecSql("UPDATE resource_history SET update_time_us = update_time_us - 100 * 86400000000 WHERE revision = 2");
  {
    std::unique_ptr<Store> keep_all = OpenStore(0, 0);
    ASSERT_NE(keep_all, nullptr);
    absl::StatusOr<PruneCounts> none = keep_all->Prune();
    ASSERT_TRUE(none.ok());
    EXPECT_EQ(none->outcomes + none->history, 0) << "retention 0 keeps everything";
  }
  std::unique_ptr<Store> store = OpenStore(90, 0);
  ASSERT_NE(store, nullptr);
  absl::StatusOr<PruneCounts> pruned = store->Prune();
  ASSERT_TRUE(pruned.ok()) << pruned.status();
  EXPECT_EQ(pruned->outcomes, 4);
  EXPECT_EQ(pruned->history, 1);
  EXPECT_EQ(CountRows("SELECT COUNT(*) FROM pick_outcomes"), 6);
  EXPECT_EQ(CountRows("SELECT COUNT(*) FROM resource_history WHERE revision = 1"), 0);
  EXPECT_TRUE(store->Get("parts/p", 2).ok()) << "revision 2 was superseded only now: it stays";
  EXPECT_TRUE(absl::IsNotFound(store->Get("parts/p", 1).status()));
  EXPECT_EQ(store->Get("parts/p")->revision, 3);
  EXPECT_EQ(CountRows("SELECT COUNT(*) FROM pick_outcomes WHERE time_us < "
                        "(SELECT MAX(time_us) FROM pick_outcomes) - 90 * 86400000000"),
            0);
}

TEST_P(StoreRetentionTest, KeepsTheNewestOutcomesOfEachCellAlsoWhileWritesGoOn) {
  std::unique_ptr<Store> store = OpenStore(0, 10);
  ASSERT_NE(store, nullptr);
  CreateCell(*store, "cells/busy");
  CreateCell(*store, "cells/quiet");
  Report(*store, "cells/quiet", 5);
  Report(*store, "cells/busy", 3 * Store::kPruneEveryWrites);
  const std::string busy = "SELECT COUNT(*) FROM pick_outcomes WHERE cell = 'cells/busy'";
  EXPECT_LE(CountRows(busy), 10 + Store::kPruneEveryWrites) << "not pruned as writes went on";
  ASSERT_TRUE(store->Prune().ok());
  EXPECT_EQ(CountRows(busy), 10);
  EXPECT_EQ(CountRows("SELECT COUNT(*) FROM pick_outcomes WHERE cell = 'cells/quiet'"), 5);
  // The kept ones are the newest: the last 10 grasp points reported.
  const int last = 3 * Store::kPruneEveryWrites - 1;
  EXPECT_EQ(CountRows(busy + " AND grasp_point = 'g" + std::to_string(last) + "'"), 1);
  EXPECT_EQ(CountRows(busy + " AND grasp_point = 'g" + std::to_string(last - 10) + "'"), 0);
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreRetentionTest, ::testing::ValuesIn(binpick::testing::kStoreBackends),
                         binpick::testing::StoreBackendName);

}  // namespace
}  // namespace binpick::store
