#include "server/admin_service.h"

#include <openssl/evp.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <memory>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "server/catalog_transfer.h"

namespace binpick::server {
namespace {

constexpr size_t kChunkBytes = 1 << 20;

// A staging file name beside the database, unique in this process; removed (with -wal/-shm) at scope exit.
class StagingFile {
 public:
  explicit StagingFile(const std::string& db_path) {
    static std::atomic<int> counter{0};
    path_ = absl::StrCat(db_path, ".backup-", getpid(), "-", counter.fetch_add(1), ".tmp");
  }
  ~StagingFile() {
    std::error_code ignored;
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix, ignored);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Streams `path` in chunks, the last one with the SHA-256 of all bytes.
absl::Status StreamFile(const std::string& path, grpc::ServerContext* context,
                        grpc::ServerWriter<binpick::v1::BackupDatabaseResponse>* writer) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::InternalError(absl::StrCat("cannot read the backup staged in ", path));
  const auto total = static_cast<int64_t>(std::filesystem::file_size(path));
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> sha(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  EVP_DigestInit_ex(sha.get(), EVP_sha256(), nullptr);
  std::string buffer(kChunkBytes, '\0');
  int64_t sent = 0;
  do {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto n = static_cast<size_t>(in.gcount());
    EVP_DigestUpdate(sha.get(), buffer.data(), n);
    sent += static_cast<int64_t>(n);
    binpick::v1::BackupDatabaseResponse chunk;
    chunk.set_data(buffer.data(), n);
    chunk.set_total_size_bytes(total);
    if (sent >= total) {
      unsigned char digest[EVP_MAX_MD_SIZE];
      unsigned int length = 0;
      EVP_DigestFinal_ex(sha.get(), digest, &length);
      chunk.set_sha256(absl::BytesToHexString(std::string(reinterpret_cast<char*>(digest), length)));
    }
    if (context->IsCancelled() || !writer->Write(chunk)) {
      return absl::CancelledError("the client stopped reading the backup");
    }
  } while (sent < total);
  return absl::OkStatus();
}

// Sends `document` in chunks of kChunkBytes.
absl::Status StreamDocument(const std::string& document, grpc::ServerContext* context,
                            grpc::ServerWriter<binpick::v1::CatalogChunk>* writer) {
  size_t sent = 0;
  do {
    binpick::v1::CatalogChunk chunk;
    const size_t n = std::min(kChunkBytes, document.size() - sent);
    chunk.set_data(document.data() + sent, n);
    sent += n;
    if (context->IsCancelled() || !writer->Write(chunk)) return absl::CancelledError("the client stopped reading");
  } while (sent < document.size());
  return absl::OkStatus();
}

}  // namespace

grpc::Status AdminServiceImpl::BackupDatabase(grpc::ServerContext* context, const binpick::v1::BackupDatabaseRequest*,
                                              grpc::ServerWriter<binpick::v1::BackupDatabaseResponse>* writer) {
  return rpc_->Run(context, "BackupDatabase", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "back up the database"); !s.ok()) return s;
    StagingFile staging(db_path_);
    if (absl::Status s = store_->Backup(staging.path()); !s.ok()) return s;
    return StreamFile(staging.path(), context, writer);
  });
}

grpc::Status AdminServiceImpl::ExportCatalog(grpc::ServerContext* context, const binpick::v1::ExportCatalogRequest*,
                                             grpc::ServerWriter<binpick::v1::CatalogChunk>* writer) {
  return rpc_->Run(context, "ExportCatalog", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "export the catalog"); !s.ok()) return s;
    absl::StatusOr<store::Catalog> catalog = store_->Export();
    if (!catalog.ok()) return catalog.status();
    absl::StatusOr<std::string> json = CatalogToJson(*catalog, store_->schema_version());
    if (!json.ok()) return json.status();
    return StreamDocument(*json, context, writer);
  });
}

grpc::Status AdminServiceImpl::ImportCatalog(grpc::ServerContext* context,
                                             grpc::ServerReader<binpick::v1::CatalogChunk>* reader,
                                             binpick::v1::ImportCatalogResponse* response) {
  return rpc_->Run(context, "ImportCatalog", [&](const Principal& who) -> absl::Status {
    if (absl::Status s = RequireAdmin(who, "import a catalog"); !s.ok()) return s;
    std::string document;
    binpick::v1::CatalogChunk chunk;
    while (reader->Read(&chunk)) document += chunk.data();
    if (context->IsCancelled()) return absl::CancelledError("the client stopped sending the catalog");
    absl::StatusOr<store::Catalog> catalog = CatalogFromJson(document, store_->schema_version());
    if (!catalog.ok()) return catalog.status();
    document.clear();
    if (absl::Status s = store_->Import(*catalog); !s.ok()) return s;
    response->set_resources(static_cast<int64_t>(catalog->resources.size()));
    response->set_history(static_cast<int64_t>(catalog->history.size()));
    response->set_meshes(static_cast<int64_t>(catalog->meshes.size()));
    response->set_tokens(static_cast<int64_t>(catalog->tokens.size()));
    response->set_outcomes(static_cast<int64_t>(catalog->outcomes.size()));
    response->set_drift_verdicts(static_cast<int64_t>(catalog->drift_verdicts.size()));
    return absl::OkStatus();
  });
}

}  // namespace binpick::server
