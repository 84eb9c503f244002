// Store durability on real SQLite files through a fault-injecting VFS: what is synced, what is refused at start,
// which codes failed writes give, that nothing is half-written and that reads keep being served.

#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <thread>

#include <gtest/gtest.h>

#include "tests/server/sqlite_probe.h"
#include "server/store/sqlite_db.h"
#include "server/store/store.h"
#include "tests/server/fault_vfs.h"

namespace binpick::store {
namespace {

using binpick::testing::IntegrityCheck;

using binpick::testing::FaultVfs;
using binpick::testing::WriteFault;

ResourceWrite Resource(const std::string& name, const std::string& collection, size_t mesh_bytes = 0) {
  ResourceWrite w;
  w.resource.name = name;
  w.resource.collection = collection;
  w.resource.body = "body of " + name;
  if (mesh_bytes > 0) w.meshes.push_back({"sha-of-" + name, std::string(mesh_bytes, 'm')});
  return w;
}

ResourceWrite Cell(const std::string& name, const std::string& token_sha256) {
  ResourceWrite w = Resource(name, "cells");
  w.token_sha256 = token_sha256;
  return w;
}

class StoreDurabilityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / "binpick-durable-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
    path_ = dir_ + "/store.db";
    FaultVfs::Get().Clear();
  }
  void TearDown() override {
    FaultVfs::Get().Clear();
    std::filesystem::remove_all(dir_);
  }
  std::unique_ptr<Store> OpenStore(int busy_timeout_ms = 5000) {
    StoreOptions options;
    options.path = path_;
    options.vfs = FaultVfs::kName;
    options.busy_timeout_ms = busy_timeout_ms;
    absl::StatusOr<std::unique_ptr<Store>> store = Store::Open(options);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? *std::move(store) : nullptr;
  }
  // A part and a cell (with token "base-token") that every fault must leave as they are.
  void WriteBaseState(Store& store) {
    std::vector<ResourceWrite> writes;
    writes.push_back(Resource("parts/base", "parts", 4096));
    writes.push_back(Cell("cells/base", "base-token"));
    ASSERT_TRUE(store.Write(std::move(writes), false).ok());
  }
  void ExpectBaseStateReadable(Store& store) {
    absl::StatusOr<StoredResource> part = store.Get("parts/base");
    ASSERT_TRUE(part.ok()) << part.status();
    EXPECT_EQ(part->body, "body of parts/base");
    absl::StatusOr<std::string> cell = store.CellOfToken("base-token");
    ASSERT_TRUE(cell.ok()) << cell.status();
    EXPECT_EQ(*cell, "cells/base");
    absl::StatusOr<ListPage> parts = store.List("parts", "", 100, "");
    ASSERT_TRUE(parts.ok()) << parts.status();
    EXPECT_FALSE(parts->resources.empty());
  }
  std::string dir_, path_;
};

// In WAL mode synchronous=NORMAL does not sync the WAL at commit: a power cut can lose the last commits. A new
// cell (and its token) or a delete grants or revokes access, so it must be on disk before it is acknowledged.
TEST_F(StoreDurabilityTest, CellTokenAndDeleteWritesAreSyncedBeforeTheyAreAcknowledged) {
  std::unique_ptr<Store> store = OpenStore();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->Write({Resource("parts/p", "parts")}, false).ok());
  FaultVfs::Get().Clear();
  ASSERT_TRUE(store->Write({Resource("parts/q", "parts")}, false).ok());
  EXPECT_EQ(FaultVfs::Get().wal_syncs(), 0) << "a plain part write is not synced (synchronous=NORMAL)";

  FaultVfs::Get().Clear();
  ASSERT_TRUE(store->Write({Cell("cells/c", "token-c")}, /*durable=*/false).ok());
  EXPECT_GE(FaultVfs::Get().wal_syncs(), 1) << "a cell with its token must be synced at commit";

  FaultVfs::Get().Clear();
  ASSERT_TRUE(store->Delete("cells/c").ok());
  EXPECT_GE(FaultVfs::Get().wal_syncs(), 1) << "a delete (here: a cell and its token) must be synced at commit";

  FaultVfs::Get().Clear();
  ASSERT_TRUE(store->Write({Resource("parts/r", "parts")}, false).ok());
  EXPECT_EQ(FaultVfs::Get().wal_syncs(), 0) << "synchronous is back to NORMAL after a durable write";
}

