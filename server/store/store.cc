#include "server/store/store.h"

#include "absl/strings/match.h"
#include "server/store/sql_store.h"

namespace binpick::store {

absl::StatusOr<std::unique_ptr<Store>> Store::Open(const StoreOptions& options) {
  if (absl::StartsWith(options.path, "postgresql://") || absl::StartsWith(options.path, "postgres://")) {
    return OpenPostgresStore(options);
  }
  return OpenSqliteStore(options);
}

}  // namespace binpick::store
