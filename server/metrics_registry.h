#pragma once
// MetricsRegistry: a small Prometheus-style registry of our own (prometheus-cpp is not in Debian): counters,
// gauges and histograms with fixed buckets, each a family of series keyed by label values, rendered in the
// Prometheus text exposition format 0.0.4. Label sets are bounded: a family holds at most `max_series` series and
// folds any further label set into one series whose values are all "_overflow" (counted in
// binpick_metrics_overflow_total), so a caller that names garbage cannot grow the process.
// Thread-safe: each family has its own mutex; families are created at start-up and live as long as the registry.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace binpick::server {

// One metric family: a name, its help text, the label names and one series per label-value tuple.
class MetricFamily {
 public:
  enum class Type { kCounter, kGauge, kHistogram };

  MetricFamily(Type type, std::string name, std::string help, std::vector<std::string> label_names,
               std::vector<double> buckets, size_t max_series);

  // Counters: adds `v` (>= 0; a negative amount is ignored, a counter never goes down). Gauges: adds `v`.
  void Add(const std::vector<std::string>& labels, double v = 1.0);
  // Gauges (and counters mirrored from a monotonic source at scrape time): sets the value.
  void Set(const std::vector<std::string>& labels, double v);
  // Histograms: counts `v` in the first bucket whose upper bound is >= v (and +Inf), adds it to _sum.
  void Observe(const std::vector<std::string>& labels, double v);

  // The value of one series (counter/gauge) or its observation count (histogram); 0 when it does not exist.
  double Value(const std::vector<std::string>& labels) const;
  // The sum of Value over every series.
  double Sum() const;
  // Appends the family's # HELP, # TYPE and sample lines to `out`.
  void Render(std::string* out) const;
  // Label sets folded into the "_overflow" series so far.
  uint64_t overflowed() const;
  const std::string& name() const { return name_; }

 private:
  struct Series {
    double value = 0;                     // counter / gauge
    std::vector<uint64_t> bucket_counts;  // histogram: per bucket (not cumulative), last = +Inf
    double sum = 0;
    uint64_t count = 0;
  };
  Series& SeriesFor(const std::vector<std::string>& labels);  // mu_ held
  std::string LabelText(const std::vector<std::string>& values, const std::string& extra) const;

  const Type type_;
  const std::string name_, help_;
  const std::vector<std::string> label_names_;
  const std::vector<double> buckets_;  // ascending upper bounds, +Inf implied
  const size_t max_series_;
  mutable std::mutex mu_;
  std::map<std::vector<std::string>, Series> series_;
  uint64_t overflowed_ = 0;
};

class MetricsRegistry {
 public:
  // Families are owned by the registry; the pointers stay valid for its lifetime. Names must be unique.
  MetricFamily* AddCounter(std::string name, std::string help, std::vector<std::string> label_names,
                           size_t max_series = 1000);
  MetricFamily* AddGauge(std::string name, std::string help, std::vector<std::string> label_names,
                         size_t max_series = 1000);
  MetricFamily* AddHistogram(std::string name, std::string help, std::vector<std::string> label_names,
                             std::vector<double> buckets, size_t max_series = 1000);
  // Runs before every Render (e.g. to mirror cache counters into gauges); registered at start-up only.
  void AddCollector(std::function<void()> collector);

  // Every family in registration order, in the text exposition format.
  std::string Render() const;

 private:
  MetricFamily* Add(std::unique_ptr<MetricFamily> family);

  mutable std::mutex mu_;  // guards families_ and collectors_ (the families lock themselves)
  std::vector<std::unique_ptr<MetricFamily>> families_;
  std::vector<std::function<void()>> collectors_;
};

// The content type of Render's output.
inline constexpr char kPrometheusTextContentType[] = "text/plain; version=0.0.4; charset=utf-8";

}  // namespace binpick::server
