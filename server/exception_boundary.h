#pragma once
// The last line of defence of every RPC: an exception thrown below (the engine, a library, std::bad_alloc) must
// not reach gRPC, which would answer UNKNOWN and log nothing. Thread-safe.

#include <cstdint>
#include <functional>
#include <string_view>

#include "absl/status/status.h"

namespace binpick::server {

// Runs `body` and returns its status; an exception becomes INTERNAL, with a message that names `method` and
// `request_id` (the id of the server's log line, where the exception's text is logged as an error).
absl::Status CallCatchingExceptions(std::string_view method, uint64_t request_id,
                                    const std::function<absl::Status()>& body);

}  // namespace binpick::server
