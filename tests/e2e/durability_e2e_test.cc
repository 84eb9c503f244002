// binpickd's database as a process sees it: a damaged file is refused at start with what to do; online backup
// (`binpick admin backup --out FILE`) while a client keeps writing: the copy passes integrity_check, holds every
// write acknowledged before the backup began, and a binpickd started on it serves it.

#include <sqlite3.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "tests/server/sqlite_probe.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

TEST(DatabaseStartE2E, RefusesADamagedDatabaseNamingTheFileAndWhatToDo) {
  TempDir dir;
  const std::string db = dir.file("db.sqlite");
  {
    BinpickdProcess first(db);
    ASSERT_TRUE(first.ok()) << first.log();
    client::Client c = first.NewClient();
    for (int i = 0; i < 40; ++i) {
      v1::CreatePartRequest req;
      req.set_part_id("p" + std::to_string(i));
      *req.mutable_part() = DemoPart();
      req.mutable_part()->set_display_name(std::string(500, 'x'));
      v1::Part out;
      ASSERT_TRUE(c.parts().CreatePart(c.NewContext().get(), req, &out).ok());
    }
  }  // stopped cleanly: the WAL is checkpointed into the file
  const auto size = std::filesystem::file_size(db);
  ASSERT_GT(size, 16u * 4096u);
  {
    std::fstream file(db, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(static_cast<std::streamoff>((size / 4096 / 2) * 4096));
    const std::string garbage(4096, '\xff');
    file.write(garbage.data(), garbage.size());
  }
  BinpickdProcess refused(db);
  EXPECT_FALSE(refused.ok());
  EXPECT_EQ(refused.exit_code(), 2) << refused.log();
  EXPECT_NE(refused.log().find("quick_check"), std::string::npos) << refused.log();
  EXPECT_NE(refused.log().find(db), std::string::npos) << refused.log();
  EXPECT_NE(refused.log().find("restore the latest backup"), std::string::npos) << refused.log();
}

class BackupE2E : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(server_.ok()) << server_.log(); }
  CommandResult Backup(const std::string& out, const std::string& token = kAdminToken) {
    return RunCommand(std::string(BINPICK_CLI_PATH) + " --server " + server_.address() + " --token '" + token +
                      "' admin backup --out " + out);
  }
  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
};

TEST_F(BackupE2E, BacksUpWhileWritesGoOnAndTheCopyServes) {
  client::Client c = server_.NewClient();
  v1::CreatePartRequest part;
  part.set_part_id("before");
  *part.mutable_part() = DemoPart();
  v1::Part created;
  ASSERT_TRUE(c.parts().CreatePart(c.NewContext().get(), part, &created).ok());
  v1::CreateCellRequest cell;
  cell.set_cell_id("c");
  v1::Cell created_cell;
  ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cell, &created_cell).ok());

  std::atomic<int64_t> acknowledged{0};
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    v1::ReportPickOutcomeRequest req;
    req.set_cell("cells/c");
    req.set_part("parts/before");
    req.set_grasp_point("arm_x_end");
    for (double p : {0.4, -0.1, 0.02}) req.mutable_x_wt()->add_position_m(p);
    for (double q : {1.0, 0.0, 0.0, 0.0}) req.mutable_x_wt()->add_quaternion_wxyz(q);
    while (!stop) {
      v1::ReportPickOutcomeResponse out;
      if (c.picks().ReportPickOutcome(c.NewContext().get(), req, &out).ok()) ++acknowledged;
    }
  });
  while (acknowledged < 50) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const int64_t before = acknowledged;
  const std::string copy = dir_.file("copy.db");
  const CommandResult backup = Backup(copy);
  const int64_t after = acknowledged;
  while (acknowledged < after + 20) std::this_thread::sleep_for(std::chrono::milliseconds(5));  // writes went on
  stop = true;
  writer.join();
  ASSERT_EQ(backup.exit_code, 0) << backup.out;
  EXPECT_NE(backup.out.find("sha256"), std::string::npos) << backup.out;
  EXPECT_FALSE(std::filesystem::exists(copy + ".part"));

  EXPECT_EQ(IntegrityCheck(copy), "ok");
  const int64_t in_copy = CountRows(copy, "SELECT COUNT(*) FROM pick_outcomes");
  EXPECT_GE(in_copy, before) << "writes acknowledged before the backup began are missing";
  EXPECT_LE(in_copy, after + 1) << "the copy holds writes made after it was done";  // +1: one in flight

  BinpickdProcess restored(copy);  // the restore procedure: binpickd on the copied file
  ASSERT_TRUE(restored.ok()) << restored.log();
  client::Client r = restored.NewClient(created_cell.token());  // the cell's token works on the copy
  v1::GetPartRequest get;
  get.set_name("parts/before");
  v1::Part got;
  EXPECT_TRUE(r.parts().GetPart(r.NewContext().get(), get, &got).ok());
  EXPECT_FALSE(got.mesh().data().empty());
}

TEST_F(BackupE2E, OnlyTheAdminTokenMayBackUp) {
  client::Client c = server_.NewClient();
  v1::CreateCellRequest cell;
  cell.set_cell_id("c");
  v1::Cell created;
  ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cell, &created).ok());
  const CommandResult by_cell = Backup(dir_.file("x.db"), created.token());
  EXPECT_EQ(by_cell.exit_code, 7) << by_cell.out;  // PERMISSION_DENIED
  const CommandResult unknown = Backup(dir_.file("y.db"), "not-a-token");
  EXPECT_EQ(unknown.exit_code, 16) << unknown.out;  // UNAUTHENTICATED
  EXPECT_FALSE(std::filesystem::exists(dir_.file("x.db")));
  EXPECT_FALSE(std::filesystem::exists(dir_.file("y.db")));
}

}  // namespace
}  // namespace binpick::testing
