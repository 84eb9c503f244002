// Crash safety: a real binpickd is killed with SIGKILL at random moments while a client writes parts, grippers,
// cells, calibrations, part updates and pick outcomes and records every write the server acknowledged (the kill
// comes after 0-4 acknowledged writes + 0-40 ms, so at any point of a write). After every restart PRAGMA integrity_check must be ok and every acknowledged write must be there.
// ctest runs 50 kills in 2 lanes side by side (each its own binpickd and database); by hand:
// BINPICK_CRASH_KILLS=1000 [BINPICK_CRASH_LANES=N] [BINPICK_CRASH_SEED=S] build/bin/e2e_tests
// --gtest_filter='CrashSafetyE2E.*' (figures in README, Crash safety).

#include <signal.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"

#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

int EnvInt(const char* name, int fallback) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0' ? std::atoi(value) : fallback;
}

// What the server acknowledged: resource name -> revision, cell -> outcomes.
struct Acknowledged {
  std::map<std::string, int64_t> revisions;
  std::map<std::string, int64_t> outcomes;
  std::vector<std::string> cells, parts;
  int64_t next_id = 0;
  int64_t writes = 0;
};

// One random write at a time through the real client; an OK reply is recorded as acknowledged.
class MixedWriter {
 public:
  MixedWriter(client::Client* c, Acknowledged* acked, std::mt19937* rng) : c_(c), acked_(acked), rng_(rng) {
    part_template_ = DemoPart();
    gripper_template_ = DemoGripper();
  }

  grpc::Status WriteOne() {
    const int kind = std::uniform_int_distribution<int>(0, 9)(*rng_);
    if (kind == 0 || acked_->parts.empty()) return CreatePart();
    if (kind == 1) return CreateGripper();
    if (kind == 2 || acked_->cells.empty()) return CreateCell();
    if (kind <= 4) return CreateCalibration();
    if (kind == 5) return UpdatePart();
    return ReportOutcome();
  }

 private:
  std::string NextId(const char* prefix) { return prefix + std::to_string(acked_->next_id++); }
  template <typename T>
  const T& Pick(const std::vector<T>& from) {
    return from[std::uniform_int_distribution<size_t>(0, from.size() - 1)(*rng_)];
  }
  void Acknowledge(const std::string& name, int64_t revision) {
    acked_->revisions[name] = revision;
    ++acked_->writes;
  }

  grpc::Status CreatePart() {
    v1::CreatePartRequest req;
    req.set_part_id(NextId("p"));
    *req.mutable_part() = part_template_;
    v1::Part out;
    grpc::Status s = c_->parts().CreatePart(c_->NewContext().get(), req, &out);
    if (s.ok()) {
      Acknowledge(out.name(), out.revision());
      acked_->parts.push_back(out.name());
    }
    return s;
  }
  grpc::Status CreateGripper() {
    v1::CreateGripperRequest req;
    req.set_gripper_id(NextId("g"));
    *req.mutable_gripper() = gripper_template_;
    v1::Gripper out;
    grpc::Status s = c_->grippers().CreateGripper(c_->NewContext().get(), req, &out);
    if (s.ok()) Acknowledge(out.name(), out.revision());
    return s;
  }
  grpc::Status CreateCell() {
    v1::CreateCellRequest req;
    req.set_cell_id(NextId("c"));
    v1::Cell out;
    grpc::Status s = c_->cells().CreateCell(c_->NewContext().get(), req, &out);
    if (s.ok()) {
      Acknowledge(out.name(), out.revision());
      acked_->cells.push_back(out.name());
    }
    return s;
  }
  grpc::Status CreateCalibration() {
    v1::CreateCalibrationRequest req;
    req.set_parent(Pick(acked_->cells));
    req.set_calibration_id(NextId("k"));
    req.mutable_calibration()->set_kind(v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
    req.mutable_calibration()->set_active(true);
    for (double p : {0.5, 0.0, 1.2}) req.mutable_calibration()->mutable_x_ws()->add_position_m(p);
    for (double q : {0.0, 1.0, 0.0, 0.0}) req.mutable_calibration()->mutable_x_ws()->add_quaternion_wxyz(q);
    v1::Calibration out;
    grpc::Status s = c_->calibrations().CreateCalibration(c_->NewContext().get(), req, &out);
    if (s.ok()) Acknowledge(out.name(), out.revision());
    return s;
  }
  grpc::Status UpdatePart() {
    v1::UpdatePartRequest req;
    req.mutable_part()->set_name(Pick(acked_->parts));
    req.mutable_part()->set_display_name(NextId("renamed "));
    req.mutable_update_mask()->add_paths("display_name");
    v1::Part out;
    grpc::Status s = c_->parts().UpdatePart(c_->NewContext().get(), req, &out);
    if (s.ok()) Acknowledge(out.name(), out.revision());
    return s;
  }
  grpc::Status ReportOutcome() {
    v1::ReportPickOutcomeRequest req;
    req.set_cell(Pick(acked_->cells));
    req.set_part(Pick(acked_->parts));
    req.set_grasp_point("arm_x_end");
    req.set_success(std::bernoulli_distribution(0.8)(*rng_));
    for (double p : {0.4, -0.1, 0.02}) req.mutable_x_wt()->add_position_m(p);
    for (double q : {1.0, 0.0, 0.0, 0.0}) req.mutable_x_wt()->add_quaternion_wxyz(q);
    v1::ReportPickOutcomeResponse out;
    grpc::Status s = c_->picks().ReportPickOutcome(c_->NewContext().get(), req, &out);
    if (s.ok()) {
      ++acked_->outcomes[req.cell()];
      ++acked_->writes;
    }
    return s;
  }

  client::Client* c_;
  Acknowledged* acked_;
  std::mt19937* rng_;
  v1::Part part_template_;
  v1::Gripper gripper_template_;
};

// The rows of one query as key -> integer (read-only connection of its own).
std::map<std::string, int64_t> QueryCounts(const std::string& path, const char* sql) {
  std::map<std::string, int64_t> out;
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr) == SQLITE_OK) {
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      out[reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0))] = sqlite3_column_int64(stmt, 1);
    }
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return out;
}

