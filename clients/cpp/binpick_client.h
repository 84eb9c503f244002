#pragma once
// Client library for binpickd: one channel, stubs for every service, and contexts that carry the bearer token
// and a deadline. Thread-safe (gRPC channels and stubs are); a ClientContext is per call.

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"

#include "binpick/v1/admin.grpc.pb.h"
#include "binpick/v1/calibrations.grpc.pb.h"
#include "binpick/v1/cells.grpc.pb.h"
#include "binpick/v1/grippers.grpc.pb.h"
#include "binpick/v1/parts.grpc.pb.h"
#include "binpick/v1/picks.grpc.pb.h"

namespace binpick::client {

struct ClientOptions {
  // One binpickd ("host:port"), a gRPC target ("dns:///name:port": every address the name resolves to;
  // "ipv4:a:p,b:p", "ipv6:[::1]:p,[::2]:p") or a comma list of IP addresses ("10.0.0.1:50051,10.0.0.2:50051").
  // Calls are spread over every address that is up and whose health says SERVING (round_robin); see
  // ChannelArgumentsFor.
  std::string address = "127.0.0.1:50051";
  std::string token;                 // sent as "authorization: Bearer <token>" when not empty
  bool tls = false;
  std::string ca_cert_pem;           // TLS: trusted roots (empty = system roots)
  // TLS with a client certificate (mTLS, for a server started with --tls-client-ca): PEM chain and private key,
  // both or neither.
  std::string client_cert_pem;
  std::string client_key_pem;
  int max_message_mib = 256;
  std::chrono::milliseconds timeout{30000};  // deadline of every call
  // A TCP connection of its own: gRPC otherwise shares one connection among a process's channels to the same
  // target with the same arguments (its global subchannel pool). For a load generator whose clients stand for
  // separate machines.
  bool own_connection = false;
};

// A loud warning when `options` would send tokens and grasps in clear over a network: no TLS and an address that
// is not loopback (127.0.0.0/8, [::1], localhost, unix:); "" otherwise.
std::string PlaintextWarning(const ClientOptions& options);

// The gRPC target for `address`: a comma list of IPv4 (IPv6) addresses becomes "ipv4:" ("ipv6:") + the list; a
// target with a scheme and a single address pass unchanged. InvalidArgument for a list with a host name in it
// (gRPC cannot resolve a list of names: use one dns:/// name that resolves to every replica).
absl::StatusOr<std::string> ChannelTarget(const std::string& address);

// The service config of every binpick channel: round_robin over the resolved addresses, client-side health
// checking (grpc.health.v1, the empty service name: a replica that reports NOT_SERVING, e.g. draining or without
// its database, gets no calls), and a retry policy (up to 5 attempts, 0.1 s backoff doubling to 1 s, on
// UNAVAILABLE) for the calls that change nothing: Get/List of every resource, GetPickStats,
// VerifySensorToWorld and PlanPicks (it moves no robot and writes nothing), and for ReportPickOutcome, which is
// idempotent by its report_id (the server keeps one row per id; binpick-cell sets one on every report; a report
// without one may be recorded twice when retried). Writes and Solve* (they store a calibration) are never retried
// by the policy (gRPC still retries a call transparently when it provably never reached a server).
const std::string& ServiceConfigJson();

// The channel arguments of every binpick channel (the CLI, binpick-cell, tests): message limits, the service
// config above, keepalive (a ping after 20 s idle, 10 s to answer, also without calls: a replica that died without
// closing its connections is noticed) and a retry buffer large enough for a whole PlanPicks request (a request
// larger than the buffer could not be retried).
grpc::ChannelArguments ChannelArgumentsFor(const ClientOptions& options);

class Client {
 public:
  // An address ChannelTarget refuses goes to gRPC as it is (its calls fail UNAVAILABLE, the name does not resolve);
  // the CLI and binpick-cell check ChannelTarget first and stop with its message.
  explicit Client(const ClientOptions& options);

  // A context for one call: token metadata and deadline set.
  std::unique_ptr<grpc::ClientContext> NewContext() const;

  binpick::v1::PartService::Stub& parts() { return *parts_; }
  binpick::v1::GripperService::Stub& grippers() { return *grippers_; }
  binpick::v1::CellService::Stub& cells() { return *cells_; }
  binpick::v1::CalibrationService::Stub& calibrations() { return *calibrations_; }
  binpick::v1::PickService::Stub& picks() { return *picks_; }
  binpick::v1::AdminService::Stub& admin() { return *admin_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }

 private:
  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<binpick::v1::PartService::Stub> parts_;
  std::unique_ptr<binpick::v1::GripperService::Stub> grippers_;
  std::unique_ptr<binpick::v1::CellService::Stub> cells_;
  std::unique_ptr<binpick::v1::CalibrationService::Stub> calibrations_;
  std::unique_ptr<binpick::v1::PickService::Stub> picks_;
  std::unique_ptr<binpick::v1::AdminService::Stub> admin_;
};

}  // namespace binpick::client
