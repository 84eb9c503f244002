#pragma once
// AuthGate: authentication before the request's body is read. gRPC runs an auth metadata processor in its
// server-auth filter when the call's initial metadata (headers) has arrived and before the server asks the
// transport for the message, so a call refused here is answered UNAUTHENTICATED with RST_STREAM: its message is
// never assembled, never counted against the message limit and never parsed; the HTTP/2 transport has read at most
// the stream's flow-control window of it. Health and reflection pass without a token (README: Auth).
// The handlers still authorize each call themselves (RpcRunner): the gate refuses early, it grants nothing.
// Thread-safe; borrows the Authenticator for its lifetime.

#include <string_view>

#include <grpc/grpc_security.h>

#include "server/auth.h"

namespace binpick::server {

class AuthGate {
 public:
  explicit AuthGate(const Authenticator* auth) : auth_(auth) {}

  // The processor to install on core server credentials (server/transport_credentials.h); `state` is this gate.
  grpc_auth_metadata_processor Processor() const;

  // What the processor decides for a call to `path` ("/package.Service/Method") with `authorization` (nullopt:
  // none sent): OK, or UNAUTHENTICATED with the message the client gets. Exposed for tests.
  absl::Status Check(std::string_view path, std::optional<std::string_view> authorization) const;

  // True for the methods that need no token (grpc.health.v1 and server reflection).
  static bool IsOpenMethod(std::string_view path);

 private:
  const Authenticator* auth_;
};

}  // namespace binpick::server
