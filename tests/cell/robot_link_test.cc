// Robot links that survive the floor, against fake robots and raw peers on loopback: the UR confirmation is taken
// only from the robot's own address with this run's nonce, an idle callback connection does not delay the real
// one, a corrupt package in the UR stream does not hide the runtime exception behind it, lines are bounded, and a
// peer that stops reading cannot block a send forever.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <future>
#include <regex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "clients/cell/tcp_connection.h"
#include "clients/cell/tcp_line_driver.h"
#include "clients/cell/ur_script_driver.h"
#include "tests/cell/fake_robots.h"

namespace binpick::cell {
namespace {

using testing::DownPose;
using testing::FakeUrController;

UrScriptDriverOptions UrOptions(int port) {
  UrScriptDriverOptions o;
  o.port = port;
  o.callback_host = "127.0.0.1";
  o.command_timeout = std::chrono::milliseconds(1500);
  return o;
}

// Sends `line` to 127.0.0.1:port from the local address `from` (any of 127.0.0.0/8 is this host).
void SendFrom(const std::string& from, int port, const std::string& line) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  inet_pton(AF_INET, from.c_str(), &local.sin_addr);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof(local)), 0);
  sockaddr_in remote{};
  remote.sin_family = AF_INET;
  remote.sin_port = htons(static_cast<uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &remote.sin_addr);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&remote), sizeof(remote)), 0);
  ASSERT_EQ(::send(fd, line.data(), line.size(), MSG_NOSIGNAL), static_cast<ssize_t>(line.size()));
  ::close(fd);
}

// A free loopback port (listened on, then released).
int FreePort() {
  auto l = TcpListener::Listen("127.0.0.1", 0);
  return (*l)->port();
}

TEST(UrConfirmation, BindsTheCallbackToTheRobotFacingAddressNotEveryInterface) {
  EXPECT_TRUE(UrScriptDriverOptions().callback_bind.empty());  // = callback_host, not 0.0.0.0
  FakeUrController robot;
  UrScriptDriverOptions o = UrOptions(robot.port());
  o.callback_port = FreePort();
  UrScriptDriver driver(o);
  ASSERT_TRUE(driver.Connect().ok());
  // The listener is on 127.0.0.1 only: 127.0.0.2 is another local address and gets no connection.
  EXPECT_FALSE(TcpConnection::Connect("127.0.0.2", o.callback_port, std::chrono::milliseconds(500)).ok());
  EXPECT_TRUE(driver.MoveL(DownPose(0.4, 0, 0.2, 0), {}).ok());
}

