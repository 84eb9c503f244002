#pragma once
// AdminService: operations on binpickd itself (online database backup, catalog export/import). Admin token only.
// Thread-safe.

#include <string>

#include "binpick/v1/admin.grpc.pb.h"
#include "server/rpc_runner.h"
#include "server/store/store.h"

namespace binpick::server {

class AdminServiceImpl final : public binpick::v1::AdminService::Service {
 public:
  // The backup is staged in a temporary file beside `db_path` (same disk, removed when sent).
  AdminServiceImpl(const RpcRunner* rpc, store::Store* store, std::string db_path)
      : rpc_(rpc), store_(store), db_path_(std::move(db_path)) {}

  grpc::Status BackupDatabase(grpc::ServerContext* context, const binpick::v1::BackupDatabaseRequest* request,
                              grpc::ServerWriter<binpick::v1::BackupDatabaseResponse>* writer) override;
  grpc::Status ExportCatalog(grpc::ServerContext* context, const binpick::v1::ExportCatalogRequest* request,
                             grpc::ServerWriter<binpick::v1::CatalogChunk>* writer) override;
  grpc::Status ImportCatalog(grpc::ServerContext* context, grpc::ServerReader<binpick::v1::CatalogChunk>* reader,
                             binpick::v1::ImportCatalogResponse* response) override;

 private:
  const RpcRunner* rpc_;
  store::Store* store_;
  std::string db_path_;
};

}  // namespace binpick::server
