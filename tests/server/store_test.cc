// Store on both backends (a real SQLite file, a real PostgreSQL server started by the test): migrations, history,
// references, transactions, concurrent writers.

#include "server/store/store.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/store_backend_test_base.h"

namespace binpick::store {
namespace {

using binpick::testing::StoreBackend;

class StoreTest : public binpick::testing::StoreBackendTest {
 protected:
  static ResourceWrite NewResource(const std::string& name, const std::string& collection,
                                   const std::string& parent = "") {
    ResourceWrite w;
    w.resource.name = name;
    w.resource.collection = collection;
    w.resource.parent = parent;
    w.resource.body = "body of " + name;
    return w;
  }
  // A new empty database of `target` to import into (SQLite: `file` in dir_); "" when PostgreSQL is not installed.
  std::string NewTargetDatabase(binpick::testing::StoreBackend target, const std::string& file) {
    if (target == binpick::testing::StoreBackend::kSqlite) return dir_ + "/" + file;
    if (pg_ == nullptr && (pg_ = binpick::testing::SharedPostgres(nullptr)) == nullptr) return "";
    absl::StatusOr<std::string> uri = pg_->CreateDatabase();
    if (!uri.ok()) ADD_FAILURE() << uri.status();
    return uri.ok() ? *uri : "";
  }
};

TEST_P(StoreTest, MigratesAnEmptyDatabaseToTheLatestSchema) {
  auto store = Store::Open({db_});
  ASSERT_TRUE(store.ok()) << store.status();
  EXPECT_EQ((*store)->schema_version(), BuiltInMigrations().back().version);
  EXPECT_GE(BuiltInMigrations().size(), 2u);
}

TEST_P(StoreTest, UpgradesAnOlderDatabaseAndKeepsItsData) {
  {
    StoreOptions old_binary{db_};
    old_binary.migrate_up_to = 1;
    auto store = Store::Open(old_binary);
    ASSERT_TRUE(store.ok());
    ASSERT_EQ((*store)->schema_version(), 1);
    ASSERT_TRUE((*store)->Write({NewResource("cells/old", "cells")}, false).ok());
    EXPECT_FALSE((*store)->CellOfToken("x").ok());
  }
  auto store = Store::Open({db_});
  ASSERT_TRUE(store.ok()) << store.status();
  EXPECT_EQ((*store)->schema_version(), BuiltInMigrations().back().version);
  auto old = (*store)->Get("cells/old");
  ASSERT_TRUE(old.ok());
  EXPECT_EQ(old->body, "body of cells/old");
  // Schema 2's table is usable on the upgraded database.
  ResourceWrite cell = NewResource("cells/new", "cells");
  cell.token_sha256 = "abc";
  ASSERT_TRUE((*store)->Write({cell}, false).ok());
  EXPECT_EQ(*(*store)->CellOfToken("abc"), "cells/new");
}

TEST_P(StoreTest, RefusesADatabaseNewerThanTheBinary) {
  { ASSERT_TRUE(Store::Open({db_}).ok()); }
  ExecSql("INSERT INTO schema_migrations VALUES (42, 'future', 0)");
  auto store = Store::Open({db_});
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(store.status().message().find("schema version 42"), std::string::npos);
}

TEST_P(StoreTest, UpdateKeepsHistoryAndChecksTheRevision) {
  auto store = *Store::Open({db_});
  ASSERT_TRUE(store->Write({NewResource("parts/p", "parts")}, false).ok());
  ResourceWrite update = NewResource("parts/p", "parts");
  update.resource.body = "second";
  update.expected_revision = 1;
  auto stored = store->Write({update}, false);
  ASSERT_TRUE(stored.ok()) << stored.status();
  EXPECT_EQ(stored->front().revision, 2);
  EXPECT_EQ(store->Get("parts/p", 1)->body, "body of parts/p");
  EXPECT_EQ(store->Get("parts/p")->body, "second");
  EXPECT_EQ(store->Write({update}, false).status().code(), absl::StatusCode::kAborted);
}

TEST_P(StoreTest, AFailedWriteInABatchWritesNothing) {
  auto store = *Store::Open({db_});
  auto result = store->Write({NewResource("parts/a", "parts"), NewResource("parts/a", "parts")}, false);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(store->Get("parts/a").status().code(), absl::StatusCode::kNotFound);
}

TEST_P(StoreTest, ReferencedResourcesCannotBeDeletedAndChildrenCascade) {
  auto store = *Store::Open({db_});
  ASSERT_TRUE(store->Write({NewResource("parts/p", "parts")}, false).ok());
  ResourceWrite cell = NewResource("cells/c", "cells");
  cell.refs = {"parts/p"};
  ASSERT_TRUE(store->Write({cell}, false).ok());
  ASSERT_TRUE(store->Write({NewResource("cells/c/calibrations/k", "calibrations", "cells/c")}, true).ok());
  EXPECT_EQ(store->Delete("parts/p").code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(store->Delete("cells/c").ok());
  EXPECT_EQ(store->Get("cells/c/calibrations/k").status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(store->Delete("parts/p").ok());
  EXPECT_EQ(store->Delete("parts/p").code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->Write({NewResource("cells/x/calibrations/k", "calibrations", "cells/x")}, true).status().code(),
            absl::StatusCode::kNotFound);
}

// The web console's overview shows each cell's last drift verdict (VerifySensorToWorld): one kept per cell, the
// newest replacing the one before, gone with its cell; a verdict for a cell that does not exist is NotFound.
TEST_P(StoreTest, KeepsTheLastDriftVerdictOfEachCellAndDropsItWithTheCell) {
  auto store = *Store::Open({db_});
  ASSERT_TRUE(store->Write({NewResource("cells/a", "cells"), NewResource("cells/b", "cells")}, false).ok());
  EXPECT_FALSE(store->LastDriftVerdict("cells/a")->has_value());
  ASSERT_TRUE(store->RecordDriftVerdict({"cells/a", "cells/a/calibrations/s2w", 3, 0.0004, 0.0001, 0.0009, 0.0002,
                                         false}).ok());
  ASSERT_TRUE(store->RecordDriftVerdict({"cells/a", "cells/a/calibrations/s2w", 4, 0.006, 0.005, 0.0071, 0.0003,
                                         true}).ok());
  ASSERT_TRUE(store->RecordDriftVerdict({"cells/b", "cells/b/calibrations/k", 1, 0.001, 0, 0.001, 0, false}).ok());
  absl::StatusOr<std::optional<DriftVerdict>> a = store->LastDriftVerdict("cells/a");
  ASSERT_TRUE(a.ok() && a->has_value()) << a.status();
  EXPECT_EQ((*a)->cell, "cells/a");
  EXPECT_EQ((*a)->calibration, "cells/a/calibrations/s2w");
  EXPECT_EQ((*a)->calibration_revision, 4);
  EXPECT_DOUBLE_EQ((*a)->translation_m, 0.006);
  EXPECT_DOUBLE_EQ((*a)->rotation_rad, 0.005);
  EXPECT_DOUBLE_EQ((*a)->max_displacement_m, 0.0071);
  EXPECT_DOUBLE_EQ((*a)->rms_m, 0.0003);
  EXPECT_TRUE((*a)->alarm);
  EXPECT_GT((*a)->time_us, 0);
  EXPECT_EQ(CountRows("SELECT COUNT(*) FROM drift_verdicts"), 2) << "one row per cell";
  EXPECT_FALSE((*store->LastDriftVerdict("cells/b"))->alarm);
  EXPECT_EQ(store->RecordDriftVerdict({"cells/missing", "k", 1, 0, 0, 0, 0, false}).code(),
            absl::StatusCode::kNotFound);
  ASSERT_TRUE(store->Delete("cells/a").ok());
  EXPECT_FALSE(store->LastDriftVerdict("cells/a")->has_value());
  EXPECT_EQ(CountRows("SELECT COUNT(*) FROM drift_verdicts"), 1);
}

TEST_P(StoreTest, ListPagesAreOrderedAndTokensAreBoundToTheListing) {
  auto store = *Store::Open({db_});
  for (const char* n : {"parts/c", "parts/a", "parts/b"}) ASSERT_TRUE(store->Write({NewResource(n, "parts")}, false).ok());
  auto first = store->List("parts", "", 2, "");
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(first->resources.size(), 2u);
  EXPECT_EQ(first->resources[0].name, "parts/a");
  auto second = store->List("parts", "", 2, first->next_page_token);
  ASSERT_TRUE(second.ok());
  ASSERT_EQ(second->resources.size(), 1u);
  EXPECT_EQ(second->resources[0].name, "parts/c");
  EXPECT_TRUE(second->next_page_token.empty());
  EXPECT_EQ(store->List("grippers", "", 2, first->next_page_token).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// Several writers, each on a Store (and so connections) of its own, update one resource from the revision each
// read: every revision is won by exactly one of them, the others get Aborted, and no update is lost.
TEST_P(StoreTest, ConcurrentWritersOnOneResourceOneWinsEachRevisionNoUpdateIsLost) {
  constexpr int kWriters = 4, kRounds = 25;
  {
    auto first = Store::Open({db_});
    ASSERT_TRUE(first.ok()) << first.status();
    ASSERT_TRUE((*first)->Write({NewResource("parts/p", "parts")}, false).ok());
  }
  std::vector<std::vector<std::string>> won(kWriters);  // bodies each writer got stored
  std::atomic<int> aborted{0}, failed{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kWriters; ++i) {
    threads.emplace_back([&, i] {
      auto store = Store::Open({db_});
      if (!store.ok()) return void(++failed);
      for (int round = 0; round < kRounds; ++round) {
        auto current = (*store)->Get("parts/p");
        if (!current.ok()) return void(++failed);
        ResourceWrite update = NewResource("parts/p", "parts");
        update.resource.body = "writer " + std::to_string(i) + " round " + std::to_string(round);
        update.expected_revision = current->revision;
        auto stored = (*store)->Write({update}, false);
        if (stored.ok()) {
          won[i].push_back(update.resource.body);
        } else if (stored.status().code() == absl::StatusCode::kAborted) {
          ++aborted;
        } else {
          ADD_FAILURE() << stored.status();
          ++failed;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  ASSERT_EQ(failed, 0);
  auto store = *Store::Open({db_});
  const int64_t last = store->Get("parts/p")->revision;
  std::multiset<std::string> stored_bodies;  // revisions 2..last, each written by one winner
  for (int64_t revision = 2; revision <= last; ++revision) stored_bodies.insert(store->Get("parts/p", revision)->body);
  std::multiset<std::string> won_bodies;
  for (const auto& bodies : won) won_bodies.insert(bodies.begin(), bodies.end());
  EXPECT_EQ(stored_bodies, won_bodies);
  EXPECT_EQ(static_cast<int>(won_bodies.size()) + aborted, kWriters * kRounds);
  EXPECT_EQ(last, 1 + static_cast<int64_t>(won_bodies.size()));
  EXPECT_GT(aborted, 0) << "the writers never overlapped: the test proved nothing";
}

// Two servers starting at once on an empty database: both open, the schema is applied once.
TEST_P(StoreTest, TwoOpensAtOnceOnAnEmptyDatabaseBothSucceed) {
  constexpr int kOpens = 4;
  std::vector<absl::Status> opened(kOpens);
  std::vector<std::thread> threads;
  for (int i = 0; i < kOpens; ++i) {
    threads.emplace_back([&, i] {
      auto store = Store::Open({db_});
      opened[i] = store.status();
      if (store.ok() && (*store)->schema_version() != BuiltInMigrations().back().version) {
        opened[i] = absl::InternalError("wrong schema version");
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (const absl::Status& s : opened) EXPECT_TRUE(s.ok()) << s;
  auto store = Store::Open({db_});
  ASSERT_TRUE(store.ok()) << store.status();
  ASSERT_TRUE((*store)->Write({NewResource("parts/p", "parts")}, false).ok());
}

TEST_P(StoreTest, MeshesOutcomesAndFailuresRoundTrip) {
  auto store = *Store::Open({db_});
  ResourceWrite part = NewResource("parts/p", "parts");
  std::string bytes(3 << 20, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 7919 % 256);  // every byte value
  part.meshes.push_back({"sha-of-p", bytes});
  ASSERT_TRUE(store->Write({part}, false).ok());
  EXPECT_EQ(*store->GetMesh("sha-of-p"), bytes);
  EXPECT_EQ(store->GetMesh("nope").status().code(), absl::StatusCode::kDataLoss);
  ASSERT_TRUE(store->Write({NewResource("cells/c", "cells")}, false).ok());
  PickOutcome failure{"cells/c", "parts/p", "g1", false, "slipped", 0.1, -0.2, 0.30000000000000004, 0};
  ASSERT_TRUE(store->RecordPickOutcome(failure).ok());
  PickOutcome success = failure;
  success.success = true;
  ASSERT_TRUE(store->RecordPickOutcome(success).ok());
  failure.cell = "cells/none";
  EXPECT_EQ(store->RecordPickOutcome(failure).code(), absl::StatusCode::kNotFound);
  auto counts = store->CountPickOutcomes("cells/c");
  ASSERT_TRUE(counts.ok()) << counts.status();
  ASSERT_EQ(counts->size(), 1u);
  EXPECT_EQ((*counts)[0].attempts, 2);
  EXPECT_EQ((*counts)[0].successes, 1);
  auto failures = store->RecentFailures("cells/c", 0);
  ASSERT_TRUE(failures.ok()) << failures.status();
  ASSERT_EQ(failures->size(), 1u);
  EXPECT_EQ((*failures)[0].reason, "slipped");
  EXPECT_EQ((*failures)[0].z_m, 0.30000000000000004);  // doubles exact
  EXPECT_GT((*failures)[0].time_us, 0);
}

// A report with a report_id is recorded once: sent again (a retry) it is OK and adds no row; another outcome under
// the same id is AlreadyExists; the key is per cell; reports without an id are not deduplicated.
TEST_P(StoreTest, AReportRepeatedUnderItsIdIsOneRowAndAnotherOutcomeUnderItIsAlreadyExists) {
  auto store = *Store::Open({db_});
  ASSERT_TRUE(store->Write({NewResource("cells/c", "cells"), NewResource("cells/d", "cells")}, false).ok());
  PickOutcome report{"cells/c", "parts/p", "g1", true, "", 0.1, -0.2, 0.30000000000000004, 0};
  report.report_id = "run-1";
  ASSERT_TRUE(store->RecordPickOutcome(report).ok());
  const absl::Status again = store->RecordPickOutcome(report);
  EXPECT_TRUE(again.ok()) << again;
  EXPECT_EQ(CountRows("SELECT COUNT(*) FROM pick_outcomes"), 1);
  EXPECT_EQ((*store->CountPickOutcomes("cells/c"))[0].attempts, 1);
  for (const auto& change : std::vector<std::function<void(PickOutcome&)>>{
           [](PickOutcome& o) { o.success = false; }, [](PickOutcome& o) { o.grasp_point = "g2"; },
           [](PickOutcome& o) { o.z_m = 0.3; }, [](PickOutcome& o) {
             o.attempted = false;
             o.success = false;
           }}) {
    PickOutcome other = report;
    change(other);
    const absl::Status refused = store->RecordPickOutcome(other);
    EXPECT_EQ(refused.code(), absl::StatusCode::kAlreadyExists) << refused;
    EXPECT_NE(refused.message().find("run-1"), std::string::npos) << refused;
  }
  PickOutcome on_other_cell = report;
  on_other_cell.cell = "cells/d";
  EXPECT_TRUE(store->RecordPickOutcome(on_other_cell).ok());
  PickOutcome without_id = report;
  without_id.report_id = "";
  ASSERT_TRUE(store->RecordPickOutcome(without_id).ok());
  ASSERT_TRUE(store->RecordPickOutcome(without_id).ok());
  EXPECT_EQ(CountRows("SELECT COUNT(*) FROM pick_outcomes"), 4);
  report.cell = "cells/none";
  EXPECT_EQ(store->RecordPickOutcome(report).code(), absl::StatusCode::kNotFound);
}

// Replicas, each on a Store (and so connections) of its own, get the same reports at the same time (a client's
// retry reached a second replica while the first was still writing): every call is OK and each report is one row.
TEST_P(StoreTest, TheSameReportsSentToSeveralReplicasAtOnceAreOneRowEach) {
  constexpr int kReplicas = 4, kReports = 30;
  {
    auto first = Store::Open({db_});
    ASSERT_TRUE(first.ok()) << first.status();
    ASSERT_TRUE((*first)->Write({NewResource("cells/c", "cells")}, false).ok());
  }
  std::atomic<int> failed{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kReplicas; ++i) {
    threads.emplace_back([&] {
      auto store = Store::Open({db_});
      if (!store.ok()) return void(++failed);
      for (int r = 0; r < kReports; ++r) {
        PickOutcome report{"cells/c", "parts/p", "g" + std::to_string(r % 3), r % 2 == 0, "", 0.01 * r, 0, 0, 0};
        report.report_id = "run-" + std::to_string(r);
        if (absl::Status s = (*store)->RecordPickOutcome(report); !s.ok()) {
          ADD_FAILURE() << s;
          ++failed;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failed, 0);
  EXPECT_EQ(CountRows("SELECT COUNT(*) FROM pick_outcomes"), kReports);
  EXPECT_EQ(CountRows("SELECT COUNT(DISTINCT report_id) FROM pick_outcomes"), kReports);
}

// PostgreSQL: a token replaced or deleted through one replica's store is dropped from every other replica's token
// cache at the commit (NOTIFY binpick_tokens, heard by each store's PgTokenListener), not after the cache's TTL
// (60 s here, so only the notification can explain a refusal within the 10 s this test waits).
TEST_P(StoreTest, ARevokedTokenIsRefusedByEveryReplicaAtOnceNotAfterTheTtl) {
  if (GetParam() != StoreBackend::kPostgres) GTEST_SKIP() << "PostgreSQL only (SQLite: the 2 s TTL bounds it)";
  StoreOptions options = Options();
  options.token_cache_ttl_ms = 60000;
  auto writer = *Store::Open(options);
  ResourceWrite cell = NewResource("cells/c", "cells");
  cell.token_sha256 = "old";
  ASSERT_TRUE(writer->Write({cell}, false).ok());
  std::vector<std::unique_ptr<Store>> replicas;
  for (int i = 0; i < 3; ++i) {
    replicas.push_back(*Store::Open(options));
    ASSERT_EQ(*replicas.back()->CellOfToken("old"), "cells/c");  // now cached for 60 s
  }
  // The replicas' stores refuse `token` within 10 s; the slowest one's delay.
  const auto refused_by_all = [&](const std::string& token) {
    const auto start = std::chrono::steady_clock::now();
    for (auto& replica : replicas) {
      while (replica->CellOfToken(token).ok()) {
        if (std::chrono::steady_clock::now() - start > std::chrono::seconds(10)) return std::chrono::milliseconds(-1);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start);
  };
  cell.expected_revision = 1;
  cell.token_sha256 = "new";
  ASSERT_TRUE(writer->Write({cell}, false).ok());  // the token is rotated
  const std::chrono::milliseconds rotated = refused_by_all("old");
  EXPECT_GE(rotated.count(), 0) << "a replica still accepted the replaced token after 10 s";
  EXPECT_LT(rotated.count(), 2000) << "not faster than the default 2 s TTL";
  for (auto& replica : replicas) ASSERT_EQ(*replica->CellOfToken("new"), "cells/c");
  ASSERT_TRUE(writer->Delete("cells/c").ok());  // the cell is deleted with its token
  const std::chrono::milliseconds deleted = refused_by_all("new");
  EXPECT_GE(deleted.count(), 0) << "a replica still accepted the deleted cell's token after 10 s";
  EXPECT_LT(deleted.count(), 2000);
  std::printf("token refused by every replica %lld ms after the rotation, %lld ms after the delete\n",
              static_cast<long long>(rotated.count()), static_cast<long long>(deleted.count()));
}

// A text with a NUL character (valid UTF-8 in a proto string) is stored whole (SQLite) or refused
// (PostgreSQL, whose text type cannot hold it), never cut at the NUL.
TEST_P(StoreTest, ATextWithANulIsKeptWholeOrRefusedNeverCut) {
  auto store = *Store::Open({db_});
  ASSERT_TRUE(store->Write({NewResource("cells/c", "cells")}, false).ok());
  PickOutcome outcome{"cells/c", "parts/p", "g1", false, std::string("cut\0here", 8), 0, 0, 0, 0};
  const absl::Status recorded = store->RecordPickOutcome(outcome);
  if (GetParam() == StoreBackend::kPostgres) {
    EXPECT_EQ(recorded.code(), absl::StatusCode::kInvalidArgument) << recorded;
    EXPECT_TRUE(store->RecentFailures("cells/c", 0)->empty());
  } else {
    ASSERT_TRUE(recorded.ok()) << recorded;
    EXPECT_EQ(store->RecentFailures("cells/c", 0)->front().reason, outcome.reason);
  }
}

// The whole catalog exported from one database and imported into a new one compares equal, revision by revision.
TEST_P(StoreTest, ExportThenImportIntoAnEmptyDatabaseKeepsEverything) {
  auto source = *Store::Open({db_});
  ResourceWrite part = NewResource("parts/p", "parts");
  part.meshes.push_back({"sha", std::string("mesh\0bytes", 10)});
  ResourceWrite cell = NewResource("cells/c", "cells");
  cell.refs = {"parts/p"};
  cell.token_sha256 = "token-hash";
  ASSERT_TRUE(source->Write({part, cell}, false).ok());
  ResourceWrite calibration = NewResource("cells/c/calibrations/k", "calibrations", "cells/c");
  ASSERT_TRUE(source->Write({calibration}, true).ok());
  calibration.expected_revision = 1;
  calibration.resource.body = "second";
  ASSERT_TRUE(source->Write({calibration}, true).ok());
  PickOutcome reported{"cells/c", "parts/p", "g", true, "", 1, 2, 3, 0};
  reported.report_id = "run-7";
  ASSERT_TRUE(source->RecordPickOutcome(reported).ok());
  auto exported = source->Export();
  ASSERT_TRUE(exported.ok()) << exported.status();
  ASSERT_EQ(exported->resources.size(), 3u);
  EXPECT_EQ(exported->resources.back().name, "cells/c/calibrations/k");  // children after parents
  ASSERT_EQ(exported->history.size(), 1u);
  EXPECT_EQ(source->Import(*exported).code(), absl::StatusCode::kFailedPrecondition);  // not empty

  for (const StoreBackend target : binpick::testing::kStoreBackends) {
    const std::string target_db = NewTargetDatabase(target, "target.db");
    if (target_db.empty()) continue;
    auto copy = Store::Open({target_db});
    ASSERT_TRUE(copy.ok()) << copy.status();
    ASSERT_TRUE((*copy)->Import(*exported).ok());
    auto again = (*copy)->Export();
    ASSERT_TRUE(again.ok());
    for (size_t i = 0; i < exported->resources.size(); ++i) {
      const StoredResource& a = exported->resources[i];
      const StoredResource& b = again->resources[i];
      EXPECT_EQ(std::tie(a.name, a.collection, a.parent, a.revision, a.body, a.create_time_us, a.update_time_us),
                std::tie(b.name, b.collection, b.parent, b.revision, b.body, b.create_time_us, b.update_time_us));
    }
    EXPECT_EQ((*copy)->Get("cells/c/calibrations/k", 1)->body, "body of cells/c/calibrations/k");
    EXPECT_EQ((*copy)->Get("cells/c/calibrations/k", 1)->update_time_us, exported->history[0].update_time_us);
    EXPECT_EQ(*(*copy)->GetMesh("sha"), std::string("mesh\0bytes", 10));
    EXPECT_EQ(*(*copy)->CellOfToken("token-hash"), "cells/c");
    EXPECT_EQ(again->outcomes.size(), 1u);
    EXPECT_EQ(again->outcomes[0].time_us, exported->outcomes[0].time_us);
    EXPECT_EQ(again->outcomes[0].report_id, "run-7");
    // The id came along: the report retried against the new database is still recorded once.
    ASSERT_TRUE((*copy)->RecordPickOutcome(reported).ok());
    EXPECT_EQ((*copy)->Export()->outcomes.size(), 1u);
    EXPECT_EQ((*copy)->Delete("parts/p").code(), absl::StatusCode::kFailedPrecondition);  // the ref came along
    if (target == StoreBackend::kSqlite) std::filesystem::remove(target_db);
  }
}

// Each cell's last drift verdict (VerifySensorToWorld's, on the web console) is exported and imported with its
// figures and time, into either backend; a cell without one still has none.
TEST_P(StoreTest, ExportThenImportKeepsEachCellsLastDriftVerdict) {
  auto source = *Store::Open({db_});
  ASSERT_TRUE(source->Write({NewResource("cells/a", "cells"), NewResource("cells/b", "cells"),
                             NewResource("cells/c", "cells")},
                            false)
                  .ok());
  const DriftVerdict ok_a{"cells/a", "cells/a/calibrations/s2w", 3, 0.0004, 0.0002, 0.0011, 0.00015, false};
  const DriftVerdict alarm_b{"cells/b", "cells/b/calibrations/s2w", 1, 0.012, 0.0087, 0.0305, 0.0009, true};
  DriftVerdict later_b = alarm_b;  // replaces the alarm: only this one is b's last verdict
  later_b.calibration_revision = 2;
  later_b.translation_m = 0.0003;
  later_b.alarm = false;
  for (const DriftVerdict& v : {ok_a, alarm_b, later_b}) ASSERT_TRUE(source->RecordDriftVerdict(v).ok());
  std::vector<DriftVerdict> last;
  for (const char* cell : {"cells/a", "cells/b"}) {
    absl::StatusOr<std::optional<DriftVerdict>> verdict = source->LastDriftVerdict(cell);
    ASSERT_TRUE(verdict.ok() && verdict->has_value()) << cell;
    last.push_back(**verdict);
  }
  ASSERT_EQ(last[1].calibration_revision, 2);
  absl::StatusOr<Catalog> exported = source->Export();
  ASSERT_TRUE(exported.ok()) << exported.status();

  for (const StoreBackend target : binpick::testing::kStoreBackends) {
    const std::string target_db = NewTargetDatabase(target, "drift-target.db");
    if (target_db.empty()) continue;
    auto copy = Store::Open({target_db});
    ASSERT_TRUE(copy.ok()) << copy.status();
    ASSERT_TRUE((*copy)->Import(*exported).ok());
    for (const DriftVerdict& want : last) {
      absl::StatusOr<std::optional<DriftVerdict>> got = (*copy)->LastDriftVerdict(want.cell);
      ASSERT_TRUE(got.ok()) << got.status();
      ASSERT_TRUE(got->has_value()) << want.cell << " lost its drift verdict in the import";
      const DriftVerdict& v = **got;
      EXPECT_EQ(std::tie(v.calibration, v.calibration_revision, v.translation_m, v.rotation_rad, v.max_displacement_m,
                         v.rms_m, v.alarm, v.time_us),
                std::tie(want.calibration, want.calibration_revision, want.translation_m, want.rotation_rad,
                         want.max_displacement_m, want.rms_m, want.alarm, want.time_us))
          << want.cell;
    }
    EXPECT_FALSE((*copy)->LastDriftVerdict("cells/c")->has_value());
  }
}

// A catalog whose drift verdict names a cell it does not hold is refused as a whole, naming the cell.
TEST_P(StoreTest, ImportRefusesADriftVerdictOfACellTheCatalogLacks) {
  Catalog catalog;
  catalog.resources.push_back(NewResource("cells/a", "cells").resource);
  catalog.resources.back().revision = 1;
  catalog.drift_verdicts.push_back({"cells/gone", "cells/gone/calibrations/s2w", 1, 0, 0, 0, 0, false, 1});
  auto store = *Store::Open({db_});
  const absl::Status s = store->Import(catalog);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("cells/gone"), std::string::npos) << s;
  EXPECT_EQ(store->Get("cells/a").status().code(), absl::StatusCode::kNotFound) << "the import was not rolled back";
}

// A connection the server drops (pg_terminate_backend) fails the call with Unavailable, and the next call works
// on a new connection.
TEST_P(StoreTest, LostConnectionIsUnavailableAndTheNextCallReconnects) {
  if (GetParam() != StoreBackend::kPostgres) GTEST_SKIP() << "PostgreSQL only (SQLite has no connection to lose)";
  auto store = *Store::Open({db_});
  ASSERT_TRUE(store->Write({NewResource("parts/p", "parts")}, false).ok());
  ASSERT_TRUE(store->Get("parts/p").ok());
  const std::string name = db_.substr(std::string("postgresql:///").size(), db_.find('?') - 14);
  ExecSql("SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE datname = '" + name +
          "' AND pid <> pg_backend_pid()");
  EXPECT_EQ(store->Get("parts/p").status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(store->Write({NewResource("parts/q", "parts")}, false).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(store->Get("parts/p").ok());
  EXPECT_TRUE(store->Write({NewResource("parts/q", "parts")}, false).ok());
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreTest, ::testing::ValuesIn(binpick::testing::kStoreBackends),
                         binpick::testing::StoreBackendName);

}  // namespace
}  // namespace binpick::store

namespace binpick::store {
namespace {

TEST(DatabaseForLog, HidesThePasswordOfAPostgresUriAndKeepsFilePaths) {
  EXPECT_EQ(DatabaseForLog("data/binpick.db"), "data/binpick.db");
  EXPECT_EQ(DatabaseForLog("postgresql://binpick:s3cret@db:5432/binpick"), "postgresql://binpick:***@db:5432/binpick");
  EXPECT_EQ(DatabaseForLog("postgresql://db/binpick?user=u&password=s3cret&sslmode=require"),
            "postgresql://db/binpick?user=u&password=***&sslmode=require");
  EXPECT_EQ(DatabaseForLog("postgresql:///binpick?host=/tmp&port=5432"), "postgresql:///binpick?host=/tmp&port=5432");
}

}  // namespace
}  // namespace binpick::store
