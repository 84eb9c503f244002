#include "server/server_metrics.h"

#include <malloc.h>
#include <unistd.h>

#include <fstream>

#include "absl/strings/str_cat.h"

// Under AddressSanitizer (the asan and fuzz presets) malloc is ASan's allocator and glibc's mallinfo2 reads 0.
#if defined(__SANITIZE_ADDRESS__)
#define BINPICK_ASAN_HEAP 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define BINPICK_ASAN_HEAP 1
#endif
#endif
#ifdef BINPICK_ASAN_HEAP
// The sanitizer runtime's allocator statistics (libasan exports them; gcc ships no header declaring them).
extern "C" size_t __sanitizer_get_current_allocated_bytes();
extern "C" size_t __sanitizer_get_free_bytes();
#endif

namespace binpick::server {
namespace {

struct HeapBytes {
  double in_use = 0, free = 0, mmapped = 0;
};

// The allocator's figures: glibc's arenas, or ASan's allocator (in use, free in its heap; it has no mmapped kind).
HeapBytes ReadHeapBytes() {
#ifdef BINPICK_ASAN_HEAP
  return {static_cast<double>(__sanitizer_get_current_allocated_bytes()),
          static_cast<double>(__sanitizer_get_free_bytes()), 0};
#else
  const struct mallinfo2 heap = mallinfo2();
  return {static_cast<double>(heap.uordblks), static_cast<double>(heap.fordblks), static_cast<double>(heap.hblkhd)};
#endif
}

// Latency buckets, seconds: sub-millisecond catalog reads up to the 30 s maximum deadline.
const std::vector<double> kLatencyBuckets = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1,
                                             0.25,   0.5,   1,      2,     5,     10,    30};
const std::vector<double> kCountBuckets = {0, 1, 2, 3, 4, 6, 8, 12, 16, 32, 64};
// Cells are bounded by the catalog; this caps the series a family keeps however many cells there are.
constexpr size_t kMaxCellSeries = 2000;

bool RefusedBeforeServing(absl::StatusCode code) {
  return code == absl::StatusCode::kInvalidArgument || code == absl::StatusCode::kNotFound ||
         code == absl::StatusCode::kUnauthenticated || code == absl::StatusCode::kPermissionDenied;
}

}  // namespace

ServerMetrics::ServerMetrics() {
  MetricsRegistry& r = registry_;
  requests_ = r.AddCounter("binpick_grpc_requests_total", "RPCs finished, by method and status code.",
                           {"method", "code"});
  request_seconds_ = r.AddHistogram("binpick_grpc_request_duration_seconds",
                                    "RPC latency (authentication to reply), by method and cell.", {"method", "cell"},
                                    kLatencyBuckets, kMaxCellSeries);
  in_flight_ = r.AddGauge("binpick_grpc_in_flight_requests", "RPCs running now, by method.", {"method"});
  stage_seconds_ = r.AddHistogram("binpick_plan_picks_stage_duration_seconds",
                                  "PlanPicks stage times (resolve, decode, model, detect.*, grasp.*, total).",
                                  {"stage"}, kLatencyBuckets, 200);
  plan_picks_ = r.AddCounter("binpick_plan_picks_total", "PlanPicks answered, by cell and pick status.",
                             {"cell", "status"}, kMaxCellSeries);
  detections_ = r.AddHistogram("binpick_plan_picks_detections", "Detections per answered PlanPicks.", {},
                               kCountBuckets);
  grasps_ = r.AddHistogram("binpick_plan_picks_grasps", "Grasps offered per answered PlanPicks.", {}, kCountBuckets);
  rejections_ = r.AddCounter("binpick_plan_picks_rejections_total", "Rejected candidates, by reason.", {"reason"});
  outcomes_ = r.AddCounter("binpick_pick_outcomes_total", "Pick outcomes reported (ReportPickOutcome).",
                           {"cell", "result"}, kMaxCellSeries);
  db_seconds_ = r.AddHistogram("binpick_db_operation_duration_seconds", "Store (SQLite) calls, by operation.",
                               {"operation"}, kLatencyBuckets);
  cache_lookups_ = r.AddCounter("binpick_derived_cache_lookups_total",
                                "Derived-model cache lookups, by cache and result (hit/miss).", {"cache", "result"});
  heap_bytes_ = r.AddGauge("binpick_process_heap_bytes",
                           "glibc heap (mallinfo2; under ASan its allocator's): in_use (allocated), free (held in the "
                           "arenas), mmapped.",
                           {"kind"});
  resident_bytes_ = r.AddGauge("binpick_process_resident_bytes", "Resident set size (RSS) of binpickd.", {});
  r.AddCollector([this] { SampleProcessMemory(); });
}

void ServerMetrics::ObserveRpc(const std::string& method, const absl::Status& status, const std::string& cell,
                               double seconds) {
  const std::string code = absl::StatusCodeToString(status.code());
  requests_->Add({method, code});
  request_seconds_->Observe({method, RefusedBeforeServing(status.code()) && !cell.empty() ? "_rejected" : cell},
                            seconds);
}

void ServerMetrics::AddInFlight(const std::string& method, double delta) { in_flight_->Add({method}, delta); }

void ServerMetrics::ObservePlanPicks(const PlanPicksFigures& f) {
  plan_picks_->Add({f.cell, f.status});
  detections_->Observe({}, f.detections);
  grasps_->Observe({}, f.grasps);
  for (const std::string& reason : f.rejection_reasons) rejections_->Add({reason});
  for (const auto& [stage, seconds] : f.stages) stage_seconds_->Observe({stage}, seconds);
}

void ServerMetrics::ObservePickOutcome(const std::string& cell, bool success) {
  outcomes_->Add({cell, success ? "success" : "failure"});
}

void ServerMetrics::ObserveDatabase(const std::string& operation, double seconds) {
  db_seconds_->Observe({operation}, seconds);
}

void ServerMetrics::SetCacheCounts(const std::string& cache, int64_t hits, int64_t misses) {
  cache_lookups_->Set({cache, "hit"}, static_cast<double>(hits));
  cache_lookups_->Set({cache, "miss"}, static_cast<double>(misses));
}

void ServerMetrics::SampleProcessMemory() {
  const HeapBytes heap = ReadHeapBytes();
  heap_bytes_->Set({"in_use"}, heap.in_use);
  heap_bytes_->Set({"free"}, heap.free);
  heap_bytes_->Set({"mmapped"}, heap.mmapped);
  std::ifstream statm("/proc/self/statm");
  int64_t size_pages = 0, resident_pages = 0;
  if (statm >> size_pages >> resident_pages) {
    resident_bytes_->Set({}, static_cast<double>(resident_pages) * static_cast<double>(sysconf(_SC_PAGESIZE)));
  }
}

}  // namespace binpick::server