std::string IntegrityCheck(const std::string& path) {
  std::map<std::string, int64_t> rows = QueryCounts(path, "SELECT integrity_check, 0 FROM pragma_integrity_check");
  return rows.size() == 1 ? rows.begin()->first : absl::StrCat(rows.size(), " problem lines");
}

// Acknowledged writes missing from the database at `path` (names, or "outcomes of <cell>").
std::vector<std::string> MissingWrites(const std::string& path, const Acknowledged& acked) {
  std::vector<std::string> missing;
  const auto revisions = QueryCounts(path, "SELECT name, revision FROM resources");
  for (const auto& [name, revision] : acked.revisions) {
    const auto it = revisions.find(name);
    if (it == revisions.end() || it->second < revision) missing.push_back(name);
  }
  const auto outcomes = QueryCounts(path, "SELECT cell, COUNT(*) FROM pick_outcomes GROUP BY cell");
  for (const auto& [cell, count] : acked.outcomes) {
    const auto it = outcomes.find(cell);
    if (it == outcomes.end() || it->second < count) missing.push_back("outcomes of " + cell);
  }
  return missing;
}

// The revision binpickd serves for `name` (0 when it cannot).
int64_t ServedRevision(client::Client& c, const std::string& name) {
  auto get = [&](auto call, auto request, auto response) -> int64_t {
    request.set_name(name);
    return call(c.NewContext().get(), request, &response).ok() ? response.revision() : 0;
  };
  if (name.rfind("parts/", 0) == 0) {
    return get([&](auto* x, auto& r, auto* o) { return c.parts().GetPart(x, r, o); }, v1::GetPartRequest(), v1::Part());
  }
  if (name.rfind("grippers/", 0) == 0) {
    return get([&](auto* x, auto& r, auto* o) { return c.grippers().GetGripper(x, r, o); }, v1::GetGripperRequest(),
               v1::Gripper());
  }
  if (name.find("/calibrations/") != std::string::npos) {
    return get([&](auto* x, auto& r, auto* o) { return c.calibrations().GetCalibration(x, r, o); },
               v1::GetCalibrationRequest(), v1::Calibration());
  }
  return get([&](auto* x, auto& r, auto* o) { return c.cells().GetCell(x, r, o); }, v1::GetCellRequest(), v1::Cell());
}

struct CycleFigures {
  int kills = 0, failed_while_alive = 0, integrity_failures = 0, missing = 0;
  double max_restart_ms = 0, total_restart_ms = 0;
};

