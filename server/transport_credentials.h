#pragma once
// Server transport: plaintext, TLS, or mutual TLS (client certificates required and verified against a CA), each
// with the AuthGate (server/auth_gate.h) installed as gRPC's auth metadata processor, so tokens are checked before
// a request's body is read on every transport (grpc::InsecureServerCredentials() cannot carry a processor: its
// SetAuthMetadataProcessor aborts; the core's insecure credentials can, and are used here). Also the listen-address
// policy: --insecure-no-auth only on loopback, a warning for plaintext beyond it.

#include <memory>
#include <string>
#include <vector>

#include <grpcpp/security/server_credentials.h>

#include "absl/status/statusor.h"
#include "server/auth_gate.h"

namespace binpick::server {

// PEM contents (not paths). Empty cert: plaintext. client_ca non-empty: mTLS (needs cert and key).
struct TransportSecurity {
  std::string cert_chain_pem;
  std::string private_key_pem;
  std::string client_ca_pem;
};

// Credentials for ServerBuilder::AddListeningPort. `gate` null: no early check (every caller is admin anyway,
// --insecure-no-auth); else borrowed for the server's lifetime.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const TransportSecurity& security,
                                                                              const AuthGate* gate);

// True when `listen` ("host:port", "[v6]:port", "unix:...") only accepts connections from this machine
// (127.0.0.0/8, ::1, localhost, unix sockets).
bool IsLoopbackListenAddress(const std::string& listen);

// The start-up policy for `listen`: an error (refuse to start) for --insecure-no-auth beyond loopback; else the
// warnings to log (plaintext beyond loopback).
absl::StatusOr<std::vector<std::string>> CheckListenPolicy(const std::string& listen, bool plaintext,
                                                           bool insecure_no_auth);

}  // namespace binpick::server
