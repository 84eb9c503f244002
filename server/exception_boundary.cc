#include "server/exception_boundary.h"

#include <exception>
#include <new>
#include <string>

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"

namespace binpick::server {
namespace {

absl::Status Internal(std::string_view method, uint64_t request_id, std::string_view what) {
  spdlog::error("rpc method={} request_id={} exception: {}", method, request_id, what);
  return absl::InternalError(absl::StrCat("internal error in ", std::string(method), " (request ", request_id,
                                          "): ", std::string(what),
                                          "; the server logged it; report it with the request id"));
}

}  // namespace

absl::Status CallCatchingExceptions(std::string_view method, uint64_t request_id,
                                    const std::function<absl::Status()>& body) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return Internal(method, request_id, "out of memory (std::bad_alloc)");
  } catch (const std::exception& e) {
    return Internal(method, request_id, e.what());
  } catch (...) {
    return Internal(method, request_id, "an exception of unknown type");
  }
}

}  // namespace binpick::server
