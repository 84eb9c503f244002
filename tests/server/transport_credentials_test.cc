#include "server/transport_credentials.h"

#include <gtest/gtest.h>

namespace binpick::server {
namespace {

TEST(TransportCredentials, TellsLoopbackListenAddressesFromTheRest) {
  for (const char* loopback : {"127.0.0.1:50051", "127.3.4.5:0", "localhost:50051", "[::1]:50051",
                               "[::ffff:127.0.0.1]:1", "unix:/tmp/binpick.sock"}) {
    EXPECT_TRUE(IsLoopbackListenAddress(loopback)) << loopback;
  }
  for (const char* remote : {"0.0.0.0:50051", "[::]:50051", "192.168.1.10:50051", "binpick.plant:50051",
                             "128.0.0.1:1", "[2001:db8::1]:50051", ":50051"}) {
    EXPECT_FALSE(IsLoopbackListenAddress(remote)) << remote;
  }
}

TEST(TransportCredentials, InsecureNoAuthOnlyOnLoopbackAndPlaintextBeyondItWarns) {
  EXPECT_TRUE(CheckListenPolicy("127.0.0.1:1", true, true).ok());
  absl::StatusOr<std::vector<std::string>> refused = CheckListenPolicy("0.0.0.0:1", true, true);
  EXPECT_TRUE(absl::IsInvalidArgument(refused.status()));
  EXPECT_TRUE(absl::IsInvalidArgument(CheckListenPolicy("0.0.0.0:1", false, true).status()));
  absl::StatusOr<std::vector<std::string>> plaintext = CheckListenPolicy("0.0.0.0:1", true, false);
  ASSERT_TRUE(plaintext.ok());
  ASSERT_EQ(plaintext->size(), 1u);
  EXPECT_NE((*plaintext)[0].find("PLAINTEXT beyond loopback"), std::string::npos);
  EXPECT_TRUE(CheckListenPolicy("0.0.0.0:1", false, false)->empty());
  EXPECT_TRUE(CheckListenPolicy("127.0.0.1:1", true, false)->empty());
}

TEST(TransportCredentials, ClientCaNeedsACertificateAndKeyAndTheyGoTogether) {
  TransportSecurity only_ca;
  only_ca.client_ca_pem = "x";
  EXPECT_TRUE(absl::IsInvalidArgument(MakeServerCredentials(only_ca, nullptr).status()));
  TransportSecurity only_cert;
  only_cert.cert_chain_pem = "x";
  EXPECT_TRUE(absl::IsInvalidArgument(MakeServerCredentials(only_cert, nullptr).status()));
  EXPECT_TRUE(MakeServerCredentials(TransportSecurity{}, nullptr).ok());
}

}  // namespace
}  // namespace binpick::server
