#pragma once
// Client library for binpickd: one channel, stubs for every service, and contexts that carry the bearer token
// and a deadline. Thread-safe (gRPC channels and stubs are); a ClientContext is per call.

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "binpick/v1/admin.grpc.pb.h"
#include "binpick/v1/calibrations.grpc.pb.h"
#include "binpick/v1/cells.grpc.pb.h"
#include "binpick/v1/grippers.grpc.pb.h"
#include "binpick/v1/parts.grpc.pb.h"
#include "binpick/v1/picks.grpc.pb.h"

namespace binpick::client {

struct ClientOptions {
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
};

// A loud warning when `options` would send tokens and grasps in clear over a network: no TLS and an address that
// is not loopback (127.0.0.0/8, [::1], localhost, unix:); "" otherwise.
std::string PlaintextWarning(const ClientOptions& options);

class Client {
 public:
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
