#pragma once
// SortByKey: orders (key, index) pairs by key, stably (pairs with equal keys keep their input order), so pairs
// built in index order come out exactly as std::sort would order them. LSD radix sort with 11-bit digits and only
// as many passes as the largest key needs: O(n) for the voxel and grid-cell keys of scene clouds, where std::sort
// of 100k+ pairs was a measurable share of a real-scan detection (tests/bench/real_scan_bench).

#include <cstdint>
#include <utility>
#include <vector>

namespace binpick {

void SortByKey(std::vector<std::pair<uint64_t, uint32_t>>* pairs);

}  // namespace binpick
