#pragma once
// Test helper: a throw-away certificate authority and certificates made at test time with the openssl CLI (EC
// P-256, valid 2 days): a server certificate for 127.0.0.1 / localhost and a client certificate (mTLS), both signed
// by the CA, plus a second CA and a client certificate it signed (what a server trusting only the first CA must
// refuse). Files live in the caller's folder. Not thread-safe.

#include <cstdlib>
#include <fstream>
#include <string>

#include "engine/common/file_contents.h"

namespace binpick::testing {

struct TestCertificates {
  bool ok = false;
  std::string ca_pem_path, server_cert_path, server_key_path, client_cert_path, client_key_path, other_ca_pem_path;
  std::string other_client_cert_path, other_client_key_path;  // a client certificate signed by the other CA
  std::string ca_pem, client_cert_pem, client_key_pem, other_ca_pem;  // file contents
  std::string other_client_cert_pem, other_client_key_pem;
};

// Runs openssl in `dir`; ok is false (and the openssl output is in dir/openssl.log) when a step failed.
inline TestCertificates MakeTestCertificates(const std::string& dir) {
  TestCertificates c;
  const std::string log = dir + "/openssl.log";
  const auto run = [&](const std::string& args) {
    return std::system(("cd '" + dir + "' && openssl " + args + " >> '" + log + "' 2>&1").c_str()) == 0;
  };
  const std::string ec = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
  std::ofstream(dir + "/server.ext") << "subjectAltName=IP:127.0.0.1,DNS:localhost\nextendedKeyUsage=serverAuth\n";
  std::ofstream(dir + "/client.ext") << "extendedKeyUsage=clientAuth\n";
  c.ok = run("req -x509 " + ec + " -keyout ca.key -out ca.pem -days 2 -subj /CN=binpick-test-ca") &&
         run("req -x509 " + ec + " -keyout other_ca.key -out other_ca.pem -days 2 -subj /CN=binpick-other-ca") &&
         run("req " + ec + " -keyout server.key -out server.csr -subj /CN=localhost") &&
         run("x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 2 "
             "-extfile server.ext") &&
         run("req " + ec + " -keyout client.key -out client.csr -subj /CN=cells-belt") &&
         run("x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out client.pem -days 2 "
             "-extfile client.ext") &&
         run("req " + ec + " -keyout other_client.key -out other_client.csr -subj /CN=cells-rogue") &&
         run("x509 -req -in other_client.csr -CA other_ca.pem -CAkey other_ca.key -CAcreateserial "
             "-out other_client.pem -days 2 -extfile client.ext");
  c.ca_pem_path = dir + "/ca.pem";
  c.other_ca_pem_path = dir + "/other_ca.pem";
  c.server_cert_path = dir + "/server.pem";
  c.server_key_path = dir + "/server.key";
  c.client_cert_path = dir + "/client.pem";
  c.client_key_path = dir + "/client.key";
  c.other_client_cert_path = dir + "/other_client.pem";
  c.other_client_key_path = dir + "/other_client.key";
  c.ca_pem = ReadFileContents(c.ca_pem_path).value_or("");
  c.other_ca_pem = ReadFileContents(c.other_ca_pem_path).value_or("");
  c.client_cert_pem = ReadFileContents(c.client_cert_path).value_or("");
  c.client_key_pem = ReadFileContents(c.client_key_path).value_or("");
  c.other_client_cert_pem = ReadFileContents(c.other_client_cert_path).value_or("");
  c.other_client_key_pem = ReadFileContents(c.other_client_key_path).value_or("");
  return c;
}

}  // namespace binpick::testing
