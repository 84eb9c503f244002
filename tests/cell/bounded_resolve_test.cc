// Bounded name resolution of the robot links: a name server that never answers cannot hang a driver's Connect (it
// fails within the connect timeout, naming the host and what to do), a numeric address never asks the resolver, a
// name that resolves connects, and hung resolves are capped. The silent name server is a resolver injected into
// the driver (the machine's resolver configuration is global and not the test's to change).

#include <netdb.h>

#include <condition_variable>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "clients/cell/bounded_resolve.h"
#include "clients/cell/tcp_connection.h"
#include "clients/cell/tcp_line_driver.h"
#include "clients/cell/ur_script_driver.h"

namespace binpick::cell {
namespace {

using Clock = std::chrono::steady_clock;

// A name server that swallows every query until released: its resolver blocks, then answers EAI_AGAIN. The state
// is shared with the resolver threads, which may outlive the test's scope until Release().
class SilentNameServer {
 public:
  ~SilentNameServer() { Release(); }
  AddressResolver resolver() const {
    std::shared_ptr<State> state = state_;
    return [state](const char*, const char*, const addrinfo*, addrinfo**) {
      std::unique_lock<std::mutex> lock(state->mutex);
      ++state->queries;
      state->cv.wait(lock, [&] { return state->released; });
      return EAI_AGAIN;
    };
  }
  int queries() const {
    std::lock_guard<std::mutex> lock(state_->mutex);
    return state_->queries;
  }
  void Release() {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->released = true;
    state_->cv.notify_all();
  }

