#include "server/admin_service.h"

#include <openssl/evp.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <memory>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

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

}  // namespace binpick::server
