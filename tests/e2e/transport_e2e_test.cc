// Transport hardening on a real binpickd: tokens checked before a request's body is read (server/auth_gate.h),
// mutual TLS with certificates made at test time by the openssl CLI, the listen-address policy, and the per-call
// limits (per-cell PlanPicks, server-side maximum deadline).

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "binpick/v1/parts.grpc.pb.h"
#include "binpick/v1/picks.grpc.pb.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/process_memory.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

std::shared_ptr<grpc::Channel> BigMessageChannel(const std::string& address,
                                                 std::shared_ptr<grpc::ChannelCredentials> credentials =
                                                     grpc::InsecureChannelCredentials(),
                                                 const std::string& target_name = "") {
  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(256 << 20);
  args.SetMaxReceiveMessageSize(256 << 20);
  if (!target_name.empty()) args.SetSslTargetNameOverride(target_name);
  return grpc::CreateCustomChannel(address, std::move(credentials), args);
}

// A PlanPicks whose camera image is `mib` MiB of zeros, for a cell that does not exist.
v1::PlanPicksRequest BigPlanPicks(int mib) {
  v1::PlanPicksRequest request;
  request.set_cell("cells/nope");
  request.mutable_image()->mutable_data()->assign(static_cast<size_t>(mib) << 20, '\0');
  return request;
}

grpc::Status CallPlanPicks(v1::PickService::Stub* stub, const v1::PlanPicksRequest& request, const std::string& token,
                           double* seconds) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
  v1::PlanPicksResponse response;
  const auto start = std::chrono::steady_clock::now();
  grpc::Status status = stub->PlanPicks(&context, request, &response);
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return status;
}

TEST(AuthBeforeBodyE2E, UnauthenticatedBigMessageIsRefusedBeforeTheServerReadsIt) {
  TempDir dir;
  BinpickdProcess server(dir.file("b.db"), {"--log-level", "info"});
  ASSERT_TRUE(server.ok()) << server.log();
  auto stub = v1::PickService::NewStub(BigMessageChannel(server.address()));
  const v1::PlanPicksRequest request = BigPlanPicks(128);
  double seconds = 0, refused_seconds = 0;
  const int64_t before_kib = ProcessStatusKib(server.pid(), "VmHWM:");
  for (const std::string token : {"", "bpc_not-a-token"}) {
    const grpc::Status refused = CallPlanPicks(stub.get(), request, token, &refused_seconds);
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::UNAUTHENTICATED) << refused.error_message();
  }
  const int64_t unauthenticated_kib = ProcessStatusKib(server.pid(), "VmHWM:");
  // The same 128 MiB with the admin token is read and parsed (then NOT_FOUND): the instrument sees a body read.
  const grpc::Status read = CallPlanPicks(stub.get(), request, kAdminToken, &seconds);
  EXPECT_EQ(read.error_code(), grpc::StatusCode::NOT_FOUND) << read.error_message();
  const int64_t authenticated_kib = ProcessStatusKib(server.pid(), "VmHWM:");
  std::printf("server peak RSS: start %lld KiB, after 2 unauthenticated 128 MiB calls +%lld KiB (last answered in "
              "%.3f s), after 1 authenticated +%lld KiB (%.3f s)\n", static_cast<long long>(before_kib),
              static_cast<long long>(unauthenticated_kib - before_kib), refused_seconds,
              static_cast<long long>(authenticated_kib - unauthenticated_kib), seconds);
  EXPECT_LT(unauthenticated_kib - before_kib, 32 << 10) << "the refused body was read into the server";
  EXPECT_GT(authenticated_kib - unauthenticated_kib, 100 << 10) << "the instrument does not see a body read";
  const std::string log = server.log();
  EXPECT_NE(log.find("rpc refused before its body was read: path=/binpick.v1.PickService/PlanPicks"),
            std::string::npos) << log;
  // The handler never ran for the refused calls: its only rpc line is the admin's.
  EXPECT_EQ(log.find("method=PlanPicks request_id=1 principal=admin"), log.find("method=PlanPicks")) << log;
}

// Health and reflection without a token behind the gate: ServerLifecycleE2E.ReflectionListsTheServices...

// --- mutual TLS, certificates made by the openssl CLI ------------------------------------------------------------

int Run(const std::string& command) { return std::system((command + " >/dev/null 2>&1").c_str()); }

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// In `dir`: ca.pem/key, server.pem/key (localhost, 127.0.0.1) and client.pem/key signed by the CA; rogue.pem/key
// signed by another CA (rogue-ca).
bool MakeCertificates(const std::string& dir) {
  const std::string d = dir + "/";
  auto ca = [&](const std::string& name) {
    return Run("openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=" + name + " -keyout " + d + name +
               ".key -out " + d + name + ".pem");
  };
  auto signed_by = [&](const std::string& name, const std::string& issuer, const std::string& ext) {
    std::ofstream(d + name + ".ext") << ext << "\n";
    return Run("openssl req -newkey rsa:2048 -nodes -subj /CN=" + name + " -keyout " + d + name + ".key -out " + d +
               name + ".csr") == 0 &&
           Run("openssl x509 -req -days 2 -in " + d + name + ".csr -CA " + d + issuer + ".pem -CAkey " + d + issuer +
               ".key -CAcreateserial -extfile " + d + name + ".ext -out " + d + name + ".pem") == 0;
  };
  return ca("ca") == 0 && ca("rogue-ca") == 0 &&
         signed_by("server", "ca", "subjectAltName=DNS:localhost,IP:127.0.0.1") &&
         signed_by("client", "ca", "extendedKeyUsage=clientAuth") &&
         signed_by("rogue", "rogue-ca", "extendedKeyUsage=clientAuth");
}