// The robot never confirms; forged lines arrive instead: the old unsigned form, a wrong nonce, and the right line
// from another peer. None confirms the move.
TEST(UrConfirmation, ForgedConfirmationsFromAnotherPeerOrWithAWrongNonceAreIgnored) {
  FakeUrController robot(FakeUrController::Behaviour::kSilentFrom, 1);
  UrScriptDriver driver(UrOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  std::future<absl::Status> move =
      std::async(std::launch::async, [&] { return driver.MoveL(DownPose(0.4, 0, 0.2, 0), {}); });
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (robot.programs().empty() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(robot.programs().size(), 1u);
  std::smatch m;
  const std::string program = robot.programs()[0];
  ASSERT_TRUE(std::regex_search(program, m, std::regex("socket_open\\(\"127.0.0.1\", (\\d+).*\\n.*"
                                                       "socket_send_line\\(\"(binpick_done ([0-9a-f]{16}) 1)\"")))
      << program;
  const int port = std::stoi(m[1].str());
  const std::string real_line = m[2].str();
  SendFrom("127.0.0.1", port, "binpick_done 1\n");
  SendFrom("127.0.0.1", port, "binpick_done 0123456789abcdef 1\n");
  SendFrom("127.0.0.2", port, real_line + "\n");
  const absl::Status s = move.get();
  EXPECT_TRUE(absl::IsDeadlineExceeded(s)) << s;
  EXPECT_EQ(driver.Status().foreign_callbacks_refused, 1);
}

TEST(UrConfirmation, EachRunHasItsOwnNonce) {
  FakeUrController a, b;
  UrScriptDriver first(UrOptions(a.port())), second(UrOptions(b.port()));
  ASSERT_TRUE(first.Connect().ok() && second.Connect().ok());
  ASSERT_TRUE(first.Wait(std::chrono::milliseconds(1)).ok());
  ASSERT_TRUE(second.Wait(std::chrono::milliseconds(1)).ok());
  const std::regex nonce("binpick_done ([0-9a-f]{16}) 1");
  std::smatch ma, mb;
  const std::string pa = a.programs()[0], pb = b.programs()[0];
  ASSERT_TRUE(std::regex_search(pa, ma, nonce)) << pa;
  ASSERT_TRUE(std::regex_search(pb, mb, nonce)) << pb;
  EXPECT_NE(ma[1].str(), mb[1].str());
}

TEST(UrConfirmation, AnIdleCallbackConnectionDoesNotDelayTheRealConfirmation) {
  FakeUrController robot;
  UrScriptDriverOptions o = UrOptions(robot.port());
  o.callback_port = FreePort();
  UrScriptDriver driver(o);
  ASSERT_TRUE(driver.Connect().ok());
  absl::StatusOr<TcpConnection> idle = TcpConnection::Connect("127.0.0.1", o.callback_port, std::chrono::seconds(1));
  ASSERT_TRUE(idle.ok()) << idle.status();
  const auto t0 = std::chrono::steady_clock::now();
  const absl::Status s = driver.MoveL(DownPose(0.4, 0, 0.2, 0), {});
  EXPECT_TRUE(s.ok()) << s;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(1000));
}

TEST(UrStream, ResynchronisesAfterACorruptPackageAndStillSeesTheRuntimeException) {
  FakeUrController robot(FakeUrController::Behaviour::kGarbageThenRuntimeErrorAt, 2);
  UrScriptDriver driver(UrOptions(robot.port()));
  ASSERT_TRUE(driver.Connect().ok());
  ASSERT_TRUE(driver.MoveJ(DownPose(0.4, 0, 0.2, 0), {}).ok());
  const absl::Status s = driver.MoveL(DownPose(0.4, 0, 0.1, 0), {});
  EXPECT_TRUE(absl::IsAborted(s)) << s;
  EXPECT_NE(s.message().find("Inverse kinematics failed"), std::string::npos) << s;
  EXPECT_EQ(driver.Status().stream_bytes_skipped, 11);
}

// A raw peer on loopback: the test's end of one accepted connection.
struct Peer {
  std::unique_ptr<TcpListener> listener = std::move(*TcpListener::Listen("127.0.0.1", 0));
};

TEST(TcpConnection, ALineOf10MegabytesWithoutNewlineIsRefusedWithBoundedMemory) {
  Peer peer;
  absl::StatusOr<TcpConnection> client = TcpConnection::Connect("127.0.0.1", peer.listener->port(), std::chrono::seconds(1));
  ASSERT_TRUE(client.ok());
  absl::StatusOr<TcpConnection> server = peer.listener->Accept(std::chrono::steady_clock::now() + std::chrono::seconds(1));
  ASSERT_TRUE(server.ok());
  std::thread flood([&] { (void)server->SendAll(std::string(10 << 20, 'x')); });
  absl::StatusOr<std::string> line = client->ReadLine(std::chrono::steady_clock::now() + std::chrono::seconds(10));
  EXPECT_TRUE(absl::IsResourceExhausted(line.status())) << line.status();
  EXPECT_LE(client->buffered_bytes(), TcpConnection::kMaxLineBytes + 4096);
  client->Close();  // the flooding peer's send fails now
  flood.join();
}

TEST(TcpLineDriver, ARobotThatSendsAnEndlessLineIsAnErrorNotAWaitOrAGrowingBuffer) {
  Peer peer;
  TcpLineDriverOptions o;
  o.port = peer.listener->port();
  o.ack_timeout = std::chrono::milliseconds(5000);
  TcpLineDriver driver(o);
  ASSERT_TRUE(driver.Connect().ok());
  absl::StatusOr<TcpConnection> robot = peer.listener->Accept(std::chrono::steady_clock::now() + std::chrono::seconds(1));
  ASSERT_TRUE(robot.ok());
  std::thread answer([&] {
    if (robot->ReadLine(std::chrono::steady_clock::now() + std::chrono::seconds(2)).ok()) {
      (void)robot->SendAll(std::string(1 << 20, 'O'));
    }
  });
  const auto t0 = std::chrono::steady_clock::now();
  const absl::Status s = driver.Gripper(GripperCommand::kClose);
  EXPECT_TRUE(absl::IsAborted(s)) << s;
  EXPECT_NE(s.message().find("without a newline"), std::string::npos) << s;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(3000));
  answer.join();
}

TEST(TcpConnection, APeerThatStopsReadingCannotBlockASendForever) {
  Peer peer;
  absl::StatusOr<TcpConnection> client = TcpConnection::Connect("127.0.0.1", peer.listener->port(), std::chrono::seconds(1));
  ASSERT_TRUE(client.ok());
  absl::StatusOr<TcpConnection> server = peer.listener->Accept(std::chrono::steady_clock::now() + std::chrono::seconds(1));
  ASSERT_TRUE(server.ok());
  client->ConfigureSocket(std::chrono::milliseconds(200));
  std::promise<absl::Status> sent;
  std::thread sender([&] { sent.set_value(client->SendAll(std::string(64 << 20, 'x'))); });
  std::future<absl::Status> result = sent.get_future();
  const bool returned = result.wait_for(std::chrono::seconds(5)) == std::future_status::ready;
  if (!returned) server->Close();  // unblock the send so the test can end
  sender.join();
  ASSERT_TRUE(returned) << "SendAll still blocked after 5 s";
  EXPECT_TRUE(absl::IsDeadlineExceeded(result.get()));
}

}  // namespace
}  // namespace binpick::cell
