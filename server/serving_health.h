#pragma once
// What grpc.health.v1 reports for binpickd: SERVING only while the database answers and the server is not draining.
// A thread runs `probe` (a cheap read of the store) every `period`; the status is NOT_SERVING when the last probe
// failed, when no probe has succeeded within `stale_after` (a probe stuck on an unreachable database), or once
// Drain() was called (SIGTERM). Every change is logged and set on the gRPC health service for the empty service
// name (what clients' healthCheckConfig, HAProxy and Kubernetes' readiness probe ask for). The service
// kLivenessService is SERVING as long as the server serves at all (gRPC's shutdown ends it): a liveness probe that
// must not restart every replica while the database is down. Thread-safe; owns its two threads, joined on
// destruction; `health` must outlive it.

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include <grpcpp/health_check_service_interface.h>

#include "absl/status/status.h"

namespace binpick::server {

inline constexpr char kLivenessService[] = "liveness";

struct ServingHealthOptions {
  std::chrono::milliseconds period{1000};       // between the end of one probe and the start of the next
  std::chrono::milliseconds stale_after{2500};  // no successful probe for this long: NOT_SERVING
};

class ServingHealth {
 public:
  ServingHealth(grpc::HealthCheckServiceInterface* health, std::function<absl::Status()> probe,
                ServingHealthOptions options);
  ~ServingHealth();
  ServingHealth(const ServingHealth&) = delete;
  ServingHealth& operator=(const ServingHealth&) = delete;

  // NOT_SERVING from now on, for good (the server is shutting down).
  void Drain();
  bool serving() const;

 private:
  void ProbeLoop();
  void Watchdog();
  // Sets the health service's status when `serving` differs from what it last set; `why` goes to the log.
  void Publish(bool serving, const std::string& why);

  grpc::HealthCheckServiceInterface* health_;
  const std::function<absl::Status()> probe_;
  const ServingHealthOptions options_;
  mutable std::mutex mu_;
  std::condition_variable wake_;
  bool stopping_ = false, draining_ = false;
  bool published_serving_ = true;  // binpickd starts SERVING (it opened the store before it listens)
  std::chrono::steady_clock::time_point last_ok_;
  std::thread prober_, watchdog_;
};

}  // namespace binpick::server
