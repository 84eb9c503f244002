// The clients over TLS: the C++ client and the binpick CLI against the real binpickd serving TLS (--tls-cert,
// --tls-key) on loopback with certificates made at test time, and the client side of mTLS (a client certificate)
// against a gRPC server on loopback that requires one. Plaintext to a non-loopback address is warned about.

#include <sys/wait.h>

#include <cstdlib>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <gtest/gtest.h>

#include "clients/cpp/binpick_client.h"
#include "engine/common/file_contents.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/tls_test_certs.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

client::ClientOptions TlsOptions(const std::string& address, const std::string& ca_pem) {
  client::ClientOptions o;
  o.address = address;
  o.token = kAdminToken;
  o.tls = true;
  o.ca_cert_pem = ca_pem;
  o.timeout = std::chrono::seconds(5);
  return o;
}

grpc::Status ListParts(const client::ClientOptions& options) {
  client::Client c(options);
  v1::ListPartsRequest request;
  v1::ListPartsResponse reply;
  return c.parts().ListParts(c.NewContext().get(), request, &reply);
}

class TlsClientE2E : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(certs_.ok) << ReadFileContents(dir_.file("openssl.log")).value_or(""); }

  TempDir dir_;
  TestCertificates certs_ = MakeTestCertificates(dir_.path());
};

TEST_F(TlsClientE2E, ClientTalksToTheTlsServerWithTheCaItTrustsAndNotInClearOrWithAnotherCa) {
  BinpickdProcess server(dir_.file("db"), {"--tls-cert", certs_.server_cert_path, "--tls-key", certs_.server_key_path});
  ASSERT_TRUE(server.ok()) << server.log();
  const grpc::Status trusted = ListParts(TlsOptions(server.address(), certs_.ca_pem));
  EXPECT_TRUE(trusted.ok()) << trusted.error_message();
  const grpc::Status other_ca = ListParts(TlsOptions(server.address(), certs_.other_ca_pem));
  EXPECT_EQ(other_ca.error_code(), grpc::StatusCode::UNAVAILABLE) << other_ca.error_message();
  client::ClientOptions plain = TlsOptions(server.address(), "");
  plain.tls = false;
  EXPECT_EQ(ListParts(plain).error_code(), grpc::StatusCode::UNAVAILABLE);
}

// The CLI's --tls --ca-cert reach the TLS server; --client-cert without --tls (or without --client-key) is refused
// before any call.
TEST_F(TlsClientE2E, CliConnectsWithTlsFlagsAndRefusesAClientCertificateWithoutTls) {
  BinpickdProcess server(dir_.file("db"), {"--tls-cert", certs_.server_cert_path, "--tls-key", certs_.server_key_path});
  ASSERT_TRUE(server.ok()) << server.log();
  const std::string cli = std::string(BINPICK_CLI_PATH) + " --server " + server.address() + " --token " + kAdminToken;
  const std::string out = dir_.file("cli.out");
  const auto run = [&](const std::string& flags) {
    const int rc = std::system((cli + " " + flags + " parts list > " + out + " 2>&1").c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  EXPECT_EQ(run("--tls --ca-cert " + certs_.ca_pem_path), 0) << ReadFileContents(out).value_or("");
  EXPECT_EQ(run("--tls --ca-cert " + certs_.ca_pem_path + " --client-cert " + certs_.client_cert_path +
                " --client-key " + certs_.client_key_path),
            0)
      << ReadFileContents(out).value_or("");
  EXPECT_NE(run(""), 0);  // plaintext to a TLS server
  const int no_tls = run("--client-cert " + certs_.client_cert_path + " --client-key " + certs_.client_key_path);
  EXPECT_NE(no_tls, 0);
  EXPECT_NE(ReadFileContents(out).value_or("").find("--tls"), std::string::npos) << ReadFileContents(out).value_or("");
  EXPECT_NE(run("--tls --ca-cert " + certs_.ca_pem_path + " --client-cert " + certs_.client_cert_path), 0);
}

// A gRPC server on loopback that requires and verifies a client certificate signed by the test CA (what binpickd
// --tls-client-ca does): the client's certificate gets through, a client without one does not.
TEST_F(TlsClientE2E, ClientPresentsItsCertificateToAServerThatRequiresOne) {
  grpc::SslServerCredentialsOptions ssl(GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  ssl.pem_root_certs = certs_.ca_pem;
  ssl.pem_key_cert_pairs.push_back({ReadFileContents(certs_.server_key_path).value_or(""),
                                    ReadFileContents(certs_.server_cert_path).value_or("")});
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  v1::PartService::Service parts;  // any synchronous service, so the server polls; the health service answers
  builder.RegisterService(&parts);
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::SslServerCredentials(ssl), &port);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  ASSERT_NE(server, nullptr);
  ASSERT_GT(port, 0);
  const auto check = [&](const client::ClientOptions& options) {
    client::Client c(options);
    auto health = grpc::health::v1::Health::NewStub(c.channel());
    grpc::health::v1::HealthCheckRequest request;
    grpc::health::v1::HealthCheckResponse reply;
    return health->Check(c.NewContext().get(), request, &reply);
  };
  client::ClientOptions mtls = TlsOptions("127.0.0.1:" + std::to_string(port), certs_.ca_pem);
  mtls.client_cert_pem = certs_.client_cert_pem;
  mtls.client_key_pem = certs_.client_key_pem;
  const grpc::Status with_cert = check(mtls);
  EXPECT_TRUE(with_cert.ok()) << with_cert.error_message();
  const grpc::Status without_cert = check(TlsOptions("127.0.0.1:" + std::to_string(port), certs_.ca_pem));
  EXPECT_EQ(without_cert.error_code(), grpc::StatusCode::UNAVAILABLE) << without_cert.error_message();
  server->Shutdown();
}

TEST(PlaintextWarning, WarnsForANetworkAddressWithoutTlsOnly) {
  client::ClientOptions o;
  for (const char* address : {"10.0.0.5:50051", "binpick.plant.local:50051", "dns:///vision:50051", "[fd00::2]:1"}) {
    o.address = address;
    EXPECT_NE(client::PlaintextWarning(o).find("WITHOUT TLS"), std::string::npos) << address;
  }
  for (const char* address : {"127.0.0.1:50051", "localhost:50051", "[::1]:50051", "unix:/run/binpick.sock",
                              "127.10.0.1:1"}) {
    o.address = address;
    EXPECT_EQ(client::PlaintextWarning(o), "") << address;
  }
  o.address = "10.0.0.5:50051";
  o.tls = true;
  EXPECT_EQ(client::PlaintextWarning(o), "");
}

}  // namespace
}  // namespace binpick::testing
