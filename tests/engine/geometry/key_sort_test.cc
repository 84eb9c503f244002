#include "engine/geometry/key_sort.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

namespace binpick {
namespace {

using Pairs = std::vector<std::pair<uint64_t, uint32_t>>;

Pairs RandomPairs(size_t n, uint64_t max_key, uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<uint64_t> key(0, max_key);
  Pairs out(n);
  for (size_t i = 0; i < n; ++i) out[i] = {key(rng), static_cast<uint32_t>(i)};
  return out;
}

// Pairs built in index order must come out exactly as std::sort orders them (by key, then index), for key ranges
// needing one to six radix passes, with many equal keys, and below the small-input cut-off.
TEST(KeySortTest, MatchesStdSortForAllKeyWidths) {
  for (const uint64_t max_key : {uint64_t{0}, uint64_t{7}, uint64_t{2047}, uint64_t{1} << 20, uint64_t{1} << 40,
                                 ~uint64_t{0}}) {
    for (const size_t n : {size_t{0}, size_t{1}, size_t{100}, size_t{5000}}) {
      Pairs pairs = RandomPairs(n, max_key, static_cast<uint32_t>(n + max_key % 1000));
      Pairs expected = pairs;
      std::sort(expected.begin(), expected.end());
      SortByKey(&pairs);
      EXPECT_EQ(pairs, expected) << "max_key " << max_key << " n " << n;
    }
  }
}

TEST(KeySortTest, StableForInputNotInIndexOrder) {
  Pairs pairs = {{3, 9}, {1, 8}, {3, 2}, {1, 5}, {0, 7}};
  for (int k = 0; k < 300; ++k) pairs.push_back({static_cast<uint64_t>(k % 4), static_cast<uint32_t>(1000 - k)});
  Pairs expected = pairs;
  std::stable_sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  SortByKey(&pairs);
  EXPECT_EQ(pairs, expected);
}

}  // namespace
}  // namespace binpick
