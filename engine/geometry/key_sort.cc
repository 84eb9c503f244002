#include "engine/geometry/key_sort.h"

#include <algorithm>

namespace binpick {

void SortByKey(std::vector<std::pair<uint64_t, uint32_t>>* pairs) {
  const size_t n = pairs->size();
  if (n < 2) return;
  if (n < 256) {  // small inputs: the buckets would cost more than the sort
    std::stable_sort(pairs->begin(), pairs->end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    return;
  }
  uint64_t max_key = 0;
  for (const auto& p : *pairs) max_key = std::max(max_key, p.first);
  constexpr int kBits = 11;
  constexpr size_t kBuckets = size_t{1} << kBits;
  std::vector<std::pair<uint64_t, uint32_t>> buffer(n);
  std::vector<size_t> start(kBuckets);
  for (int shift = 0; shift < 64 && (max_key >> shift) != 0; shift += kBits) {
    std::fill(start.begin(), start.end(), 0);
    for (const auto& p : *pairs) ++start[(p.first >> shift) & (kBuckets - 1)];
    size_t sum = 0;
    for (size_t& s : start) {
      const size_t count = s;
      s = sum;
      sum += count;
    }
    for (const auto& p : *pairs) buffer[start[(p.first >> shift) & (kBuckets - 1)]++] = p;
    pairs->swap(buffer);
  }
}

}  // namespace binpick
