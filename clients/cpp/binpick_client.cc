#include "clients/cpp/binpick_client.h"

#include <arpa/inet.h>

#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"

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

bool HasScheme(const std::string& address) {
  for (const char* scheme : {"dns:", "ipv4:", "ipv6:", "unix:", "unix-abstract:", "vsock:"}) {
    if (address.rfind(scheme, 0) == 0) return true;
  }
  return false;
}

std::vector<std::string> SplitCommas(const std::string& list) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t comma = list.find(',', start);
    parts.push_back(list.substr(start, comma - start));
    if (comma == std::string::npos) return parts;
    start = comma + 1;
  }
}

// "a.b.c.d:port" or "[v6]:port" with a numeric address: 4 or 6; 0 for anything else (a host name).
int IpFamily(const std::string& host_port) {
  const std::string host = TargetHost(host_port);
  unsigned char buf[sizeof(in6_addr)];
  if (inet_pton(AF_INET, host.c_str(), buf) == 1 && host_port.find(':') != std::string::npos) return 4;
  if (inet_pton(AF_INET6, host.c_str(), buf) == 1 && host_port.front() == '[') return 6;
  return 0;
}

// Addresses of the target (one, or each of an ipv4:/ipv6: list), without the scheme.
std::vector<std::string> TargetAddresses(const std::string& target) {
  for (const char* scheme : {"ipv4:", "ipv6:"}) {
    if (target.rfind(scheme, 0) == 0) return SplitCommas(target.substr(std::string(scheme).size()));
  }
  return {target};
}

}  // namespace

absl::StatusOr<std::string> ChannelTarget(const std::string& address) {
  if (HasScheme(address) || address.find(',') == std::string::npos) return address;
  const std::vector<std::string> addresses = SplitCommas(address);
  const int family = IpFamily(addresses.front());
  for (const std::string& a : addresses) {
    if (IpFamily(a) == 0 || IpFamily(a) != family) {
      return absl::InvalidArgumentError(absl::StrCat(
          "server list \"", address, "\": \"", a,
          "\" is not an IP address with a port of the same family as "
          "the first; a list must be numeric (10.0.0.1:50051,10.0.0.2:50051 or [::1]:50051,[::2]:50051), for names "
          "use one dns:///name:port that resolves to every replica"));
    }
  }
  return (family == 4 ? "ipv4:" : "ipv6:") + address;
}

const std::string& ServiceConfigJson() {
  static const std::string* const json = [] {
    std::string names;
    const std::pair<const char*, std::vector<const char*>> reads[] = {
        {"PartService", {"GetPart", "ListParts"}},
        {"GripperService", {"GetGripper", "ListGrippers"}},
        {"CellService", {"GetCell", "ListCells"}},
        {"CalibrationService", {"GetCalibration", "ListCalibrations", "VerifySensorToWorld"}},
        {"PickService", {"PlanPicks", "GetPickStats", "ReportPickOutcome"}}};
    for (const auto& [service, methods] : reads) {
      for (const char* method : methods) {
        names += std::string(names.empty() ? "" : ",") + "{\"service\":\"binpick.v1." + service + "\",\"method\":\"" +
                 method + "\"}";
      }
    }
    return new std::string(
        "{\"loadBalancingConfig\":[{\"round_robin\":{}}],\"healthCheckConfig\":{\"serviceName\":\"\"},"
        "\"methodConfig\":[{\"name\":[" +
        names +
        "],\"retryPolicy\":{\"maxAttempts\":5,"
        "\"initialBackoff\":\"0.1s\",\"maxBackoff\":\"1s\",\"backoffMultiplier\":2,"
        "\"retryableStatusCodes\":[\"UNAVAILABLE\"]}}]}");
  }();
  return *json;
}

grpc::ChannelArguments ChannelArgumentsFor(const ClientOptions& options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_message_mib << 20);
  args.SetMaxSendMessageSize(options.max_message_mib << 20);
  args.SetServiceConfigJSON(ServiceConfigJson());
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 20000);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 10000);
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  args.SetInt(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  // A request is buffered for retries up to this size (default 256 KiB: a depth image would commit at once).
  args.SetInt(GRPC_ARG_PER_RPC_RETRY_BUFFER_SIZE, options.max_message_mib << 20);
  if (options.own_connection) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return args;
}

std::string PlaintextWarning(const ClientOptions& options) {
  if (options.tls || options.address.rfind("unix:", 0) == 0) return "";
  bool all_loopback = true;
  for (const std::string& a : TargetAddresses(ChannelTarget(options.address).value_or(options.address))) {
    all_loopback = all_loopback && IsLoopbackHost(TargetHost(a));
  }
  if (all_loopback) return "";
  return "WARNING: connecting to " + options.address +
         " WITHOUT TLS: the token and every grasp cross the network in clear and anyone on it can read or forge "
         "them; set tls (and ca_cert) to encrypt and authenticate the server";
}

Client::Client(const ClientOptions& options) : options_(options) {
  const grpc::ChannelArguments args = ChannelArgumentsFor(options);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (options.tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options.ca_cert_pem;
    ssl.pem_cert_chain = options.client_cert_pem;
    ssl.pem_private_key = options.client_key_pem;
    credentials = grpc::SslCredentials(ssl);
  }
  channel_ = grpc::CreateCustomChannel(ChannelTarget(options.address).value_or(options.address), credentials, args);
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
