#include "tests/server/postgres_fixture.h"

#include <netinet/in.h>
#include <pwd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "server/store/pg_db.h"

namespace binpick::testing {
namespace {

int FreeLoopbackPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof addr;
  int port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length) == 0) {
    port = ntohs(addr.sin_port);
  }
  close(fd);
  return port;
}

// "runuser -u USER -- " as root (PostgreSQL refuses root), "" otherwise; creates binpick-test when no postgres.
absl::StatusOr<std::string> RunAsPrefix(const std::string& dir) {
  if (geteuid() != 0) return std::string();
  std::string user = "postgres";
  if (getpwnam(user.c_str()) == nullptr) {
    user = "binpick-test";
    if (getpwnam(user.c_str()) == nullptr &&
        std::system("useradd --system --no-create-home --shell /usr/sbin/nologin binpick-test") != 0) {
      return absl::InternalError("running as root: cannot create the system user binpick-test for PostgreSQL");
    }
  }
  if (std::system(absl::StrCat("chown -R ", user, " '", dir, "'").c_str()) != 0) {
    return absl::InternalError(absl::StrCat("cannot chown ", dir, " to ", user));
  }
  return absl::StrCat("runuser -u ", user, " -- ");
}

std::string Tail(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string all = text.str();
  return all.size() > 2000 ? all.substr(all.size() - 2000) : all;
}

}  // namespace

std::string PostgresServer::BinDir() {
  const char* dir = std::getenv("BINPICK_PG_BIN");
  return dir != nullptr ? dir : "/usr/lib/postgresql/15/bin";
}

bool PostgresServer::Installed() {
  return std::filesystem::exists(BinDir() + "/initdb") && std::filesystem::exists(BinDir() + "/pg_ctl");
}

absl::StatusOr<std::unique_ptr<PostgresServer>> PostgresServer::Start(bool fsync) {
  if (!Installed()) {
    return absl::FailedPreconditionError(absl::StrCat("PostgreSQL is not installed (no initdb/pg_ctl in ", BinDir(),
                                                      "): docker/install-deps.sh installs postgresql-15"));
  }
  std::string tmpl = (std::filesystem::temp_directory_path() / "binpick-pg-XXXXXX").string();
  if (mkdtemp(tmpl.data()) == nullptr) return absl::InternalError("mkdtemp failed");
  const int port = FreeLoopbackPort();
  std::unique_ptr<PostgresServer> server(new PostgresServer(tmpl, port));  // removes the dir on failure
  absl::StatusOr<std::string> as = RunAsPrefix(tmpl);
  if (!as.ok()) return as.status();
  server->run_as_ = *as;
  const std::string log = tmpl + "/commands.log";  // written by this process (initdb's and pg_ctl's output)
  const std::string server_log = tmpl + "/server.log";  // written by the server's user
  const std::string initdb = absl::StrCat(*as, BinDir(), "/initdb -D '", tmpl, "/data' -U binpick --auth=trust ",
                                          "-E UTF8 --no-sync >> '", log, "' 2>&1");
  if (std::system(initdb.c_str()) != 0) return absl::InternalError(absl::StrCat("initdb failed: ", Tail(log)));
  // fsync off for tests: a server thrown away at the end; nothing there measures durability.
  const std::string start = absl::StrCat(
      *as, BinDir(), "/pg_ctl -D '", tmpl, "/data' -l '", server_log, "' -w -t 60 -o \"-p ", port, " -k '", tmpl,
      "' -c listen_addresses=127.0.0.1 -c fsync=", fsync ? "on" : "off",
      " -c max_connections=200\" start >> '", log, "' 2>&1");
  server->start_command_ = start;
  if (absl::Status s = server->StartAgain(); !s.ok()) return s;
  return server;
}

absl::Status PostgresServer::StartAgain() {
  if (std::system(start_command_.c_str()) != 0) {
    return absl::InternalError(absl::StrCat("pg_ctl start failed: ", Tail(dir_ + "/commands.log"),
                                            Tail(dir_ + "/server.log")));
  }
  return absl::OkStatus();
}

absl::Status PostgresServer::StopNow() {
  const std::string stop = absl::StrCat(run_as_, BinDir(), "/pg_ctl -D '", dir_, "/data' -m immediate -w stop >> '",
                                        dir_, "/commands.log' 2>&1");
  if (std::system(stop.c_str()) != 0) {
    return absl::InternalError(absl::StrCat("pg_ctl stop failed: ", Tail(dir_ + "/commands.log")));
  }
  return absl::OkStatus();
}

PostgresServer::~PostgresServer() {
  if (std::filesystem::exists(dir_ + "/data/postmaster.pid")) {
    if (absl::Status s = StopNow(); !s.ok()) std::fprintf(stderr, "%s\n", std::string(s.message()).c_str());
  }
  std::error_code ignored;
  std::filesystem::remove_all(dir_, ignored);
}

std::string PostgresServer::Uri(const std::string& name) const {
  return absl::StrCat("postgresql:///", name, "?host=", dir_, "&port=", port_, "&user=binpick");
}

std::string PostgresServer::TcpUri(const std::string& name) const {
  return absl::StrCat("postgresql://binpick@127.0.0.1:", port_, "/", name);
}

absl::Status PostgresServer::Exec(const std::string& uri, const std::string& sql) const {
  absl::StatusOr<std::unique_ptr<store::PgDb>> db = store::PgDb::Open(uri);
  if (!db.ok()) return db.status();
  return (*db)->Exec(sql);
}

absl::StatusOr<std::string> PostgresServer::CreateDatabase() {
  static std::mutex mu;
  std::string name;
  {
    std::lock_guard<std::mutex> lock(mu);
    name = absl::StrCat("binpick_", getpid(), "_", next_database_++);
  }
  if (absl::Status s = Exec(Uri("postgres"), absl::StrCat("CREATE DATABASE ", name)); !s.ok()) return s;
  return Uri(name);
}

PostgresServer* SharedPostgres(std::string* why, bool* installed) {
  static std::mutex mu;
  static std::unique_ptr<PostgresServer> server;
  static absl::Status failure = absl::OkStatus();
  std::lock_guard<std::mutex> lock(mu);
  if (installed != nullptr) *installed = PostgresServer::Installed();
  if (server == nullptr && failure.ok()) {
    absl::StatusOr<std::unique_ptr<PostgresServer>> started = PostgresServer::Start();
    if (started.ok()) server = *std::move(started); else failure = started.status();
  }
  if (server == nullptr && why != nullptr) *why = std::string(failure.message());
  return server.get();
}

}  // namespace binpick::testing
