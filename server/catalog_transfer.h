#pragma once
// The document of `binpick admin export/import`: a store::Catalog as binpick.v1.ExportedCatalog in proto3 JSON
// (bytes base64, so serialized bodies and meshes travel exactly). Stateless functions.

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "binpick/v1/admin.pb.h"
#include "server/store/store.h"

namespace binpick::server {

// `catalog` as the JSON document (one line).
absl::StatusOr<std::string> CatalogToJson(const store::Catalog& catalog, int schema_version);
// The catalog of a JSON document; InvalidArgument (saying what is wrong) when it is not an ExportedCatalog or a
// resource in it is incomplete, or it was exported from a newer schema than `schema_version`.
absl::StatusOr<store::Catalog> CatalogFromJson(std::string_view json, int schema_version);

}  // namespace binpick::server
