#pragma once
// RpcRunner: the frame around every binpick RPC: authenticate, run the handler, map its status (one place),
// and log one structured line (method, request id, principal, status, latency); an exception in the handler
// becomes INTERNAL (exception_boundary.h). Thread-safe.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include <grpcpp/server_context.h>
#include <spdlog/spdlog.h>

#include "server/auth.h"
#include "server/exception_boundary.h"
#include "server/status_map.h"

namespace binpick::server {

class RpcRunner {
 public:
  explicit RpcRunner(const Authenticator* auth) : auth_(auth) {}

  // Runs `handler(principal)` and returns its status as a grpc::Status.
  grpc::Status Run(grpc::ServerContext* context, const char* method,
                   const std::function<absl::Status(const Principal&)>& handler) const {
    const auto start = std::chrono::steady_clock::now();
    const uint64_t request_id = next_request_id_.fetch_add(1, std::memory_order_relaxed);
    absl::StatusOr<Principal> who = auth_->Authenticate(*context);
    absl::Status status =
        who.ok() ? CallCatchingExceptions(method, request_id, [&] { return handler(*who); }) : who.status();
    if (status.ok() && context->IsCancelled()) status = absl::CancelledError("the client cancelled the call");
    const grpc::Status out = ToGrpcStatus(status);
    const double latency_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const auto level = out.ok() ? spdlog::level::info : spdlog::level::warn;
    spdlog::log(level, "rpc method={} request_id={} principal={} peer={} status={} latency_ms={:.3f}{}{}", method,
                request_id, who.ok() ? who->ToString() : "-", context->peer(), absl::StatusCodeToString(status.code()),
                latency_ms, out.ok() ? "" : " message=", out.ok() ? "" : out.error_message());
    return out;
  }

 private:
  const Authenticator* auth_;
  mutable std::atomic<uint64_t> next_request_id_{1};  // ids of the log lines, unique in this process
};

}  // namespace binpick::server