// Starts binpickd, writes until a random moment SIGKILLs it, checks the file and the acknowledged writes.
void RunCycle(const std::string& db, std::mt19937* rng, Acknowledged* acked, CycleFigures* figures) {
  const auto start = std::chrono::steady_clock::now();
  BinpickdProcess server(db);
  ASSERT_TRUE(server.ok()) << "restart " << figures->kills << " failed (exit code " << server.exit_code()
                           << "): " << server.log();
  const double restart_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  figures->max_restart_ms = std::max(figures->max_restart_ms, restart_ms);
  figures->total_restart_ms += restart_ms;
  const std::vector<std::string> missing = MissingWrites(db, *acked);  // the server's view after the restart
  figures->missing += static_cast<int>(missing.size());
  EXPECT_TRUE(missing.empty()) << "after kill " << figures->kills << ": " << missing.size()
                               << " acknowledged writes missing, first " << missing.front();
  client::Client c = server.NewClient();
  MixedWriter writer(&c, acked, rng);
  // The kill comes after a random number of acknowledged writes and a random delay on top, so it lands at a
  // random point of a write (or between two) however slow the machine is.
  std::atomic<bool> killed{false};
  std::atomic<int> done{0};
  const int after_writes = std::uniform_int_distribution<int>(0, 4)(*rng);
  const int delay_us = std::uniform_int_distribution<int>(0, 40000)(*rng);
  std::thread killer([&] {
    while (done < after_writes) std::this_thread::sleep_for(std::chrono::microseconds(200));
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
    killed = true;
    server.Stop(/*hard=*/true);
  });
  for (;;) {
    grpc::Status s = writer.WriteOne();
    if (s.ok()) {
      ++done;
      continue;
    }
    if (!killed) {
      ++figures->failed_while_alive;
      ADD_FAILURE() << "a write failed while the server was up: " << s.error_code() << " " << s.error_message();
      killed = true;
      done = after_writes;  // let the killer go
    }
    break;
  }
  killer.join();
  ++figures->kills;
  const std::string integrity = IntegrityCheck(db);
  if (integrity != "ok") ++figures->integrity_failures;
  EXPECT_EQ(integrity, "ok") << "after kill " << figures->kills;
}

// One lane of kills: its own database, writer and random moments. Lanes run side by side (2 by default), so the
// kills cost half the wall time on two cores; each kill is checked as in one lane.
struct Lane {
  explicit Lane(int seed) : db(dir.file("crash.db")), rng(seed) {}
  TempDir dir;
  std::string db;
  std::mt19937 rng;
  Acknowledged acked;
  CycleFigures figures;
};

// The final restart of `lane`, checked like the others, and binpickd serves every acknowledged resource.
void CheckLastRestart(const Lane& lane) {
  BinpickdProcess last(lane.db);
  ASSERT_TRUE(last.ok()) << last.log();
  EXPECT_EQ(IntegrityCheck(lane.db), "ok");
  EXPECT_TRUE(MissingWrites(lane.db, lane.acked).empty());
  client::Client c = last.NewClient();
  int not_served = 0;
  for (const auto& [name, revision] : lane.acked.revisions) not_served += ServedRevision(c, name) < revision ? 1 : 0;
  EXPECT_EQ(not_served, 0) << "acknowledged resources binpickd does not serve after the last restart";
}

TEST(CrashSafetyE2E, EveryAcknowledgedWriteSurvivesRepeatedKillMinus9) {
  const int kills = EnvInt("BINPICK_CRASH_KILLS", 50);
  const int lanes = std::clamp(EnvInt("BINPICK_CRASH_LANES", 2), 1, std::max(1, kills));
  const int seed = EnvInt("BINPICK_CRASH_SEED", 14);
  std::vector<std::unique_ptr<Lane>> all;
  for (int l = 0; l < lanes; ++l) all.push_back(std::make_unique<Lane>(seed + l));
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  for (int l = 0; l < lanes; ++l) {
    threads.emplace_back([&, l] {
      Lane& lane = *all[l];
      const int share = kills / lanes + (l < kills % lanes ? 1 : 0);
      for (int i = 0; i < share && !::testing::Test::HasFatalFailure(); ++i) {
        RunCycle(lane.db, &lane.rng, &lane.acked, &lane.figures);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CycleFigures sum;
  int64_t writes = 0;
  size_t resources = 0, cells_with_outcomes = 0;
  for (const auto& lane : all) {
    const CycleFigures& f = lane->figures;
    sum.kills += f.kills;
    sum.failed_while_alive += f.failed_while_alive;
    sum.integrity_failures += f.integrity_failures;
    sum.missing += f.missing;
    sum.total_restart_ms += f.total_restart_ms;
    sum.max_restart_ms = std::max(sum.max_restart_ms, f.max_restart_ms);
    writes += lane->acked.writes;
    resources += lane->acked.revisions.size();
    cells_with_outcomes += lane->acked.outcomes.size();
  }
  std::printf("crash safety: %d kills in %d lanes, %lld acknowledged writes (%zu resources, %zu cells with outcomes), "
              "%d integrity failures, %d acknowledged writes missing, %d writes failed while up; restart mean %.0f "
              "ms, max %.0f ms; %.1f s\n",
              sum.kills, lanes, static_cast<long long>(writes), resources, cells_with_outcomes, sum.integrity_failures,
              sum.missing, sum.failed_while_alive, sum.total_restart_ms / std::max(1, sum.kills), sum.max_restart_ms,
              seconds);
  std::fflush(stdout);
  for (const auto& lane : all) CheckLastRestart(*lane);
  EXPECT_EQ(sum.kills, kills);
  EXPECT_GT(writes, kills) << "too few writes between the kills to test anything";
}

}  // namespace
}  // namespace binpick::testing
