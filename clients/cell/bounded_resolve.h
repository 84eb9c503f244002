#pragma once
// Name resolution for the robot links that cannot hang the cell loop: a numeric address is parsed at once (no
// resolver call); a name is resolved on a helper thread and waited for only until the caller's deadline. A
// resolver that never answers (a name server that swallows queries) leaves its helper thread blocked in the
// resolver until the resolver itself gives up, never the caller; at most kMaxHungResolves such threads exist at
// once, beyond that a resolve is refused at once. Thread-safe; the returned list owns its addrinfo chain.

#include <netdb.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace binpick::cell {

// getaddrinfo's signature; the result chain must be freeable with freeaddrinfo. Empty = ::getaddrinfo.
using AddressResolver =
    std::function<int(const char* host, const char* service, const addrinfo* hints, addrinfo** result)>;

struct AddrinfoDeleter {
  void operator()(addrinfo* list) const {
    if (list != nullptr) freeaddrinfo(list);
  }
};
using AddressList = std::unique_ptr<addrinfo, AddrinfoDeleter>;

// Resolves in-flight at once that missed their caller's deadline and still wait for their resolver.
inline constexpr int kMaxHungResolves = 4;

// The stream-socket addresses of host:port. InvalidArgument for an empty host; Unavailable when the name does not
// resolve, when it did not resolve before `deadline` (the message names the host and the wait, and says to use a
// numeric address or fix the name server), or when kMaxHungResolves earlier resolves still hang.
absl::StatusOr<AddressList> ResolveBounded(const std::string& host, int port,
                                           std::chrono::steady_clock::time_point deadline,
                                           const AddressResolver& resolver = {});

// Resolves that missed their deadline and are still blocked in their resolver (for tests and logs).
int HungResolves();

}  // namespace binpick::cell
