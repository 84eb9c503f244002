#include "clients/cpp/admin_commands.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <cstdio>
#include <memory>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

namespace binpick::client {
namespace {

// A file written through a descriptor so it can be fsynced before the rename.
class PartFile {
 public:
  explicit PartFile(const std::string& path) : path_(path), fd_(open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600)) {}
  ~PartFile() {
    if (fd_ >= 0) close(fd_);
    if (!kept_) std::remove(path_.c_str());
  }
  bool ok() const { return fd_ >= 0; }
  bool Write(const std::string& bytes) {
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = write(fd_, bytes.data() + done, bytes.size() - done);
      if (n <= 0) return false;
      done += static_cast<size_t>(n);
    }
    return true;
  }
  // fsync, close and rename onto `final_path`.
  bool Commit(const std::string& final_path) {
    const bool synced = fsync(fd_) == 0 && close(fd_) == 0;
    fd_ = -1;
    kept_ = synced && std::rename(path_.c_str(), final_path.c_str()) == 0;
    return kept_;
  }

 private:
  std::string path_;
  int fd_;
  bool kept_ = false;
};

absl::Status FromGrpc(const grpc::Status& s) {
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()), s.error_message());
}

}  // namespace

absl::StatusOr<BackupResult> BackupDatabase(Client& client, const std::string& out_path, bool* local_error) {
  *local_error = true;
  PartFile part(out_path + ".part");
  if (!part.ok()) return absl::FailedPreconditionError(absl::StrCat("cannot write ", out_path, ".part"));
  std::unique_ptr<grpc::ClientContext> context = client.NewContext();
  auto reader = client.admin().BackupDatabase(context.get(), binpick::v1::BackupDatabaseRequest());
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> sha(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  EVP_DigestInit_ex(sha.get(), EVP_sha256(), nullptr);
  binpick::v1::BackupDatabaseResponse chunk;
  BackupResult result;
  std::string server_sha256;
  while (reader->Read(&chunk)) {
    EVP_DigestUpdate(sha.get(), chunk.data().data(), chunk.data().size());
    if (!part.Write(chunk.data())) {
      context->TryCancel();
      (void)reader->Finish();
      return absl::FailedPreconditionError(absl::StrCat("cannot write ", out_path, ".part"));
    }
    result.size_bytes += static_cast<int64_t>(chunk.data().size());
    if (!chunk.sha256().empty()) server_sha256 = chunk.sha256();
  }
  if (grpc::Status s = reader->Finish(); !s.ok()) {
    *local_error = false;
    return FromGrpc(s);
  }
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_DigestFinal_ex(sha.get(), digest, &length);
  result.sha256 = absl::BytesToHexString(std::string(reinterpret_cast<char*>(digest), length));
  if (result.sha256 != server_sha256) {
    *local_error = false;
    return absl::DataLossError(absl::StrCat("the backup arrived damaged (SHA-256 ", result.sha256, ", server says '",
                                            server_sha256, "'); ", out_path, " was not written; run it again"));
  }
  if (!part.Commit(out_path)) return absl::FailedPreconditionError(absl::StrCat("cannot sync or rename to ", out_path));
  *local_error = false;
  return result;
}

void AddAdminCommands(CLI::App& app, const ClientOptions* options, int* exit_code) {
  CLI::App* admin = app.add_subcommand("admin", "administration of binpickd (admin token)")->require_subcommand(1);
  CLI::App* backup = admin->add_subcommand("backup", "copy the database while binpickd runs (README: restore)");
  auto out = std::make_shared<std::string>();
  backup->add_option("--out", *out, "file to write (replaced atomically once the copy is checked)")->required();
  backup->callback([=]() {
    Client client(*options);
    bool local_error = false;
    absl::StatusOr<BackupResult> result = BackupDatabase(client, *out, &local_error);
    if (!result.ok()) {
      std::fprintf(stderr, "binpick: %s: %s\n", absl::StatusCodeToString(result.status().code()).c_str(),
                   std::string(result.status().message()).c_str());
      *exit_code = local_error ? 2 : static_cast<int>(result.status().code());
      return;
    }
    std::printf("backup %s: %lld bytes, sha256 %s\n", out->c_str(), static_cast<long long>(result->size_bytes),
                result->sha256.c_str());
  });
}

}  // namespace binpick::client
