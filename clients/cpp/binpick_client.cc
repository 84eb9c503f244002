#include "clients/cpp/binpick_client.h"

namespace binpick::client {

Client::Client(const ClientOptions& options) : options_(options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_message_mib << 20);
  args.SetMaxSendMessageSize(options.max_message_mib << 20);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (options.tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options.ca_cert_pem;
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
