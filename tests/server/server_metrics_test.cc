#include "server/server_metrics.h"

#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace binpick::server {
namespace {

// The value of one series in the text format, or -1 when it is missing.
double SeriesValue(const std::string& text, const std::string& series) {
  const size_t at = text.find("\n" + series + " ");
  return at == std::string::npos ? -1 : std::atof(text.c_str() + at + series.size() + 2);
}

// The heap gauges follow the process's own allocations (what tells a leak from allocator growth under load:
// binpick-load prints them beside binpickd's RSS).
TEST(ServerMetrics, ReportsHeapBytesInUseAndTheResidentSet) {
  ServerMetrics metrics;
  const std::string before = metrics.registry().Render();
  const double in_use_before = SeriesValue(before, "binpick_process_heap_bytes{kind=\"in_use\"}");
  ASSERT_GT(in_use_before, 0) << before;
  EXPECT_GE(SeriesValue(before, "binpick_process_heap_bytes{kind=\"free\"}"), 0) << before;
  EXPECT_GE(SeriesValue(before, "binpick_process_heap_bytes{kind=\"mmapped\"}"), 0) << before;
  EXPECT_GT(SeriesValue(before, "binpick_process_resident_bytes"), 1 << 20) << before;

  // 32 MiB in 16 KiB blocks (under any mmap threshold, so from the arenas), touched.
  std::vector<std::unique_ptr<char[]>> blocks;
  for (int i = 0; i < 2048; ++i) {
    blocks.emplace_back(new char[16 << 10]);
    std::memset(blocks.back().get(), i & 0xff, 16 << 10);
  }
  const std::string during = metrics.registry().Render();
  EXPECT_GE(SeriesValue(during, "binpick_process_heap_bytes{kind=\"in_use\"}") - in_use_before, 32 << 20) << during;
  blocks.clear();
  const std::string after = metrics.registry().Render();
  EXPECT_LT(SeriesValue(after, "binpick_process_heap_bytes{kind=\"in_use\"}"), in_use_before + (4 << 20)) << after;
}

}  // namespace
}  // namespace binpick::server
