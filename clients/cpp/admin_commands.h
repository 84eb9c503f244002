#pragma once
// `binpick admin backup --out FILE`: an online copy of binpickd's database (admin token). README, "Backup and
// restore". `binpick admin export --out FILE` / `import --in FILE`: the whole catalog moved between databases
// (SQLite -> PostgreSQL; docs/scale-out.md).

#include <string>

#include <CLI/CLI.hpp>

#include "absl/status/statusor.h"
#include "clients/cpp/binpick_client.h"

namespace binpick::client {

// Adds the `admin` subcommand (exit code 0, the gRPC code when the server refuses, 2 for local errors).
void AddAdminCommands(CLI::App& app, const ClientOptions* options, int* exit_code);

// What a finished backup wrote.
struct BackupResult {
  int64_t size_bytes = 0;
  std::string sha256;
};

// Streams AdminService.BackupDatabase into `out_path`: written to `out_path`.part, the SHA-256 checked, synced
// and renamed, so `out_path` is either the whole checked copy or untouched. The server's status on refusal;
// DataLoss when the bytes do not match the server's SHA-256; *local_error set when the local file failed.
absl::StatusOr<BackupResult> BackupDatabase(Client& client, const std::string& out_path, bool* local_error);

// Streams AdminService.ExportCatalog into `out_path` (through `out_path`.part, synced and renamed); returns the
// bytes written. Errors as BackupDatabase.
absl::StatusOr<int64_t> ExportCatalog(Client& client, const std::string& out_path, bool* local_error);
// Streams the file `in_path` to AdminService.ImportCatalog; the server's counts of what it wrote.
absl::StatusOr<binpick::v1::ImportCatalogResponse> ImportCatalog(Client& client, const std::string& in_path,
                                                                 bool* local_error);

}  // namespace binpick::client