TEST_F(StoreDurabilityTest, RefusesToStartWhenWalCannotBeSet) {
  FaultVfs::Get().SetNoSharedMemory(true);
  StoreOptions options;
  options.path = path_;
  options.vfs = FaultVfs::kName;
  absl::StatusOr<std::unique_ptr<Store>> store = Store::Open(options);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(store.status().message().find("journal_mode=WAL could not be set"), std::string::npos) << store.status();
  EXPECT_NE(store.status().message().find(path_), std::string::npos) << store.status();
}

TEST_F(StoreDurabilityTest, RefusesADamagedFileNamingItAndWhatToDo) {
  {
    std::unique_ptr<Store> store = OpenStore();
    ASSERT_NE(store, nullptr);
    for (int i = 0; i < 300; ++i) {
      ResourceWrite w = Resource("parts/p" + std::to_string(i), "parts");
      w.resource.body = std::string(400, static_cast<char>('a' + i % 26));
      ASSERT_TRUE(store->Write({w}, false).ok());
    }
  }  // the last connection closed: WAL checkpointed into the main file
  const auto size = std::filesystem::file_size(path_);
  ASSERT_GT(size, 40u * 4096u);
  {
    std::fstream file(path_, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(static_cast<std::streamoff>((size / 4096 / 2) * 4096));
    const std::string garbage(4096, '\xff');
    file.write(garbage.data(), garbage.size());
  }
  StoreOptions plain;
  plain.path = path_;
  absl::StatusOr<std::unique_ptr<Store>> store = Store::Open(plain);
  ASSERT_FALSE(store.ok()) << "a damaged database was opened";
  EXPECT_EQ(store.status().code(), absl::StatusCode::kDataLoss) << store.status();
  EXPECT_NE(store.status().message().find(path_), std::string::npos) << store.status();
  EXPECT_NE(store.status().message().find("quick_check"), std::string::npos) << store.status();
  EXPECT_NE(store.status().message().find("restore the latest backup"), std::string::npos) << store.status();
}

// Extended result codes are on, so BUSY arrives as BUSY_SNAPSHOT, I/O errors as IOERR_WRITE, ... : they used to
// fall through to INTERNAL.
TEST_F(StoreDurabilityTest, SqliteErrorsMapToRetryableAndSpecificCodes) {
  absl::StatusOr<std::unique_ptr<SqliteDb>> db = SqliteDb::Open(path_);
  ASSERT_TRUE(db.ok());
  const std::vector<std::pair<int, absl::StatusCode>> cases = {
      {SQLITE_BUSY, absl::StatusCode::kUnavailable},           {SQLITE_BUSY_SNAPSHOT, absl::StatusCode::kUnavailable},
      {SQLITE_BUSY_TIMEOUT, absl::StatusCode::kUnavailable},   {SQLITE_LOCKED, absl::StatusCode::kUnavailable},
      {SQLITE_LOCKED_SHAREDCACHE, absl::StatusCode::kUnavailable},
      {SQLITE_IOERR_WRITE, absl::StatusCode::kUnavailable},    {SQLITE_IOERR_FSYNC, absl::StatusCode::kUnavailable},
      {SQLITE_FULL, absl::StatusCode::kResourceExhausted},     {SQLITE_CORRUPT, absl::StatusCode::kDataLoss},
      {SQLITE_CORRUPT_INDEX, absl::StatusCode::kDataLoss},     {SQLITE_NOTADB, absl::StatusCode::kDataLoss},
      {SQLITE_READONLY_DBMOVED, absl::StatusCode::kFailedPrecondition},
      {SQLITE_CONSTRAINT_UNIQUE, absl::StatusCode::kAlreadyExists},
      {SQLITE_CONSTRAINT_FOREIGNKEY, absl::StatusCode::kFailedPrecondition},
  };
  for (const auto& [rc, code] : cases) {
    EXPECT_EQ((*db)->Error(rc, "test").code(), code) << sqlite3_errstr(rc) << " (" << rc << ")";
  }
}

TEST_F(StoreDurabilityTest, AWriteBehindAnotherWritersLockIsUnavailableAndReadsGoOn) {
  std::unique_ptr<Store> store = OpenStore(/*busy_timeout_ms=*/50);
  ASSERT_NE(store, nullptr);
  WriteBaseState(*store);
  sqlite3* other = nullptr;  // another process's writer, holding the write lock
  ASSERT_EQ(sqlite3_open(path_.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);
  absl::StatusOr<std::vector<StoredResource>> blocked = store->Write({Resource("parts/late", "parts")}, false);
  EXPECT_EQ(blocked.status().code(), absl::StatusCode::kUnavailable) << blocked.status();
  EXPECT_NE(blocked.status().message().find("retry"), std::string::npos) << blocked.status();
  ExpectBaseStateReadable(*store);
  sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(other);
  EXPECT_TRUE(store->Write({Resource("parts/late", "parts")}, false).ok());
}

// A 256 MiB mesh takes seconds to write; readers (token lookups of every PlanPicks, Get, List) must not queue
// behind it. The writer is held inside its disk write here, so a read that waits for it never returns.
TEST_F(StoreDurabilityTest, ReadsAreServedWhileAWriteIsStuckOnTheDisk) {
  std::unique_ptr<Store> store = OpenStore();
  ASSERT_NE(store, nullptr);
  WriteBaseState(*store);
  FaultVfs::Get().PauseWrites();
  std::thread writer([&] { EXPECT_TRUE(store->Write({Resource("parts/big", "parts", 1 << 20)}, false).ok()); });
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (FaultVfs::Get().blocked_writers() == 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GT(FaultVfs::Get().blocked_writers(), 0) << "the write never reached the disk";
  std::future<void> reads = std::async(std::launch::async, [&] { ExpectBaseStateReadable(*store); });
  const bool served = reads.wait_for(std::chrono::seconds(5)) == std::future_status::ready;
  FaultVfs::Get().ReleaseWrites();
  writer.join();
  reads.get();
  EXPECT_TRUE(served) << "reads waited behind the write";
  EXPECT_TRUE(store->Get("parts/big").ok());
}

TEST_F(StoreDurabilityTest, TokenLookupsForgetDeletedAndRecreatedCells) {
  std::unique_ptr<Store> store = OpenStore();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->Write({Cell("cells/c", "token-1")}, false).ok());
  EXPECT_EQ(*store->CellOfToken("token-1"), "cells/c");
  EXPECT_EQ(*store->CellOfToken("token-1"), "cells/c");  // now from the cache
  ASSERT_TRUE(store->Delete("cells/c").ok());
  EXPECT_TRUE(absl::IsNotFound(store->CellOfToken("token-1").status())) << "a deleted cell's token still works";
  ASSERT_TRUE(store->Write({Cell("cells/c", "token-2")}, false).ok());
  EXPECT_EQ(*store->CellOfToken("token-2"), "cells/c");
  EXPECT_TRUE(absl::IsNotFound(store->CellOfToken("token-1").status()));
}

// Two binpickd processes on one file: the one that did not delete the cell stops accepting its token once the
// cached lookup expires (its own cache is dropped at once, above).
TEST_F(StoreDurabilityTest, AnotherServersDeleteIsSeenWhenTheCachedTokenExpires) {
  StoreOptions options;
  options.path = path_;
  options.token_cache_ttl_ms = 300;
  absl::StatusOr<std::unique_ptr<Store>> replica = Store::Open(options);
  absl::StatusOr<std::unique_ptr<Store>> deleter = Store::Open(options);
  ASSERT_TRUE(replica.ok() && deleter.ok());
  ASSERT_TRUE((*deleter)->Write({Cell("cells/c", "token-1")}, false).ok());
  EXPECT_EQ(*(*replica)->CellOfToken("token-1"), "cells/c");
  ASSERT_TRUE((*deleter)->Delete("cells/c").ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  EXPECT_TRUE(absl::IsNotFound((*replica)->CellOfToken("token-1").status()))
      << "a token deleted by another server is accepted past the cache time";
}

struct FaultCase {
  WriteFault fault;
  absl::StatusCode code;
  const char* name;
};

void PrintTo(const FaultCase& c, std::ostream* os) { *os << c.name; }

class StoreWriteFaultTest : public StoreDurabilityTest, public ::testing::WithParamInterface<FaultCase> {};

// The n-th disk write of a part + cell write fails, for every n until the write gets through: the caller gets the
// fault's code, the database passes integrity_check, holds exactly what it held before (the failed resources are
// not there, not even in part), reads were served during the fault, and the next write works.
TEST_P(StoreWriteFaultTest, FailedWritesGiveClearCodesAndLeaveThePreviousStateIntact) {
  std::unique_ptr<Store> store = OpenStore();
  ASSERT_NE(store, nullptr);
  WriteBaseState(*store);
  int failures = 0;
  for (int n = 0; n < 400; ++n) {
    const std::string id = std::to_string(n);
    FaultVfs::Get().Clear();
    FaultVfs::Get().FailWritesAfter(n, GetParam().fault);
    std::vector<ResourceWrite> writes;
    writes.push_back(Resource("parts/new" + id, "parts", 64 << 10));
    writes.push_back(Cell("cells/new" + id, "token-new" + id));
    absl::StatusOr<std::vector<StoredResource>> written = store->Write(std::move(writes), false);
    ExpectBaseStateReadable(*store);  // during the fault
    const bool faulted = FaultVfs::Get().failed_writes() > 0;
    FaultVfs::Get().Clear();
    if (written.ok()) {
      EXPECT_FALSE(faulted) << "a write that hit a fault was acknowledged";
      EXPECT_TRUE(store->Get("parts/new" + id).ok());
      break;
    }
    ++failures;
    EXPECT_EQ(written.status().code(), GetParam().code) << "n=" << n << ": " << written.status();
    EXPECT_EQ(IntegrityCheck(path_), "ok") << "n=" << n;
    EXPECT_TRUE(absl::IsNotFound(store->Get("parts/new" + id).status())) << "n=" << n;
    EXPECT_TRUE(absl::IsNotFound(store->Get("cells/new" + id).status())) << "n=" << n;
    EXPECT_TRUE(absl::IsNotFound(store->CellOfToken("token-new" + id).status())) << "n=" << n;
    ExpectBaseStateReadable(*store);
    ASSERT_TRUE(store->Write({Resource("parts/after" + id, "parts")}, false).ok()) << "n=" << n;
  }
  EXPECT_GT(failures, 2) << "the fault never hit the write";
  std::printf("%s: the write failed at each of its first %d disk writes, then went through\n", GetParam().name,
              failures);
  EXPECT_EQ(IntegrityCheck(path_), "ok");
}

INSTANTIATE_TEST_SUITE_P(Faults, StoreWriteFaultTest,
                         ::testing::Values(FaultCase{WriteFault::kIoError, absl::StatusCode::kUnavailable, "IoError"},
                                           FaultCase{WriteFault::kDiskFull, absl::StatusCode::kResourceExhausted,
                                                     "DiskFull"},
                                           FaultCase{WriteFault::kShortWrite, absl::StatusCode::kUnavailable,
                                                     "ShortWrite"}),
                         [](const ::testing::TestParamInfo<FaultCase>& info) { return info.param.name; });

}  // namespace
}  // namespace binpick::store
