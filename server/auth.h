#pragma once
// Bearer-token authentication and the access rules of DESIGN.md: the admin token manages everything; a cell
// token reads parts/grippers and reads/writes only its own cell and calibrations.
// Thread-safe (read-only after construction; the store is thread-safe).

#include <optional>
#include <string>
#include <string_view>

#include <grpcpp/server_context.h>

#include "absl/status/statusor.h"
#include "server/store/store.h"

namespace binpick::server {

// Who is calling.
struct Principal {
  enum class Kind { kAdmin, kCell };
  Kind kind = Kind::kAdmin;
  std::string cell;  // "cells/{cell}" for kCell
  std::string ToString() const { return kind == Kind::kAdmin ? "admin" : cell; }
};

// Hex SHA-256 of bytes.
std::string Sha256Hex(std::string_view bytes);
// A new random token for a cell: "bpc_" + 43 url-safe base64 characters (256 bits).
std::string NewCellToken();

class Authenticator {
 public:
  // `admin_token` empty and `insecure_no_auth` false: only cell tokens are accepted.
  Authenticator(store::Store* store, const std::string& admin_token, bool insecure_no_auth);
  // Reads "authorization: Bearer <token>". UNAUTHENTICATED when missing or unknown.
  absl::StatusOr<Principal> Authenticate(const grpc::ServerContext& context) const;
  // The same check on the value of the "authorization" metadata (nullopt: none sent); used by AuthGate before the
  // request's body is read (server/auth_gate.h).
  absl::StatusOr<Principal> AuthenticateHeader(std::optional<std::string_view> authorization) const;
  // True when every caller is admin (--insecure-no-auth).
  bool accepts_everyone() const { return insecure_no_auth_; }

 private:
  store::Store* store_;
  std::string admin_token_sha256_;
  bool insecure_no_auth_;
};

// PermissionDenied unless admin.
absl::Status RequireAdmin(const Principal& who, std::string_view action);
// PermissionDenied unless admin or the token of `cell` ("cells/{cell}").
absl::Status RequireCell(const Principal& who, const std::string& cell);

}  // namespace binpick::server
