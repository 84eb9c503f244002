#include "clients/cell/bounded_resolve.h"

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "absl/strings/str_cat.h"

namespace binpick::cell {
namespace {

std::atomic<int> hung_resolves{0};

// What the helper thread and the waiting caller share; whoever is last frees it (shared_ptr).
struct PendingResolve {
  std::mutex mutex;
  std::condition_variable done_cv;
  bool done = false;
  bool abandoned = false;  // the caller gave up: the helper frees the result and counts itself out
  int rc = 0;
  addrinfo* result = nullptr;
};

addrinfo StreamHints(int flags) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = flags;
  return hints;
}

void RunResolver(const std::shared_ptr<PendingResolve>& pending, const AddressResolver& resolver,
                 const std::string& host, const std::string& service) {
  const addrinfo hints = StreamHints(0);
  addrinfo* result = nullptr;
  const int rc = resolver ? resolver(host.c_str(), service.c_str(), &hints, &result)
                          : ::getaddrinfo(host.c_str(), service.c_str(), &hints, &result);
  std::lock_guard<std::mutex> lock(pending->mutex);
  if (pending->abandoned) {
    if (rc == 0 && result != nullptr) freeaddrinfo(result);
    hung_resolves.fetch_sub(1);
    return;
  }
  pending->rc = rc;
  pending->result = result;
  pending->done = true;
  pending->done_cv.notify_all();
}

}  // namespace

int HungResolves() {
  return hung_resolves.load();
}

absl::StatusOr<AddressList> ResolveBounded(const std::string& host, int port,
                                           std::chrono::steady_clock::time_point deadline,
                                           const AddressResolver& resolver) {
  if (host.empty()) return absl::InvalidArgumentError("robot address: the host is empty");
  const std::string service = std::to_string(port);
  // A numeric address needs no name server: parsed here, never on a thread.
  const addrinfo numeric_hints = StreamHints(AI_NUMERICHOST | AI_NUMERICSERV);
  addrinfo* numeric = nullptr;
  if (::getaddrinfo(host.c_str(), service.c_str(), &numeric_hints, &numeric) == 0) return AddressList(numeric);
  if (hung_resolves.load() >= kMaxHungResolves) {
    return absl::UnavailableError(absl::StrCat("cannot resolve ", host, ": ", kMaxHungResolves,
                                               " earlier resolves still wait for the name server; use the robot's "
                                               "numeric address or fix the name server"));
  }
  auto pending = std::make_shared<PendingResolve>();
  std::thread(RunResolver, pending, resolver, host, service).detach();
  std::unique_lock<std::mutex> lock(pending->mutex);
  if (!pending->done_cv.wait_until(lock, deadline, [&] { return pending->done; })) {
    pending->abandoned = true;
    hung_resolves.fetch_add(1);
    return absl::UnavailableError(
        absl::StrCat("cannot resolve ", host,
                     ": the name server did not answer within the connect timeout; use the robot's "
                     "numeric address or fix the name server"));
  }
  AddressList list(pending->result);
  if (pending->rc != 0) {
    return absl::UnavailableError(absl::StrCat("cannot resolve ", host, ": ", gai_strerror(pending->rc)));
  }
  if (list == nullptr) return absl::UnavailableError(absl::StrCat("cannot resolve ", host, ": no address"));
  return list;
}

}  // namespace binpick::cell
