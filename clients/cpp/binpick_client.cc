#include "clients/cpp/binpick_client.h"

namespace binpick::client {
namespace {

// The host part of a gRPC target: "dns:///h:p", "ipv4:h:p", "[::1]:p", "h:p", "h".
std::string TargetHost(std::string target) {
  for (const char* scheme : {"dns:///", "dns:", "ipv4:", "ipv6:"}) {
    if (target.rfind(scheme, 0) == 0) {
      target = target.substr(std::string(scheme).size());
      break;
    }
  }
  if (!target.empty() && target.front() == '[') return target.substr(1, target.find(']') - 1);
  const size_t colon = target.rfind(':');
  if (colon != std::string::npos && target.find(':') == colon) return target.substr(0, colon);
  return target;
}

bool IsLoopbackHost(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

}  // namespace

std::string PlaintextWarning(const ClientOptions& options) {
  if (options.tls || options.address.rfind("unix:", 0) == 0) return "";
  const std::string host = TargetHost(options.address);
  if (IsLoopbackHost(host)) return "";
  return "WARNING: connecting to " + options.address +
         " WITHOUT TLS: the token and every grasp cross the network in clear and anyone on it can read or forge "
         "them; set tls (and ca_cert) to encrypt and authenticate the server";
}

Client::Client(const ClientOptions& options) : options_(options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_message_mib << 20);
  args.SetMaxSendMessageSize(options.max_message_mib << 20);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (options.tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options.ca_cert_pem;
    ssl.pem_cert_chain = options.client_cert_pem;
    ssl.pem_private_key = options.client_key_pem;
    credentials = grpc::SslCredentials(ssl);
  }
  channel_ = grpc::CreateCustomChannel(options.address, credentials, args);
  parts_ = binpick::v1::PartService::NewStub(channel_);
  grippers_ = binpick::v1::GripperService::NewStub(channel_);
  cells_ = binpick::v1::CellService::NewStub(channel_);
  calibrations_ = binpick::v1::CalibrationService::NewStub(channel_);
  picks_ = binpick::v1::PickService::NewStub(channel_);
  admin_ = binpick::v1::AdminService::NewStub(channel_);
}

std::unique_ptr<grpc::ClientContext> Client::NewContext() const {
  auto context = std::make_unique<grpc::ClientContext>();
  if (!options_.token.empty()) context->AddMetadata("authorization", "Bearer " + options_.token);
  context->set_deadline(std::chrono::system_clock::now() + options_.timeout);
  return context;
}

}  // namespace binpick::client
