#pragma once
// RpcRunner: the frame around every binpick RPC: authenticate, run the handler, map its status (one place),
// and log one structured line (method, request id, principal, status, latency); an exception in the handler
// becomes INTERNAL (exception_boundary.h). Calls that name a limit key (PlanPicks: its cell) hold a slot of
// CallLimits (server/call_limits.h) while they run. After StartDrain (SIGTERM) a new call is refused UNAVAILABLE
// before it does anything (a client's retry policy sends it to another replica) and in_flight() counts the calls
// still running. With ServerMetrics, every call is counted by method and code, timed by method and cell, and
// held in the in-flight gauge while it runs. Thread-safe.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <grpcpp/server_context.h>
#include <spdlog/spdlog.h>

#include "engine/common/stop_check.h"
#include "server/auth.h"
#include "server/call_limits.h"
#include "server/exception_boundary.h"
#include "server/server_metrics.h"
#include "server/status_map.h"

namespace binpick::server {

class RpcRunner {
 public:
  // `limits` null: no per-cell limit and no server-side deadline; `metrics` null: none kept. All borrowed for the
  // runner's lifetime.
  explicit RpcRunner(const Authenticator* auth, CallLimits* limits = nullptr, ServerMetrics* metrics = nullptr)
      : auth_(auth), limits_(limits), metrics_(metrics) {}

  // Runs `handler(principal)` and returns its status as a grpc::Status.
  grpc::Status Run(grpc::ServerContext* context, const char* method,
                   const std::function<absl::Status(const Principal&)>& handler) const {
    return RunLimited(context, method, std::nullopt, handler);
  }

  // As Run, holding a PlanPicks slot of `limit_cell` (or of the caller, when empty) while the handler runs; a call
  // over the cell's limit is RESOURCE_EXHAUSTED without running the handler.
  grpc::Status RunLimited(grpc::ServerContext* context, const char* method,
                          const std::optional<std::string>& limit_cell,
                          const std::function<absl::Status(const Principal&)>& handler) const {
    const auto start = std::chrono::steady_clock::now();
    const uint64_t request_id = next_request_id_.fetch_add(1, std::memory_order_relaxed);
    const InFlight counted(&in_flight_);
    if (draining_.load()) return ToGrpcStatus(absl::UnavailableError(kDrainingMessage));
    if (metrics_ != nullptr) metrics_->AddInFlight(method, 1);
    absl::StatusOr<Principal> who = auth_->Authenticate(*context);
    absl::Status status = who.ok() ? RunInSlot(method, request_id, *who, limit_cell, handler) : who.status();
    if (status.ok() && context->IsCancelled()) status = absl::CancelledError("the client cancelled the call");
    grpc::Status out = ToGrpcStatus(status);  // not const: returned by move
    const double latency_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (metrics_ != nullptr) {
      metrics_->AddInFlight(method, -1);
      const std::string cell = limit_cell.has_value() && !limit_cell->empty()    ? *limit_cell
                               : who.ok() && who->kind == Principal::Kind::kCell ? who->cell
                                                                                 : std::string();
      metrics_->ObserveRpc(method, status, cell, latency_ms / 1000.0);
    }
    const auto level = out.ok() ? spdlog::level::info : spdlog::level::warn;
    spdlog::log(level, "rpc method={} request_id={} principal={} peer={} status={} latency_ms={:.3f}{}{}{}", method,
                request_id, who.ok() ? who->ToString() : "-", context->peer(), absl::StatusCodeToString(status.code()),
                latency_ms, RetryText(*context), out.ok() ? "" : " message=", out.ok() ? "" : out.error_message());
    return out;
  }

  // From now on new calls are refused (UNAVAILABLE, nothing done); calls already running go on.
  void StartDrain() { draining_.store(true); }
  // Calls running now (after StartDrain: those that came before it).
  int in_flight() const { return in_flight_.load(); }

  // The deadline the handler works to: the client's, capped by the server's maximum (CallLimitsOptions).
  std::chrono::system_clock::time_point Deadline(const grpc::ServerContext& context) const {
    if (limits_ == nullptr) return context.deadline();
    return limits_->Deadline(context.deadline(), std::chrono::system_clock::now());
  }

  // For long handlers (mesh imports, model builds): DEADLINE_EXCEEDED once Deadline(context) has passed, CANCELLED
  // once the client cancelled, else OK. The deadline is asked first: gRPC also marks a call whose deadline passed
  // as cancelled, and a cache tells the two apart (DerivedCache). Borrows `context` (alive while its handler runs).
  StopCheck StopFor(const grpc::ServerContext& context) const {
    const std::chrono::system_clock::time_point deadline = Deadline(context);
    return [&context, deadline]() -> absl::Status {
      if (std::chrono::system_clock::now() > deadline) {
        return absl::DeadlineExceededError("the call's deadline passed before it was done; nothing was stored");
      }
      if (context.IsCancelled()) return absl::CancelledError("the client cancelled the call; nothing was stored");
      return absl::OkStatus();
    };
  }

  // The metrics the runner feeds (null: none), for handlers that count more (PickService).
  ServerMetrics* metrics() const { return metrics_; }

 private:
  static constexpr char kDrainingMessage[] =
      "binpickd is shutting down (draining): nothing was done; retry the call on another replica";

  // Counts a call while it is in RunLimited. The count goes up before the draining check, so a drain that has
  // seen in_flight() == 0 after StartDrain has no call left that could still start work.
  class InFlight {
   public:
    explicit InFlight(std::atomic<int>* count) : count_(count) { count_->fetch_add(1); }
    ~InFlight() { count_->fetch_sub(1); }
    InFlight(const InFlight&) = delete;
    InFlight& operator=(const InFlight&) = delete;

   private:
    std::atomic<int>* count_;
  };

  // " retry_attempt=N" when the client's retry policy sent this call again (gRPC's grpc-previous-rpc-attempts
  // header: N earlier attempts, on this replica or another), else "".
  static std::string RetryText(const grpc::ServerContext& context) {
    const auto& metadata = context.client_metadata();
    const auto found = metadata.find("grpc-previous-rpc-attempts");
    if (found == metadata.end()) return "";
    return " retry_attempt=" + std::string(found->second.data(), found->second.size());
  }

  absl::Status RunInSlot(const char* method, uint64_t request_id, const Principal& who,
                         const std::optional<std::string>& limit_cell,
                         const std::function<absl::Status(const Principal&)>& handler) const {
    std::optional<CallLimits::Slot> slot;
    if (limit_cell.has_value() && limits_ != nullptr) {
      absl::StatusOr<CallLimits::Slot> acquired =
          limits_->AcquirePlanPicks(limit_cell->empty() ? who.ToString() : *limit_cell);
      if (!acquired.ok()) return acquired.status();
      slot.emplace(*std::move(acquired));
    }
    return CallCatchingExceptions(method, request_id, [&] { return handler(who); });
  }

  const Authenticator* auth_;
  CallLimits* limits_;
  ServerMetrics* metrics_;
  mutable std::atomic<uint64_t> next_request_id_{1};  // ids of the log lines, unique in this process
  mutable std::atomic<int> in_flight_{0};
  std::atomic<bool> draining_{false};
};

}  // namespace binpick::server
