#include "server/transport_credentials.h"

#include <arpa/inet.h>

#include <grpc/grpc.h>
#include <grpc/grpc_security.h>
#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"

namespace binpick::server {
namespace {

// grpc::ServerCredentials over core credentials we built (and configured) ourselves. Owns one reference.
class CoreServerCredentials final : public grpc::ServerCredentials {
 public:
  explicit CoreServerCredentials(grpc_server_credentials* creds) : creds_(creds) {}
  ~CoreServerCredentials() override { grpc_server_credentials_release(creds_); }
  CoreServerCredentials(const CoreServerCredentials&) = delete;
  CoreServerCredentials& operator=(const CoreServerCredentials&) = delete;

  // The processor is installed on the core credentials at creation (MakeServerCredentials); a second one through
  // the C++ interface is not supported and is ignored with an error line.
  void SetAuthMetadataProcessor(const std::shared_ptr<grpc::AuthMetadataProcessor>& /*processor*/) override {
    spdlog::error("CoreServerCredentials: SetAuthMetadataProcessor is not supported (ignored)");
  }

 private:
  int AddPortToServer(const std::string& addr, grpc_server* server) override {
    return grpc_server_add_http2_port(server, addr.c_str(), creds_);
  }

  grpc_server_credentials* creds_;
};

grpc_server_credentials* NewCoreCredentials(const TransportSecurity& security) {
  if (security.cert_chain_pem.empty()) return grpc_insecure_server_credentials_create();
  grpc_ssl_pem_key_cert_pair pair = {security.private_key_pem.c_str(), security.cert_chain_pem.c_str()};
  const bool mutual = !security.client_ca_pem.empty();
  return grpc_ssl_server_credentials_create_ex(
      mutual ? security.client_ca_pem.c_str() : nullptr, &pair, 1,
      mutual ? GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY : GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE,
      nullptr);
}

// The host part of "host:port" / "[v6]:port" (the whole string when there is no port).
std::string ListenHost(const std::string& listen) {
  if (!listen.empty() && listen.front() == '[') {
    const size_t close = listen.find(']');
    return close == std::string::npos ? listen : listen.substr(1, close - 1);
  }
  const size_t colon = listen.rfind(':');
  return colon == std::string::npos ? listen : listen.substr(0, colon);
}

}  // namespace

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const TransportSecurity& security,
                                                                              const AuthGate* gate) {
  if (security.cert_chain_pem.empty() != security.private_key_pem.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key go together");
  }
  if (!security.client_ca_pem.empty() && security.cert_chain_pem.empty()) {
    return absl::InvalidArgumentError("--tls-client-ca needs --tls-cert and --tls-key (mutual TLS is TLS first)");
  }
  grpc_server_credentials* creds = NewCoreCredentials(security);
  if (creds == nullptr) return absl::InvalidArgumentError("gRPC refused the TLS certificate, key or client CA");
  if (gate != nullptr) grpc_server_credentials_set_auth_metadata_processor(creds, gate->Processor());
  return std::make_shared<CoreServerCredentials>(creds);
}

bool IsLoopbackListenAddress(const std::string& listen) {
  if (listen.rfind("unix:", 0) == 0 || listen.rfind("unix-abstract:", 0) == 0) return true;
  const std::string host = ListenHost(listen);
  if (host == "localhost") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  return false;  // a host name may resolve to anything; "0.0.0.0" and "[::]" are every interface
}

absl::StatusOr<std::vector<std::string>> CheckListenPolicy(const std::string& listen, bool plaintext,
                                                           bool insecure_no_auth) {
  if (IsLoopbackListenAddress(listen)) return std::vector<std::string>{};
  if (insecure_no_auth) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--insecure-no-auth makes every caller admin and is refused on ", listen,
        ", which is not a loopback address: listen on 127.0.0.1:PORT for local debugging, or drop the flag and "
        "use tokens"));
  }
  std::vector<std::string> warnings;
  if (plaintext) {
    warnings.push_back(absl::StrCat(
        "PLAINTEXT beyond loopback on ", listen,
        ": tokens, meshes and calibrations cross the network unencrypted and anyone on the path can read or replay "
        "them; serve TLS (--tls-cert/--tls-key, and --tls-client-ca for client certificates)"));
  }
  return warnings;
}

}  // namespace binpick::server