// ListParts over TLS trusting ca.pem, presenting `client` (none when empty).
grpc::Status ListPartsOverTls(const BinpickdProcess& server, const std::string& dir, const std::string& client,
                              const std::string& token = kAdminToken) {
  grpc::SslCredentialsOptions tls;
  tls.pem_root_certs = ReadAll(dir + "/ca.pem");
  if (!client.empty()) {
    tls.pem_private_key = ReadAll(dir + "/" + client + ".key");
    tls.pem_cert_chain = ReadAll(dir + "/" + client + ".pem");
  }
  auto stub = v1::PartService::NewStub(BigMessageChannel(server.address(), grpc::SslCredentials(tls), "localhost"));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
  v1::ListPartsRequest request;
  v1::ListPartsResponse response;
  return stub->ListParts(&context, request, &response);
}

TEST(TransportE2E, MutualTlsRequiresAClientCertificateSignedByTheClientCa) {
  TempDir dir;
  ASSERT_TRUE(MakeCertificates(dir.path())) << "openssl CLI failed (docker/install-deps.sh installs openssl)";
  BinpickdProcess server(dir.file("b.db"), {"--tls-cert", dir.file("server.pem"), "--tls-key", dir.file("server.key"),
                                            "--tls-client-ca", dir.file("ca.pem")});
  ASSERT_TRUE(server.ok()) << server.log();
  EXPECT_TRUE(ListPartsOverTls(server, dir.path(), "client").ok());
  EXPECT_EQ(ListPartsOverTls(server, dir.path(), "client", "").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(ListPartsOverTls(server, dir.path(), "").error_code(), grpc::StatusCode::UNAVAILABLE)
      << "a client without a certificate got through";
  EXPECT_EQ(ListPartsOverTls(server, dir.path(), "rogue").error_code(), grpc::StatusCode::UNAVAILABLE)
      << "a certificate of another CA got through";
  auto plaintext = v1::PartService::NewStub(BigMessageChannel(server.address()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  v1::ListPartsResponse response;
  EXPECT_EQ(plaintext->ListParts(&context, v1::ListPartsRequest(), &response).error_code(),
            grpc::StatusCode::UNAVAILABLE);
}

TEST(TransportE2E, TlsWithoutClientCaAcceptsClientsWithoutCertificates) {
  TempDir dir;
  ASSERT_TRUE(MakeCertificates(dir.path()));
  BinpickdProcess server(dir.file("b.db"), {"--tls-cert", dir.file("server.pem"), "--tls-key", dir.file("server.key")});
  ASSERT_TRUE(server.ok()) << server.log();
  EXPECT_TRUE(ListPartsOverTls(server, dir.path(), "").ok());
  EXPECT_EQ(ListPartsOverTls(server, dir.path(), "", "").error_code(), grpc::StatusCode::UNAUTHENTICATED);
}

TEST(TransportE2E, ClientCaWithoutTlsCertificateIsAStartupError) {
  TempDir dir;
  ASSERT_TRUE(MakeCertificates(dir.path()));
  BinpickdProcess server(dir.file("b.db"), {"--tls-client-ca", dir.file("ca.pem")});
  EXPECT_FALSE(server.ok());
  EXPECT_EQ(server.exit_code(), 2);
  EXPECT_NE(server.log().find("--tls-client-ca needs --tls-cert"), std::string::npos) << server.log();
}

TEST(TransportE2E, InsecureNoAuthIsRefusedBeyondLoopback) {
  TempDir dir;
  BinpickdProcess server(dir.file("b.db"), {"--insecure-no-auth", "--listen", "0.0.0.0:0"});
  EXPECT_FALSE(server.ok());
  EXPECT_EQ(server.exit_code(), 2);
  EXPECT_NE(server.log().find("--insecure-no-auth makes every caller admin and is refused on 0.0.0.0:0"),
            std::string::npos) << server.log();
  BinpickdProcess local(dir.file("l.db"), {"--insecure-no-auth", "--listen", "127.0.0.1:0"});
  EXPECT_TRUE(local.ok()) << local.log();
}

TEST(TransportE2E, PlaintextBeyondLoopbackWarnsLoudly) {
  TempDir dir;
  BinpickdProcess server(dir.file("b.db"), {"--listen", "0.0.0.0:0"});
  ASSERT_TRUE(server.ok()) << server.log();
  EXPECT_NE(server.log().find("PLAINTEXT beyond loopback on 0.0.0.0:0"), std::string::npos) << server.log();
  BinpickdProcess local(dir.file("l.db"));
  ASSERT_TRUE(local.ok());
  EXPECT_EQ(local.log().find("PLAINTEXT"), std::string::npos) << local.log();
}

}  // namespace
}  // namespace binpick::testing
