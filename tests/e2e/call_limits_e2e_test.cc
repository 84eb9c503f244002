// Sharing one binpickd fairly, on a real server: the per-cell limit on concurrent PlanPicks, the server-side
// maximum deadline, and single flight for the first PlanPicks of a part (its models are built once).

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/plant_fixture.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

// A server with the plant catalog and cells "a" and "b"; their tokens.
struct Plant {
  explicit Plant(std::vector<std::string> flags) : server(dir.file("p.db"), std::move(flags)) {
    if (!server.ok()) return;
    client::Client admin = server.NewClient();
    if (!CreatePlantCatalog(admin).ok()) return;
    for (const char* id : {"a", "b"}) {
      absl::StatusOr<std::string> token = CreatePlantCell(admin, SharedPlantInputs(), id);
      if (!token.ok()) return;
      tokens.push_back(*token);
    }
  }
  bool ok() const { return server.ok() && tokens.size() == 2; }
  grpc::Status Pick3d(const std::string& cell, const std::string& token) const {
    client::Client c = server.NewClient(token);
    v1::PlanPicksResponse reply;
    return c.picks().PlanPicks(c.NewContext().get(), PlantPickRequest(SharedPlantInputs(), "cells/" + cell, true),
                               &reply);
  }
  TempDir dir;
  BinpickdProcess server;
  std::vector<std::string> tokens;
};

// `n` concurrent 3D PlanPicks for `cell`, started together; their codes.
std::vector<grpc::StatusCode> ConcurrentPicks(const Plant& plant, const std::string& cell, const std::string& token,
                                              int n, std::vector<std::string>* messages) {
  std::vector<grpc::Status> statuses(n);
  std::atomic<int> ready{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < n; ++i) {
    threads.emplace_back([&, i] {
      ++ready;
      while (ready < n) std::this_thread::yield();
      statuses[i] = plant.Pick3d(cell, token);
    });
  }
  for (std::thread& t : threads) t.join();
  std::vector<grpc::StatusCode> codes;
  for (const grpc::Status& s : statuses) {
    codes.push_back(s.error_code());
    if (messages != nullptr) messages->push_back(s.error_message());
  }
  return codes;
}

TEST(CallLimitsE2E, ACellOverItsConcurrentPlanPicksLimitIsRefusedAndTheOtherCellIsNot) {
  Plant plant({"--max-picks-per-cell", "1"});
  ASSERT_TRUE(plant.ok()) << plant.server.log();
  ASSERT_TRUE(plant.Pick3d("a", plant.tokens[0]).ok());  // models built: the calls below are the steady state
  std::vector<std::string> messages;
  std::vector<grpc::StatusCode> codes_b;
  std::thread other([&] { codes_b = ConcurrentPicks(plant, "b", plant.tokens[1], 1, nullptr); });
  const std::vector<grpc::StatusCode> codes_a = ConcurrentPicks(plant, "a", plant.tokens[0], 4, &messages);
  other.join();
  int ok = 0, refused = 0;
  for (size_t i = 0; i < codes_a.size(); ++i) {
    if (codes_a[i] == grpc::StatusCode::OK) ++ok;
    if (codes_a[i] == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      ++refused;
      EXPECT_NE(messages[i].find("cells/a already has 1 PlanPicks running"), std::string::npos) << messages[i];
    }
  }
  EXPECT_GE(ok, 1);
  EXPECT_GE(refused, 1) << "4 concurrent PlanPicks of one cell with --max-picks-per-cell 1";
  EXPECT_EQ(ok + refused, 4);
  ASSERT_EQ(codes_b.size(), 1u);
  EXPECT_EQ(codes_b[0], grpc::StatusCode::OK) << "cell b has its own slot";
}

TEST(CallLimitsE2E, TheServersMaximumDeadlineCutsACallThatAsksForLonger) {
  // The catalog is made without the cap (mesh uploads honour it too), then served by a binpickd with it.
  TempDir dir;
  std::string token;
  {
    BinpickdProcess setup(dir.file("p.db"));
    ASSERT_TRUE(setup.ok()) << setup.log();
    client::Client admin = setup.NewClient();
    ASSERT_TRUE(CreatePlantCatalog(admin).ok());
    absl::StatusOr<std::string> made = CreatePlantCell(admin, SharedPlantInputs(), "a");
    ASSERT_TRUE(made.ok()) << made.status();
    token = *made;
  }
  BinpickdProcess capped(dir.file("p.db"), {"--max-deadline-s", "0.001"});
  ASSERT_TRUE(capped.ok()) << capped.log();
  client::Client c = capped.NewClient(token);
  v1::PlanPicksResponse reply;
  const grpc::Status cut =
      c.picks().PlanPicks(c.NewContext().get(), PlantPickRequest(SharedPlantInputs(), "cells/a", true),
                          &reply);  // the client's deadline is 20 s
  EXPECT_EQ(cut.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << cut.error_message();
}

TEST(CallLimitsE2E, TwoConcurrentFirstPlanPicksOfAPartBuildItsModelsOnce) {
  Plant plant({"--log-level", "info"});
  ASSERT_TRUE(plant.ok()) << plant.server.log();
  std::vector<grpc::StatusCode> codes_b;
  std::thread other([&] { codes_b = ConcurrentPicks(plant, "b", plant.tokens[1], 1, nullptr); });
  const std::vector<grpc::StatusCode> codes_a = ConcurrentPicks(plant, "a", plant.tokens[0], 1, nullptr);
  other.join();
  EXPECT_EQ(codes_a[0], grpc::StatusCode::OK);
  EXPECT_EQ(codes_b[0], grpc::StatusCode::OK);
  const std::string log = plant.server.log();
  auto count = [&](const std::string& needle) {
    int n = 0;
    for (size_t at = log.find(needle); at != std::string::npos; at = log.find(needle, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("derived model built: 3D model of parts/l-joint"), 1) << log;
  EXPECT_EQ(count("derived model built: mesh of parts/l-joint"), 1) << log;
  EXPECT_EQ(count("derived model built: collision model of grippers/pg"), 1) << log;
}

}  // namespace
}  // namespace binpick::testing
