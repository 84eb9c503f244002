// The clients over TLS: the C++ client and the binpick CLI against the real binpickd serving TLS (--tls-cert,
// --tls-key) on loopback with certificates made at test time, and mutual TLS against the real binpickd with
// --tls-client-ca (a client certificate of that CA or nothing). Plaintext to a non-loopback address is warned about.

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "clients/cpp/binpick_client.h"
#include "engine/common/file_contents.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"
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

// Mutual TLS end to end: the real binpickd with --tls-client-ca (the test CA). The C++ client and the binpick CLI
// presenting the client certificate that CA signed get through (a part created over mTLS is listed); without a
// client certificate, or with one signed by another CA, the TLS handshake is refused: UNAVAILABLE, before any
// token is looked at.
TEST_F(TlsClientE2E, ClientAndCliNeedACertificateOfTheClientCaWhenBinpickdRequiresOne) {
  BinpickdProcess server(dir_.file("db"), {"--tls-cert", certs_.server_cert_path, "--tls-key", certs_.server_key_path,
                                           "--tls-client-ca", certs_.ca_pem_path});
  ASSERT_TRUE(server.ok()) << server.log();
  client::ClientOptions mtls = TlsOptions(server.address(), certs_.ca_pem);
  mtls.client_cert_pem = certs_.client_cert_pem;
  mtls.client_key_pem = certs_.client_key_pem;
  {
    client::Client c(mtls);
    v1::CreatePartRequest request;
    *request.mutable_part() = DemoPart();
    request.set_part_id("bracket");
    v1::Part part;
    const grpc::Status created = c.parts().CreatePart(c.NewContext().get(), request, &part);
    ASSERT_TRUE(created.ok()) << created.error_message();
  }
  const grpc::Status with_cert = ListParts(mtls);
  EXPECT_TRUE(with_cert.ok()) << with_cert.error_message();
  const grpc::Status without_cert = ListParts(TlsOptions(server.address(), certs_.ca_pem));
  EXPECT_EQ(without_cert.error_code(), grpc::StatusCode::UNAVAILABLE) << without_cert.error_message();
  client::ClientOptions other_ca = mtls;
  other_ca.client_cert_pem = certs_.other_client_cert_pem;
  other_ca.client_key_pem = certs_.other_client_key_pem;
  const grpc::Status other_ca_cert = ListParts(other_ca);
  EXPECT_EQ(other_ca_cert.error_code(), grpc::StatusCode::UNAVAILABLE) << other_ca_cert.error_message();

  const std::string cli = std::string(BINPICK_CLI_PATH) + " --server " + server.address() + " --token " + kAdminToken +
                          " --timeout-s 5 --tls --ca-cert " + certs_.ca_pem_path;
  const std::string out = dir_.file("cli.out");
  const auto run = [&](const std::string& flags) {
    const int rc = std::system((cli + " " + flags + " --json parts list > " + out + " 2>&1").c_str());
    return std::make_pair(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ReadFileContents(out).value_or(""));
  };
  // (a) the client certificate of the client CA: the part is listed.
  const auto [ok_rc, ok_out] = run("--client-cert " + certs_.client_cert_path + " --client-key " +
                                   certs_.client_key_path);
  EXPECT_EQ(ok_rc, 0) << ok_out;
  EXPECT_NE(ok_out.find("\"parts/bracket\""), std::string::npos) << ok_out;
  // (b) no client certificate: the gRPC code as exit code (14), gRPC's message and the CLI's hint on stderr.
  const auto [none_rc, none_out] = run("");
  EXPECT_EQ(none_rc, 14) << none_out;
  EXPECT_NE(none_out.find("binpick: UNAVAILABLE: "), std::string::npos) << none_out;
  EXPECT_NE(none_out.find("binpickd started with --tls-client-ca needs --client-cert and --client-key"),
            std::string::npos) << none_out;
  EXPECT_EQ(none_out.find("parts/bracket"), std::string::npos) << none_out;
  // (c) a client certificate signed by another CA: refused the same way, the hint about the certificate's CA.
  const auto [other_rc, other_out] = run("--client-cert " + certs_.other_client_cert_path + " --client-key " +
                                         certs_.other_client_key_path);
  EXPECT_EQ(other_rc, 14) << other_out;
  EXPECT_NE(other_out.find("binpick: UNAVAILABLE: "), std::string::npos) << other_out;
  EXPECT_NE(other_out.find("--client-cert must be signed by the CA of binpickd's --tls-client-ca"), std::string::npos)
      << other_out;
  EXPECT_EQ(other_out.find("parts/bracket"), std::string::npos) << other_out;
  std::printf("CLI without a client certificate: %sCLI with another CA's certificate: %s", none_out.c_str(),
              other_out.c_str());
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
