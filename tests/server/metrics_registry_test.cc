#include "server/metrics_registry.h"

#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace binpick::server {
namespace {

bool Contains(const std::string& text, const std::string& line) { return text.find(line + "\n") != std::string::npos; }

TEST(MetricsRegistry, RendersCountersGaugesAndHelpInTextFormat) {
  MetricsRegistry r;
  MetricFamily* c = r.AddCounter("x_requests_total", "Requests.", {"method", "code"});
  MetricFamily* g = r.AddGauge("x_in_flight", "Running.", {});
  c->Add({"PlanPicks", "OK"});
  c->Add({"PlanPicks", "OK"}, 2);
  c->Add({"PlanPicks", "OK"}, -5);  // a counter never goes down
  g->Add({}, 3);
  g->Add({}, -1);
  const std::string text = r.Render();
  EXPECT_TRUE(Contains(text, "# HELP x_requests_total Requests.")) << text;
  EXPECT_TRUE(Contains(text, "# TYPE x_requests_total counter")) << text;
  EXPECT_TRUE(Contains(text, "x_requests_total{method=\"PlanPicks\",code=\"OK\"} 3")) << text;
  EXPECT_TRUE(Contains(text, "# TYPE x_in_flight gauge")) << text;
  EXPECT_TRUE(Contains(text, "x_in_flight 2")) << text;
}

TEST(MetricsRegistry, HistogramBucketsAreCumulativeWithInfSumAndCount) {
  MetricsRegistry r;
  MetricFamily* h = r.AddHistogram("x_seconds", "Latency.", {"m"}, {0.1, 0.01, 1});  // unsorted on purpose
  for (double v : {0.005, 0.01, 0.05, 0.5, 7.0}) h->Observe({"a"}, v);
  const std::string text = r.Render();
  EXPECT_TRUE(Contains(text, "x_seconds_bucket{m=\"a\",le=\"0.01\"} 2")) << text;  // le is inclusive
  EXPECT_TRUE(Contains(text, "x_seconds_bucket{m=\"a\",le=\"0.1\"} 3")) << text;
  EXPECT_TRUE(Contains(text, "x_seconds_bucket{m=\"a\",le=\"1\"} 4")) << text;
  EXPECT_TRUE(Contains(text, "x_seconds_bucket{m=\"a\",le=\"+Inf\"} 5")) << text;
  EXPECT_TRUE(Contains(text, "x_seconds_count{m=\"a\"} 5")) << text;
  const size_t sum_at = text.find("x_seconds_sum{m=\"a\"} ");
  ASSERT_NE(sum_at, std::string::npos) << text;
  EXPECT_NEAR(std::stod(text.substr(sum_at + 21)), 7.565, 1e-12);
  EXPECT_EQ(h->Value({"a"}), 5);
}

TEST(MetricsRegistry, EscapesLabelValues) {
  MetricsRegistry r;
  r.AddCounter("x_total", "X.", {"cell"})->Add({"cells/a\"b\\c\nd"});
  EXPECT_TRUE(Contains(r.Render(), "x_total{cell=\"cells/a\\\"b\\\\c\\nd\"} 1")) << r.Render();
}

TEST(MetricsRegistry, CapsSeriesPerFamilyAndFoldsTheRestIntoOverflow) {
  MetricsRegistry r;
  MetricFamily* c = r.AddCounter("x_total", "X.", {"cell"}, 3);
  for (int i = 0; i < 100; ++i) c->Add({"cells/c" + std::to_string(i)});
  const std::string text = r.Render();
  EXPECT_TRUE(Contains(text, "x_total{cell=\"_overflow\"} 97")) << text;
  EXPECT_TRUE(Contains(text, "binpick_metrics_overflow_total 97")) << text;
  size_t lines = 0;
  for (size_t at = text.find("x_total{"); at != std::string::npos; at = text.find("x_total{", at + 1)) ++lines;
  EXPECT_EQ(lines, 4u) << "3 series + the overflow one";
}

TEST(MetricsRegistry, ConcurrentIncrementsAreAllCounted) {
  MetricsRegistry r;
  MetricFamily* c = r.AddCounter("x_total", "X.", {"t"});
  MetricFamily* h = r.AddHistogram("x_seconds", "X.", {}, {0.5});
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 10000; ++i) {
        c->Add({t % 2 == 0 ? "even" : "odd"});
        h->Observe({}, i % 2);
        if (i % 1000 == 0) (void)r.Render();
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(c->Value({"even"}) + c->Value({"odd"}), 80000);
  EXPECT_TRUE(Contains(r.Render(), "x_seconds_bucket{le=\"0.5\"} 40000")) << r.Render();
  EXPECT_TRUE(Contains(r.Render(), "x_seconds_count 80000"));
}

}  // namespace
}  // namespace binpick::server
