#include "clients/cpp/admin_commands.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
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

constexpr size_t kChunkBytes = 1 << 20;
// Export and import carry every mesh: longer than the --timeout of ordinary calls (a catalog of a few GB).
constexpr std::chrono::minutes kCatalogDeadline{30};

// Prints a failed command's status and sets its exit code (2 for local errors, else the gRPC code).
void ReportFailure(const absl::Status& status, bool local_error, int* exit_code) {
  std::fprintf(stderr, "binpick: %s: %s\n", absl::StatusCodeToString(status.code()).c_str(),
               std::string(status.message()).c_str());
  *exit_code = local_error ? 2 : static_cast<int>(status.code());
}

}  // namespace

absl::StatusOr<int64_t> ExportCatalog(Client& client, const std::string& out_path, bool* local_error) {
  *local_error = true;
  PartFile part(out_path + ".part");
  if (!part.ok()) return absl::FailedPreconditionError(absl::StrCat("cannot write ", out_path, ".part"));
  std::unique_ptr<grpc::ClientContext> context = client.NewContext();
  context->set_deadline(std::chrono::system_clock::now() + kCatalogDeadline);
  auto reader = client.admin().ExportCatalog(context.get(), binpick::v1::ExportCatalogRequest());
  binpick::v1::CatalogChunk chunk;
  int64_t size = 0;
  while (reader->Read(&chunk)) {
    if (!part.Write(chunk.data())) {
      context->TryCancel();
      (void)reader->Finish();
      return absl::FailedPreconditionError(absl::StrCat("cannot write ", out_path, ".part"));
    }
    size += static_cast<int64_t>(chunk.data().size());
  }
  if (grpc::Status s = reader->Finish(); !s.ok()) {
    *local_error = false;
    return FromGrpc(s);
  }
  if (!part.Commit(out_path)) return absl::FailedPreconditionError(absl::StrCat("cannot sync or rename to ", out_path));
  *local_error = false;
  return size;
}

absl::StatusOr<binpick::v1::ImportCatalogResponse> ImportCatalog(Client& client, const std::string& in_path,
                                                                 bool* local_error) {
  *local_error = true;
  std::ifstream in(in_path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", in_path));
  std::unique_ptr<grpc::ClientContext> context = client.NewContext();
  context->set_deadline(std::chrono::system_clock::now() + kCatalogDeadline);
  binpick::v1::ImportCatalogResponse response;
  auto writer = client.admin().ImportCatalog(context.get(), &response);
  std::string buffer(kChunkBytes, '\0');
  binpick::v1::CatalogChunk chunk;
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    chunk.set_data(buffer.data(), static_cast<size_t>(in.gcount()));
    if (!writer->Write(chunk)) break;  // the server ended the call: Finish says why
  }
  if (in.bad()) {
    context->TryCancel();
    (void)writer->Finish();
    return absl::DataLossError(absl::StrCat("reading ", in_path, " failed; nothing was imported"));
  }
  writer->WritesDone();
  *local_error = false;
  if (grpc::Status s = writer->Finish(); !s.ok()) return FromGrpc(s);
  return response;
}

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

namespace {

// `admin export --out FILE` and `admin import --in FILE`.
void AddCatalogCommands(CLI::App& admin, const ClientOptions* options, int* exit_code) {
  CLI::App* exporter = admin.add_subcommand("export", "write the whole catalog (all revisions, meshes, token hashes, "
                                                      "outcomes) to a JSON file, to import it into another database");
  auto out = std::make_shared<std::string>();
  exporter->add_option("--out", *out, "file to write (replaced atomically once complete)")->required();
  exporter->callback([=]() {
    Client client(*options);
    bool local_error = false;
    absl::StatusOr<int64_t> size = ExportCatalog(client, *out, &local_error);
    if (!size.ok()) return ReportFailure(size.status(), local_error, exit_code);
    std::printf("exported %s: %lld bytes\n", out->c_str(), static_cast<long long>(*size));
  });
  CLI::App* importer = admin.add_subcommand("import", "write a catalog from binpick admin export into this server's "
                                                      "database, which must be empty (one transaction)");
  auto in = std::make_shared<std::string>();
  importer->add_option("--in", *in, "file written by binpick admin export")->required();
  importer->callback([=]() {
    Client client(*options);
    bool local_error = false;
    absl::StatusOr<binpick::v1::ImportCatalogResponse> done = ImportCatalog(client, *in, &local_error);
    if (!done.ok()) return ReportFailure(done.status(), local_error, exit_code);
    std::printf("imported %s: %lld resources, %lld earlier revisions, %lld meshes, %lld cell tokens, %lld outcomes, "
                "%lld drift verdicts\n",
                in->c_str(), static_cast<long long>(done->resources()), static_cast<long long>(done->history()),
                static_cast<long long>(done->meshes()), static_cast<long long>(done->tokens()),
                static_cast<long long>(done->outcomes()), static_cast<long long>(done->drift_verdicts()));
  });
}

}  // namespace

void AddAdminCommands(CLI::App& app, const ClientOptions* options, int* exit_code) {
  CLI::App* admin = app.add_subcommand("admin", "administration of binpickd (admin token)")->require_subcommand(1);
  CLI::App* backup = admin->add_subcommand("backup", "copy the database while binpickd runs (README: restore)");
  auto out = std::make_shared<std::string>();
  backup->add_option("--out", *out, "file to write (replaced atomically once the copy is checked)")->required();
  backup->callback([=]() {
    Client client(*options);
    bool local_error = false;
    absl::StatusOr<BackupResult> result = BackupDatabase(client, *out, &local_error);
    if (!result.ok()) return ReportFailure(result.status(), local_error, exit_code);
    std::printf("backup %s: %lld bytes, sha256 %s\n", out->c_str(), static_cast<long long>(result->size_bytes),
                result->sha256.c_str());
  });
  AddCatalogCommands(*admin, options, exit_code);
}

}  // namespace binpick::client
