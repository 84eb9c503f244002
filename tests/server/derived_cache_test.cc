#include "server/derived_cache.h"

#include <atomic>
#include <chrono>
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

}  // namespace
}  // namespace binpick::server
