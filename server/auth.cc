#include "server/auth.h"

#include <openssl/evp.h>
#include <openssl/rand.h>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

namespace binpick::server {

std::string Sha256Hex(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr);
  return absl::BytesToHexString(std::string(reinterpret_cast<const char*>(digest), length));
}

std::string NewCellToken() {
  unsigned char random[32];
  if (RAND_bytes(random, sizeof(random)) != 1) abort();  // no entropy: refusing to make guessable tokens
  std::string encoded = absl::WebSafeBase64Escape(std::string(reinterpret_cast<char*>(random), sizeof(random)));
  return absl::StrCat("bpc_", encoded);
}

Authenticator::Authenticator(store::Store* store, const std::string& admin_token, bool insecure_no_auth)
    : store_(store),
      admin_token_sha256_(admin_token.empty() ? std::string() : Sha256Hex(admin_token)),
      insecure_no_auth_(insecure_no_auth) {}

absl::StatusOr<Principal> Authenticator::Authenticate(const grpc::ServerContext& context) const {
  const auto& metadata = context.client_metadata();
  const auto it = metadata.find("authorization");
  if (it == metadata.end()) return AuthenticateHeader(std::nullopt);
  return AuthenticateHeader(std::string_view(it->second.data(), it->second.size()));
}

absl::StatusOr<Principal> Authenticator::AuthenticateHeader(std::optional<std::string_view> authorization) const {
  if (insecure_no_auth_) return Principal{};
  if (!authorization.has_value()) {
    return absl::UnauthenticatedError(
        "missing token: send metadata 'authorization: Bearer <token>' (binpick --token, or BINPICK_TOKEN)");
  }
  const std::string_view header = *authorization;
  if (header.rfind("Bearer ", 0) != 0 && header.rfind("bearer ", 0) != 0) {
    return absl::UnauthenticatedError("authorization metadata must be 'Bearer <token>'");
  }
  const std::string hash = Sha256Hex(header.substr(7));
  // Comparing hashes, not tokens: the time taken does not reveal a prefix of the admin token.
  if (!admin_token_sha256_.empty() && hash == admin_token_sha256_) return Principal{};
  absl::StatusOr<std::string> cell = store_->CellOfToken(hash);
  if (cell.ok()) return Principal{Principal::Kind::kCell, *cell};
  if (absl::IsNotFound(cell.status())) return absl::UnauthenticatedError("unknown token");
  return cell.status();
}

absl::Status RequireAdmin(const Principal& who, std::string_view action) {
  if (who.kind == Principal::Kind::kAdmin) return absl::OkStatus();
  return absl::PermissionDeniedError(absl::StrCat("the token of ", who.cell, " may not ", std::string(action),
                                                  "; use the admin token"));
}

absl::Status RequireCell(const Principal& who, const std::string& cell) {
  if (who.kind == Principal::Kind::kAdmin || who.cell == cell) return absl::OkStatus();
  return absl::PermissionDeniedError(absl::StrCat("the token of ", who.cell, " may not access ", cell));
}

}  // namespace binpick::server
