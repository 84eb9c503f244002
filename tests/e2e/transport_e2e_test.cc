// Transport hardening on a real binpickd: tokens checked before a request's body is read (server/auth_gate.h),
// mutual TLS with certificates made at test time (tests/e2e/tls_test_certs.h), the listen-address policy, and the
// per-call limits (per-cell PlanPicks, server-side maximum deadline).

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "binpick/v1/parts.grpc.pb.h"
#include "binpick/v1/picks.grpc.pb.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/process_memory.h"
#include "tests/e2e/tls_test_certs.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

std::shared_ptr<grpc::Channel> BigMessageChannel(const std::string& address,
                                                 const std::shared_ptr<grpc::ChannelCredentials>& credentials =
                                                     grpc::InsecureChannelCredentials(),
                                                 const std::string& target_name = "") {
  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(256 << 20);
  args.SetMaxReceiveMessageSize(256 << 20);
  if (!target_name.empty()) args.SetSslTargetNameOverride(target_name);
  return grpc::CreateCustomChannel(address, credentials, args);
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

// --- mutual TLS, certificates made at test time (tests/e2e/tls_test_certs.h) ---------------------------------------

// ListParts over TLS trusting the test CA, presenting the client certificate `cert_pem` / `key_pem` (none when
// empty).
grpc::Status ListPartsOverTls(const BinpickdProcess& server, const TestCertificates& certs, const std::string& cert_pem,
                              const std::string& key_pem, const std::string& token = kAdminToken) {
  grpc::SslCredentialsOptions tls;
  tls.pem_root_certs = certs.ca_pem;
  tls.pem_private_key = key_pem;
  tls.pem_cert_chain = cert_pem;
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
  const TestCertificates certs = MakeTestCertificates(dir.path());
  ASSERT_TRUE(certs.ok) << ReadFileContents(dir.file("openssl.log")).value_or("");
  BinpickdProcess server(dir.file("b.db"), {"--tls-cert", certs.server_cert_path, "--tls-key", certs.server_key_path,
                                            "--tls-client-ca", certs.ca_pem_path});
  ASSERT_TRUE(server.ok()) << server.log();
  EXPECT_TRUE(ListPartsOverTls(server, certs, certs.client_cert_pem, certs.client_key_pem).ok());
  EXPECT_EQ(ListPartsOverTls(server, certs, certs.client_cert_pem, certs.client_key_pem, "").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(ListPartsOverTls(server, certs, "", "").error_code(), grpc::StatusCode::UNAVAILABLE)
      << "a client without a certificate got through";
  EXPECT_EQ(ListPartsOverTls(server, certs, certs.other_client_cert_pem, certs.other_client_key_pem).error_code(),
            grpc::StatusCode::UNAVAILABLE)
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
  const TestCertificates certs = MakeTestCertificates(dir.path());
  ASSERT_TRUE(certs.ok) << ReadFileContents(dir.file("openssl.log")).value_or("");
  BinpickdProcess server(dir.file("b.db"), {"--tls-cert", certs.server_cert_path, "--tls-key", certs.server_key_path});
  ASSERT_TRUE(server.ok()) << server.log();
  EXPECT_TRUE(ListPartsOverTls(server, certs, "", "").ok());
  EXPECT_EQ(ListPartsOverTls(server, certs, "", "", "").error_code(), grpc::StatusCode::UNAUTHENTICATED);
}

TEST(TransportE2E, ClientCaWithoutTlsCertificateIsAStartupError) {
  TempDir dir;
  const TestCertificates certs = MakeTestCertificates(dir.path());
  ASSERT_TRUE(certs.ok) << ReadFileContents(dir.file("openssl.log")).value_or("");
  BinpickdProcess server(dir.file("b.db"), {"--tls-client-ca", certs.ca_pem_path});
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
