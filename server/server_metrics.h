#pragma once
// ServerMetrics: binpickd's metric families (names in docs/operations-web.md) on a MetricsRegistry, and the few
// calls that feed them from the places every request already passes: RpcRunner (every RPC: count, latency,
// in flight), PickService (PlanPicks stages, detections, grasps, rejections, statuses; pick outcomes) and the
// repository (database latency). Thread-safe.

#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "server/metrics_registry.h"

namespace binpick::server {

// One PlanPicks reply, reduced to what the metrics count.
struct PlanPicksFigures {
  std::string cell;                                    // "cells/x" or "" (no cell)
  std::string status;                                  // PickStatus name
  int detections = 0, grasps = 0;
  std::vector<std::string> rejection_reasons;          // RejectionReason names, one per rejection
  std::vector<std::pair<std::string, double>> stages;  // stage name, seconds
};

class ServerMetrics {
 public:
  ServerMetrics();

  // An RPC finished: `cell` is the cell it served ("" when none); a call refused for a malformed or unknown
  // name, or for its token, is counted under cell "_rejected" so callers cannot create series at will.
  void ObserveRpc(const std::string& method, const absl::Status& status, const std::string& cell, double seconds);
  // Calls running now, per method (RpcRunner brackets every call).
  void AddInFlight(const std::string& method, double delta);
  void ObservePlanPicks(const PlanPicksFigures& figures);
  void ObservePickOutcome(const std::string& cell, bool success);
  // One store access (`operation`: "get", "list", "write", "delete", "record_outcome", ...).
  void ObserveDatabase(const std::string& operation, double seconds);
  // Derived-model cache lookups so far (mirrored at scrape time; `cache`: "part_model", ...).
  void SetCacheCounts(const std::string& cache, int64_t hits, int64_t misses);
  // glibc's heap now (mallinfo2: bytes in use, free inside the arenas, mmapped) and the resident set; sampled at
  // every scrape, so a growing RSS can be told apart: in_use growing = a leak, free growing = allocator growth.
  void SampleProcessMemory();

  // Calls running now and finished since start, over every method (the page's server health).
  double InFlightTotal() const { return in_flight_->Sum(); }
  double RequestsTotal() const { return requests_->Sum(); }

  MetricsRegistry& registry() { return registry_; }
  const MetricsRegistry& registry() const { return registry_; }

 private:
  MetricsRegistry registry_;
  MetricFamily* requests_;
  MetricFamily* request_seconds_;
  MetricFamily* in_flight_;
  MetricFamily* stage_seconds_;
  MetricFamily* plan_picks_;
  MetricFamily* detections_;
  MetricFamily* grasps_;
  MetricFamily* rejections_;
  MetricFamily* outcomes_;
  MetricFamily* db_seconds_;
  MetricFamily* cache_lookups_;
  MetricFamily* heap_bytes_;
  MetricFamily* resident_bytes_;
};

// Runs `call` (a store access) and, with `metrics`, records its time as database `operation`.
template <typename Call>
auto TimedDatabaseCall(ServerMetrics* metrics, const char* operation, Call&& call) -> decltype(call()) {
  const auto start = std::chrono::steady_clock::now();
  auto result = std::forward<Call>(call)();
  if (metrics != nullptr) {
    metrics->ObserveDatabase(operation,
                             std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return result;
}

}  // namespace binpick::server
