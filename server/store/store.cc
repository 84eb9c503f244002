#include "server/store/store.h"

#include "absl/strings/match.h"
#include "server/store/sql_store.h"

namespace binpick::store {

std::string DatabaseForLog(const std::string& path) {
  std::string out = path;
  const size_t scheme = out.find("://");
  if (scheme == std::string::npos) return out;
  const size_t at = out.find('@', scheme);
  const size_t colon = out.find(':', scheme + 3);
  if (at != std::string::npos && colon < at && out.find('/', scheme + 3) > at) {
    out.replace(colon + 1, at - colon - 1, "***");
  }
  for (size_t key = out.find("password="); key != std::string::npos; key = out.find("password=", key + 1)) {
    const size_t value = key + 9;
    out.replace(value, out.find('&', value) == std::string::npos ? std::string::npos : out.find('&', value) - value,
                "***");
  }
  return out;
}

absl::StatusOr<std::unique_ptr<Store>> Store::Open(const StoreOptions& options) {
  if (absl::StartsWith(options.path, "postgresql://") || absl::StartsWith(options.path, "postgres://")) {
    return OpenPostgresStore(options);
  }
  return OpenSqliteStore(options);
}

}  // namespace binpick::store
