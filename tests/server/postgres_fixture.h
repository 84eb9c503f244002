#pragma once
// PostgresServer: a throw-away PostgreSQL 15 server for tests, started with initdb + pg_ctl into a temporary
// directory on a free loopback port (and a unix socket in that directory), stopped (pg_ctl stop -m immediate)
// and removed when destroyed. As root it runs as the `postgres` system user (or a `binpick-test` user created
// when that is missing), since PostgreSQL refuses to run as root. Reused by the store tests, the e2e tests and
// the replica tests: SharedPostgres() starts one per process on first use.
// Thread-safe after Start: CreateDatabase and Exec open connections of their own.

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace binpick::testing {

class PostgresServer {
 public:
  // The directory of initdb/pg_ctl: $BINPICK_PG_BIN, else /usr/lib/postgresql/15/bin.
  static std::string BinDir();
  // True when initdb and pg_ctl are installed there.
  static bool Installed();
  // Starts a new server (~1-2 s). FailedPrecondition when PostgreSQL is not installed; Internal (with the end
  // of the server log) when it does not start. `fsync` off (the default) for tests; on for benchmarks.
  static absl::StatusOr<std::unique_ptr<PostgresServer>> Start(bool fsync = false);
  ~PostgresServer();

  // A new, empty database on this server; returns its URI (postgresql:///name?host=DIR&port=N&user=binpick).
  absl::StatusOr<std::string> CreateDatabase();
  // The URI of database `name` over the unix socket; TcpUri over 127.0.0.1.
  std::string Uri(const std::string& name) const;
  std::string TcpUri(const std::string& name) const;
  // Runs `sql` on database `name` (or the URI given) as the superuser `binpick`.
  absl::Status Exec(const std::string& uri, const std::string& sql) const;
  // Stops the server at once (pg_ctl stop -m immediate: connections cut, as a crash or a lost host), and starts
  // it again on the same port and directory (the databases are kept): the database-unreachable tests.
  absl::Status StopNow();
  absl::Status StartAgain();
  int port() const { return port_; }
  const std::string& dir() const { return dir_; }

 private:
  PostgresServer(std::string dir, int port) : dir_(std::move(dir)), port_(port) {}
  std::string dir_;  // data/ (the cluster), log, and the socket
  int port_;
  std::string run_as_;  // "runuser -u postgres -- " as root
  std::string start_command_;  // pg_ctl start with its options
  int next_database_ = 0;
};

// One server for the whole test process, started on the first call and stopped at exit. nullptr when it cannot
// run, with the reason in *why (tests GTEST_SKIP with it only when PostgreSQL is not installed, and fail else).
PostgresServer* SharedPostgres(std::string* why, bool* installed = nullptr);

}  // namespace binpick::testing