 private:
  struct State {
    std::mutex mutex;
    std::condition_variable cv;
    bool released = false;
    int queries = 0;
  };
  std::shared_ptr<State> state_ = std::make_shared<State>();
};

// Waits (polling) until every abandoned resolve has come back from its resolver.
bool NoHungResolvesWithin(std::chrono::seconds wait) {
  const auto until = Clock::now() + wait;
  while (HungResolves() > 0 && Clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return HungResolves() == 0;
}

// Runs `connect` on a thread and waits at most `wait` for it; a Connect that hangs fails the test instead of
// hanging it (the name server is released so the thread can end).
absl::Status ConnectWithin(const std::function<absl::Status()>& connect, std::chrono::seconds wait,
                           SilentNameServer* dns, bool* returned) {
  std::future<absl::Status> result = std::async(std::launch::async, connect);
  *returned = result.wait_for(wait) == std::future_status::ready;
  if (!*returned) dns->Release();
  return result.get();
}

TEST(BoundedResolve, ANameServerThatNeverAnswersFailsTheLineDriversConnectWithinItsTimeout) {
  SilentNameServer dns;
  TcpLineDriverOptions o;
  o.host = "robot-7.cell.example";
  o.port = 10001;
  o.connect_timeout = std::chrono::milliseconds(300);
  o.resolver = dns.resolver();
  TcpLineDriver driver(o);
  const auto t0 = Clock::now();
  bool returned = false;
  const absl::Status s = ConnectWithin([&] { return driver.Connect(); }, std::chrono::seconds(10), &dns, &returned);
  const auto took = Clock::now() - t0;
  ASSERT_TRUE(returned) << "Connect still blocked in name resolution after 10 s";
  EXPECT_TRUE(absl::IsUnavailable(s)) << s;
  EXPECT_NE(s.message().find("cannot resolve robot-7.cell.example"), std::string::npos) << s;
  EXPECT_NE(s.message().find("numeric address"), std::string::npos) << s;
  EXPECT_GE(took, std::chrono::milliseconds(300));
  EXPECT_LT(took, std::chrono::seconds(3));
  EXPECT_EQ(dns.queries(), 1);
  dns.Release();
  EXPECT_TRUE(NoHungResolvesWithin(std::chrono::seconds(10)));
}

TEST(BoundedResolve, TheUrDriversConnectIsBoundedToo) {
  SilentNameServer dns;
  UrScriptDriverOptions o;
  o.host = "ur10e.cell.example";
  o.connect_timeout = std::chrono::milliseconds(300);
  o.resolver = dns.resolver();
  UrScriptDriver driver(o);
  bool returned = false;
  const absl::Status s = ConnectWithin([&] { return driver.Connect(); }, std::chrono::seconds(10), &dns, &returned);
  ASSERT_TRUE(returned) << "Connect still blocked in name resolution after 10 s";
  EXPECT_TRUE(absl::IsUnavailable(s)) << s;
  EXPECT_NE(s.message().find("cannot resolve ur10e.cell.example"), std::string::npos) << s;
  dns.Release();
  EXPECT_TRUE(NoHungResolvesWithin(std::chrono::seconds(10)));
}

TEST(BoundedResolve, ANumericAddressNeverAsksTheResolver) {
  SilentNameServer dns;
  auto listener = TcpListener::Listen("127.0.0.1", 0);
  ASSERT_TRUE(listener.ok()) << listener.status();
  absl::StatusOr<TcpConnection> c =
      TcpConnection::Connect("127.0.0.1", (*listener)->port(), std::chrono::seconds(2), dns.resolver());
  EXPECT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(dns.queries(), 0);
}

TEST(BoundedResolve, ANameTheResolverAnswersConnects) {
  auto listener = TcpListener::Listen("127.0.0.1", 0);
  ASSERT_TRUE(listener.ok()) << listener.status();
  std::vector<std::string> asked;
  // The cell's name server knows "robot.cell.example" as 127.0.0.1.
  const AddressResolver cell_dns = [&asked](const char* host, const char* service, const addrinfo* hints,
                                            addrinfo** result) {
    asked.emplace_back(host);
    return std::string(host) == "robot.cell.example" ? ::getaddrinfo("127.0.0.1", service, hints, result) : EAI_NONAME;
  };
  absl::StatusOr<TcpConnection> c =
      TcpConnection::Connect("robot.cell.example", (*listener)->port(), std::chrono::seconds(2), cell_dns);
  EXPECT_TRUE(c.ok()) << c.status();
  absl::StatusOr<TcpConnection> unknown =
      TcpConnection::Connect("nobody.cell.example", (*listener)->port(), std::chrono::seconds(2), cell_dns);
  EXPECT_TRUE(absl::IsUnavailable(unknown.status())) << unknown.status();
  EXPECT_NE(unknown.status().message().find("cannot resolve nobody.cell.example"), std::string::npos);
  EXPECT_EQ(asked, (std::vector<std::string>{"robot.cell.example", "nobody.cell.example"}));
}

// A loop that keeps reconnecting to a name that never answers does not pile up threads: past kMaxHungResolves
// hung resolves, a resolve is refused at once without asking the name server again.
TEST(BoundedResolve, HungResolvesAreCappedAndRefusedAtOnce) {
  SilentNameServer dns;
  for (int i = 0; i < kMaxHungResolves; ++i) {
    absl::StatusOr<AddressList> r =
        ResolveBounded("robot.cell.example", 10001, Clock::now() + std::chrono::milliseconds(20), dns.resolver());
    EXPECT_TRUE(absl::IsUnavailable(r.status())) << r.status();
  }
  EXPECT_EQ(HungResolves(), kMaxHungResolves);
  const auto t0 = Clock::now();
  absl::StatusOr<AddressList> refused =
      ResolveBounded("robot.cell.example", 10001, Clock::now() + std::chrono::seconds(5), dns.resolver());
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(1));
  EXPECT_TRUE(absl::IsUnavailable(refused.status())) << refused.status();
  EXPECT_NE(refused.status().message().find("still wait for the name server"), std::string::npos) << refused.status();
  EXPECT_EQ(dns.queries(), kMaxHungResolves);
  dns.Release();
  EXPECT_TRUE(NoHungResolvesWithin(std::chrono::seconds(10)));
}

}  // namespace
}  // namespace binpick::cell
