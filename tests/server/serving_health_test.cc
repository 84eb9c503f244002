// ServingHealth over a real gRPC server on loopback, asked through grpc.health.v1 as clients, HAProxy and
// Kubernetes ask: the probe decides (it stands for the store read binpickd gives it: a PostgreSQL that is down or
// unreachable cannot be staged with the SQLite store under a running server), a hanging probe is noticed by the
// watchdog, the drain is for good, and "liveness" never follows the database.

#include "server/serving_health.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <gtest/gtest.h>

#include "binpick/v1/admin.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace binpick::server {
namespace {

using grpc::health::v1::HealthCheckResponse;
using Clock = std::chrono::steady_clock;

class ServingHealthTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::EnableDefaultHealthCheckService(true);
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&unimplemented_);  // a sync service, which polls the server's queue
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    stub_ = grpc::health::v1::Health::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  }
  void TearDown() override { server_->Shutdown(std::chrono::system_clock::now()); }

  HealthCheckResponse::ServingStatus Status(const std::string& service) {
    grpc::ClientContext context;
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    HealthCheckResponse response;
    const grpc::Status s = stub_->Check(&context, request, &response);
    return s.ok() ? response.status() : HealthCheckResponse::UNKNOWN;
  }

  // Seconds until the status of `service` is `want`, or -1 after `timeout_s`.
  double SecondsUntil(HealthCheckResponse::ServingStatus want, double timeout_s, const std::string& service = "") {
    const Clock::time_point start = Clock::now();
    while (std::chrono::duration<double>(Clock::now() - start).count() < timeout_s) {
      if (Status(service) == want) return std::chrono::duration<double>(Clock::now() - start).count();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }

  static ServingHealthOptions Fast() {
    ServingHealthOptions options;
    options.period = std::chrono::milliseconds(50);
    options.stale_after = std::chrono::milliseconds(300);
    return options;
  }

  binpick::v1::AdminService::Service unimplemented_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<grpc::health::v1::Health::Stub> stub_;
};

TEST_F(ServingHealthTest, AFailingProbeTurnsNotServingAndTheNextGoodOneServingWhileLivenessStaysServing) {
  std::atomic<bool> database_up{true};
  ServingHealth health(server_->GetHealthCheckService(), [&] {
    return database_up ? absl::OkStatus() : absl::UnavailableError("connection refused");
  }, Fast());
  EXPECT_GE(SecondsUntil(HealthCheckResponse::SERVING, 2), 0);
  EXPECT_TRUE(health.serving());
  database_up = false;
  const double down_s = SecondsUntil(HealthCheckResponse::NOT_SERVING, 2);
  EXPECT_GE(down_s, 0) << "still SERVING with the database down";
  EXPECT_LT(down_s, 0.5);
  EXPECT_FALSE(health.serving());
  EXPECT_EQ(Status(kLivenessService), HealthCheckResponse::SERVING);
  database_up = true;
  EXPECT_GE(SecondsUntil(HealthCheckResponse::SERVING, 2), 0) << "not SERVING again after the database came back";
}

TEST_F(ServingHealthTest, AProbeThatHangsIsNoticedByTheWatchdogAfterStaleAfter) {
  std::mutex mu;
  std::condition_variable released;
  bool hang = false;
  ServingHealth health(server_->GetHealthCheckService(), [&] {
    std::unique_lock<std::mutex> lock(mu);
    released.wait(lock, [&] { return !hang; });
    return absl::OkStatus();
  }, Fast());
  EXPECT_GE(SecondsUntil(HealthCheckResponse::SERVING, 2), 0);
  {
    std::lock_guard<std::mutex> lock(mu);
    hang = true;
  }
  const double down_s = SecondsUntil(HealthCheckResponse::NOT_SERVING, 3);
  EXPECT_GE(down_s, 0.2) << "NOT_SERVING before stale_after (or never: -1)";
  EXPECT_LT(down_s, 1.0);
  {
    std::lock_guard<std::mutex> lock(mu);
    hang = false;
  }
  released.notify_all();
  EXPECT_GE(SecondsUntil(HealthCheckResponse::SERVING, 2), 0);
}

TEST_F(ServingHealthTest, DrainIsNotServingForGoodWhileTheDatabaseAnswers) {
  ServingHealth health(server_->GetHealthCheckService(), [] { return absl::OkStatus(); }, Fast());
  EXPECT_GE(SecondsUntil(HealthCheckResponse::SERVING, 2), 0);
  health.Drain();
  EXPECT_EQ(Status(""), HealthCheckResponse::NOT_SERVING);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // several good probes
  EXPECT_EQ(Status(""), HealthCheckResponse::NOT_SERVING);
  EXPECT_EQ(Status(kLivenessService), HealthCheckResponse::SERVING);
}

}  // namespace
}  // namespace binpick::server
