#include "server/metrics_registry.h"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace binpick::server {
namespace {

// A sample value as Prometheus reads it: shortest round-trip decimal, +Inf/-Inf/NaN spelled its way.
std::string Number(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, result.ptr);
}

// Label values escape backslash, double quote and newline (text format 0.0.4).
std::string EscapeLabelValue(const std::string& value) {
  std::string out;
  out.reserve(value.size());
  for (char c : value) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

const char* TypeName(MetricFamily::Type type) {
  switch (type) {
    case MetricFamily::Type::kCounter: return "counter";
    case MetricFamily::Type::kGauge: return "gauge";
    case MetricFamily::Type::kHistogram: return "histogram";
  }
  return "untyped";
}

}  // namespace

MetricFamily::MetricFamily(Type type, std::string name, std::string help, std::vector<std::string> label_names,
                           std::vector<double> buckets, size_t max_series)
    : type_(type), name_(std::move(name)), help_(std::move(help)), label_names_(std::move(label_names)),
      buckets_(std::move(buckets)), max_series_(std::max<size_t>(1, max_series)) {}

MetricFamily::Series& MetricFamily::SeriesFor(const std::vector<std::string>& labels) {
  std::vector<std::string> key = labels;
  key.resize(label_names_.size());  // a caller passing too few or too many values cannot make a malformed line
  if (auto it = series_.find(key); it != series_.end()) return it->second;
  if (series_.size() >= max_series_) {
    ++overflowed_;
    key.assign(label_names_.size(), "_overflow");
  }
  Series& series = series_[key];
  if (type_ == Type::kHistogram && series.bucket_counts.empty()) series.bucket_counts.assign(buckets_.size() + 1, 0);
  return series;
}

void MetricFamily::Add(const std::vector<std::string>& labels, double v) {
  if (type_ == Type::kCounter && !(v >= 0)) return;
  std::lock_guard<std::mutex> lock(mu_);
  SeriesFor(labels).value += v;
}

void MetricFamily::Set(const std::vector<std::string>& labels, double v) {
  std::lock_guard<std::mutex> lock(mu_);
  SeriesFor(labels).value = v;
}

void MetricFamily::Observe(const std::vector<std::string>& labels, double v) {
  if (std::isnan(v)) return;
  std::lock_guard<std::mutex> lock(mu_);
  Series& series = SeriesFor(labels);
  const size_t bucket = std::lower_bound(buckets_.begin(), buckets_.end(), v) - buckets_.begin();
  ++series.bucket_counts[bucket];
  series.sum += v;
  ++series.count;
}

double MetricFamily::Value(const std::vector<std::string>& labels) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = series_.find(labels);
  if (it == series_.end()) return 0;
  return type_ == Type::kHistogram ? static_cast<double>(it->second.count) : it->second.value;
}

double MetricFamily::Sum() const {
  std::lock_guard<std::mutex> lock(mu_);
  double sum = 0;
  for (const auto& [labels, series] : series_) {
    sum += type_ == Type::kHistogram ? static_cast<double>(series.count) : series.value;
  }
  return sum;
}

uint64_t MetricFamily::overflowed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return overflowed_;
}

std::string MetricFamily::LabelText(const std::vector<std::string>& values, const std::string& extra) const {
  std::string out;
  for (size_t i = 0; i < label_names_.size(); ++i) {
    if (!out.empty()) out += ',';
    out += label_names_[i] + "=\"" + EscapeLabelValue(values[i]) + "\"";
  }
  if (!extra.empty()) out += (out.empty() ? "" : ",") + extra;
  return out.empty() ? out : "{" + out + "}";
}

void MetricFamily::Render(std::string* out) const {
  std::lock_guard<std::mutex> lock(mu_);
  *out += "# HELP " + name_ + " " + help_ + "\n# TYPE " + name_ + " " + TypeName(type_) + "\n";
  for (const auto& [labels, series] : series_) {
    if (type_ != Type::kHistogram) {
      *out += name_ + LabelText(labels, "") + " " + Number(series.value) + "\n";
      continue;
    }
    uint64_t cumulative = 0;
    for (size_t b = 0; b <= buckets_.size(); ++b) {
      cumulative += series.bucket_counts[b];
      const std::string le = b < buckets_.size() ? Number(buckets_[b]) : "+Inf";
      *out += name_ + "_bucket" + LabelText(labels, "le=\"" + le + "\"") + " " + std::to_string(cumulative) + "\n";
    }
    *out += name_ + "_sum" + LabelText(labels, "") + " " + Number(series.sum) + "\n";
    *out += name_ + "_count" + LabelText(labels, "") + " " + std::to_string(series.count) + "\n";
  }
}

MetricFamily* MetricsRegistry::Add(std::unique_ptr<MetricFamily> family) {
  std::lock_guard<std::mutex> lock(mu_);
  families_.push_back(std::move(family));
  return families_.back().get();
}

MetricFamily* MetricsRegistry::AddCounter(std::string name, std::string help, std::vector<std::string> label_names,
                                          size_t max_series) {
  return Add(std::make_unique<MetricFamily>(MetricFamily::Type::kCounter, std::move(name), std::move(help),
                                            std::move(label_names), std::vector<double>{}, max_series));
}

MetricFamily* MetricsRegistry::AddGauge(std::string name, std::string help, std::vector<std::string> label_names,
                                        size_t max_series) {
  return Add(std::make_unique<MetricFamily>(MetricFamily::Type::kGauge, std::move(name), std::move(help),
                                            std::move(label_names), std::vector<double>{}, max_series));
}

MetricFamily* MetricsRegistry::AddHistogram(std::string name, std::string help, std::vector<std::string> label_names,
                                            std::vector<double> buckets, size_t max_series) {
  std::sort(buckets.begin(), buckets.end());
  buckets.erase(std::unique(buckets.begin(), buckets.end()), buckets.end());
  return Add(std::make_unique<MetricFamily>(MetricFamily::Type::kHistogram, std::move(name), std::move(help),
                                            std::move(label_names), std::move(buckets), max_series));
}

void MetricsRegistry::AddCollector(std::function<void()> collector) {
  std::lock_guard<std::mutex> lock(mu_);
  collectors_.push_back(std::move(collector));
}

std::string MetricsRegistry::Render() const {
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& collect : collectors_) collect();
  std::string out;
  uint64_t overflowed = 0;
  for (const auto& family : families_) {
    family->Render(&out);
    overflowed += family->overflowed();
  }
  out += "# HELP binpick_metrics_overflow_total Label sets folded into an _overflow series (cardinality cap).\n"
         "# TYPE binpick_metrics_overflow_total counter\nbinpick_metrics_overflow_total " +
         std::to_string(overflowed) + "\n";
  return out;
}

}  // namespace binpick::server
