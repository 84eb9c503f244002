#include "server/derived_cache.h"

#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

namespace binpick::server {
namespace {

using IntCache = DerivedCache<int>;

// Two concurrent misses of one key: the second arrives while the first builds (a 300 ms build).
TEST(DerivedCache, ConcurrentMissesOfOneKeyBuildOnce) {
  IntCache cache;
  std::atomic<int> builds{0};
  std::atomic<bool> building{false};
  auto build = [&]() -> IntCache::Result {
    ++builds;
    building = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    return std::make_shared<const int>(42);
  };
  IntCache::Result first, second;
  std::thread a([&] { first = cache.Get("k", build); });
  while (!building) std::this_thread::yield();
  std::thread b([&] { second = cache.Get("k", build); });
  a.join();
  b.join();
  EXPECT_EQ(builds.load(), 1);
  EXPECT_EQ(cache.builds(), 1);
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_EQ(first->get(), second->get()) << "both callers share the one model";
  EXPECT_EQ(cache.Get("k", build)->get(), first->get());
  EXPECT_EQ(builds.load(), 1);
}

TEST(DerivedCache, AFailedBuildIsSharedByItsWaitersAndNotCached) {
  IntCache cache;
  std::atomic<int> builds{0};
  std::atomic<bool> building{false};
  auto failing = [&]() -> IntCache::Result {
    ++builds;
    building = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    return absl::InvalidArgumentError("broken mesh");
  };
  IntCache::Result first, second;
  std::thread a([&] { first = cache.Get("k", failing); });
  while (!building) std::this_thread::yield();
  std::thread b([&] { second = cache.Get("k", failing); });
  a.join();
  b.join();
  EXPECT_EQ(builds.load(), 1);
  EXPECT_TRUE(absl::IsInvalidArgument(first.status()));
  EXPECT_TRUE(absl::IsInvalidArgument(second.status()));
  EXPECT_TRUE(cache.Get("k", [] { return IntCache::Result(std::make_shared<const int>(7)); }).ok());
  EXPECT_EQ(builds.load(), 1);
  EXPECT_EQ(cache.builds(), 2) << "the failure was not cached: the next call built again";
}

TEST(DerivedCache, AThrowingBuildReachesEveryWaiterAndTheNextCallBuildsAgain) {
  IntCache cache;
  std::atomic<bool> building{false};
  auto throwing = [&]() -> IntCache::Result {
    building = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    throw std::runtime_error("engine bug");
  };
  bool first_threw = false, second_threw = false;
  std::thread a([&] {
    try { (void)cache.Get("k", throwing); } catch (const std::runtime_error&) { first_threw = true; }
  });
  while (!building) std::this_thread::yield();
  std::thread b([&] {
    try { (void)cache.Get("k", throwing); } catch (const std::runtime_error&) { second_threw = true; }
  });
  a.join();
  b.join();
  EXPECT_TRUE(first_threw);
  EXPECT_TRUE(second_threw) << "a waiter must not hang or get a value when the build threw";
  EXPECT_EQ(*cache.Get("k", [] { return IntCache::Result(std::make_shared<const int>(7)); }).value(), 7);
}

// The stoppable Get (PlanPicks' model builds): each caller waits only while its own StopCheck is OK.
// A build that runs until `release` is set or its StopCheck says stop; `seen` gets what its StopCheck last said.
struct HeldBuild {
  std::atomic<bool> release{false}, running{false}, ended{false};
  std::atomic<int> builds{0};
  absl::Status seen;
  IntCache::StoppableBuild Fn() {
    return [this](const StopCheck& stop) -> IntCache::Result {
      ++builds;
      running = true;
      absl::Status s;
      while (!release && (s = stop()).ok()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      seen = s;
      ended = true;
      if (!s.ok()) return s;
      return std::make_shared<const int>(42);
    };
  }
};

void WaitFor(const std::atomic<bool>& flag) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!flag && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(flag.load()) << "not within 20 s";
}

void WaitForLookups(const IntCache& cache, int64_t n) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (cache.lookups() < n && std::chrono::steady_clock::now() < until) std::this_thread::yield();
  ASSERT_EQ(cache.lookups(), n);
}

// A StopCheck that answers `code` once `gone` is set.
StopCheck StopWhen(const std::atomic<bool>& gone, absl::StatusCode code) {
  return [&gone, code] { return gone ? absl::Status(code, "caller gone") : absl::OkStatus(); };
}

TEST(DerivedCache, ACallerLeavesAtItsDeadlineWhileTheBuildGoesOnForTheCache) {
  IntCache cache;
  HeldBuild held;
  std::atomic<bool> late{false};
  IntCache::Result left;
  std::thread caller([&] { left = cache.Get("k", held.Fn(), StopWhen(late, absl::StatusCode::kDeadlineExceeded)); });
  WaitFor(held.running);
  late = true;
  caller.join();  // returns while the build still runs (it has not been released)
  EXPECT_TRUE(absl::IsDeadlineExceeded(left.status())) << left.status();
  EXPECT_FALSE(held.ended.load()) << "the caller waited for the build";
  held.release = true;
  WaitFor(held.ended);
  EXPECT_TRUE(held.seen.ok()) << "the build was stopped: " << held.seen;
  IntCache::Result next = cache.Get("k", held.Fn(), {});  // joins the flight or hits the stored value
  ASSERT_TRUE(next.ok());
  EXPECT_EQ(**next, 42);
  EXPECT_EQ(held.builds.load(), 1);
  EXPECT_EQ(cache.builds(), 1);
}

TEST(DerivedCache, WhenEveryCallerIsCancelledTheBuildStopsAndNothingIsStored) {
  IntCache cache;
  HeldBuild held;
  std::atomic<bool> gone_a{false}, gone_b{false};
  IntCache::Result a, b;
  std::thread ta([&] { a = cache.Get("k", held.Fn(), StopWhen(gone_a, absl::StatusCode::kCancelled)); });
  WaitFor(held.running);
  std::thread tb([&] { b = cache.Get("k", held.Fn(), StopWhen(gone_b, absl::StatusCode::kCancelled)); });
  WaitForLookups(cache, 2);  // b has joined the flight
  gone_a = true;
  ta.join();
  EXPECT_TRUE(absl::IsCancelled(a.status()));
  // b still waits: the build goes on for it.
  EXPECT_FALSE(held.ended.load());
  gone_b = true;
  tb.join();
  EXPECT_TRUE(absl::IsCancelled(b.status()));
  WaitFor(held.ended);
  EXPECT_TRUE(absl::IsCancelled(held.seen)) << "the build was not told to stop: " << held.seen;
  EXPECT_EQ(held.builds.load(), 1) << "the second caller joined the first one's build";
  HeldBuild again;
  again.release = true;
  EXPECT_EQ(**cache.Get("k", again.Fn(), {}), 42);
  EXPECT_EQ(again.builds.load(), 1) << "the stopped build stored nothing";
}

TEST(DerivedCache, OneCancelledCallerOfTwoLeavesTheBuildToTheOther) {
  IntCache cache;
  HeldBuild held;
  std::atomic<bool> gone{false}, never{false};
  IntCache::Result cancelled, waited;
  std::thread ta([&] { cancelled = cache.Get("k", held.Fn(), StopWhen(gone, absl::StatusCode::kCancelled)); });
  WaitFor(held.running);
  std::thread tb([&] { waited = cache.Get("k", held.Fn(), StopWhen(never, absl::StatusCode::kCancelled)); });
  WaitForLookups(cache, 2);
  gone = true;
  ta.join();
  held.release = true;
  tb.join();
  EXPECT_TRUE(absl::IsCancelled(cancelled.status()));
  ASSERT_TRUE(waited.ok()) << waited.status();
  EXPECT_EQ(**waited, 42);
  EXPECT_TRUE(held.seen.ok());
}

TEST(DerivedCache, DestroyingTheCacheStopsTheBuildsLeftRunningForIt) {
  auto cache = std::make_unique<IntCache>();
  HeldBuild held;
  std::atomic<bool> late{false};
  std::thread caller([&] { (void)cache->Get("k", held.Fn(), StopWhen(late, absl::StatusCode::kDeadlineExceeded)); });
  WaitFor(held.running);
  late = true;
  caller.join();
  cache.reset();  // waits for the build, which its StopCheck now stops
  EXPECT_TRUE(held.ended.load());
  EXPECT_TRUE(absl::IsCancelled(held.seen)) << held.seen;
}

}  // namespace
}  // namespace binpick::server
