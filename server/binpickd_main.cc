// binpickd: the binpick gRPC server. Flags (and environment variables) in --help; see README.

#include <malloc.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "engine/common/file_contents.h"
#include "server/admin_service.h"
#include "server/call_recorder.h"
#include "server/pick_service.h"
#include "server/resource_repository.h"
#include "server/resource_services.h"
#include "server/auth_gate.h"
#include "server/call_limits.h"
#include "server/rpc_runner.h"
#include "server/serving_health.h"
#include "server/transport_credentials.h"
#include "server/store/store.h"
#include "server/pick_recorder.h"
#include "server/server_metrics.h"
#include "server/web_console.h"

namespace {

struct Flags {
  std::string listen = "127.0.0.1:50051";
  std::string db_path = "data/binpick.db";
  std::string admin_token;
  std::string log_level = "info";
  std::string tls_cert, tls_key, port_file;
  bool insecure_no_auth = false;
  int max_message_mib = 256;
  int64_t max_mesh_mib = 256;
  std::string tls_client_ca;
  int max_threads = 64;
  int64_t memory_quota_mib = 4096;
  int max_picks_per_cell = 2;
  double max_deadline_s = 30;
  int retain_days = 90;
  int retain_per_cell = 100000;
  double drain_grace_s = 10;
  double max_connection_age_s = 300;
  double keepalive_s = 20;
  double health_probe_s = 1;
  std::string http_listen, http_port_file;
  int http_threads = 4;
  int record_picks_per_cell = 0;
  std::vector<std::string> record_cells;
  std::string record_dir;
  int64_t record_max_mib = 1024;
  int malloc_arena_max = 2;
  int64_t malloc_mmap_threshold_kib = 0;
  double malloc_trim_s = 0;
  double detection_budget_s = 0;
};

// Flags for running as one of several replicas behind a balancer (issue #18).
void AddReplicaFlags(CLI::App& app, Flags* f) {
  app.add_option("--drain-grace-s", f->drain_grace_s, "on SIGTERM/SIGINT: health NOT_SERVING, no new calls, calls "
                 "in flight get this long to finish, then exit 0")
      ->envname("BINPICK_DRAIN_GRACE_S")->check(CLI::Range(0.0, 3600.0))->capture_default_str();
  app.add_option("--max-connection-age-s", f->max_connection_age_s, "a client connection is closed (GOAWAY) after "
                 "this long, calls in flight get --max-deadline-s more, so clients rebalance (0 = never)")
      ->envname("BINPICK_MAX_CONNECTION_AGE_S")->check(CLI::Range(0.0, 86400.0))->capture_default_str();
  app.add_option("--keepalive-s", f->keepalive_s, "HTTP/2 ping to each client after this long idle; clients may "
                 "ping every 10 s (0 = no server pings)")
      ->envname("BINPICK_KEEPALIVE_S")->check(CLI::Range(0.0, 86400.0))->capture_default_str();
  app.add_option("--health-probe-s", f->health_probe_s, "read the database this often; health is NOT_SERVING "
                 "while it fails or hangs (2.5 probe periods without an answer)")
      ->envname("BINPICK_HEALTH_PROBE_S")->check(CLI::Range(0.05, 60.0))->capture_default_str();
}

// The read-only HTTP console (live cell page, /metrics) and the pick recorder behind it (docs/operations-web.md).
void AddHttpFlags(CLI::App& app, Flags* f) {
  app.add_option("--http-listen", f->http_listen, "host:port of the read-only HTTP console (cell pages, /metrics); "
                 "off when empty")->envname("BINPICK_HTTP_LISTEN");
  app.add_option("--http-port-file", f->http_port_file, "write the bound HTTP port to this file once serving");
  app.add_option("--http-threads", f->http_threads, "HTTP worker threads")->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--record-picks-per-cell", f->record_picks_per_cell, "keep the last N PlanPicks replies (with "
                 "debug pictures) per cell in memory for the cell page (0 = none)")
      ->envname("BINPICK_RECORD_PICKS_PER_CELL")->check(CLI::Range(0, 1000))->capture_default_str();
  app.add_option("--record-cells", f->record_cells, "record only these cells (cells/x,...; default: every cell)")
      ->delimiter(',')->envname("BINPICK_RECORD_CELLS");
}

// glibc malloc: freed memory stays resident inside the arenas (one per thread up to 8 per core) and large blocks
// come from them too once glibc raised its mmap threshold; under load binpickd's RSS then grows with free bytes,
// not with bytes in use (docs/operations.md, "Memory").
void AddMallocFlags(CLI::App& app, Flags* f) {
  app.add_option("--malloc-arena-max", f->malloc_arena_max, "glibc malloc arenas at most (mallopt M_ARENA_MAX; "
                 "0 = glibc's default, 8 per core)")
      ->envname("BINPICK_MALLOC_ARENA_MAX")->check(CLI::Range(0, 1024))->capture_default_str();
  app.add_option("--malloc-mmap-threshold-kib", f->malloc_mmap_threshold_kib, "blocks of this size and more get "
                 "their own mmap, returned to the system when freed (mallopt M_MMAP_THRESHOLD, fixed; 0 = glibc's "
                 "dynamic threshold)")
      ->envname("BINPICK_MALLOC_MMAP_THRESHOLD_KIB")->check(CLI::Range(int64_t{0}, int64_t{32768}))
      ->capture_default_str();
  app.add_option("--malloc-trim-s", f->malloc_trim_s, "return the free pages held in the arenas to the system "
                 "this often (malloc_trim; 0 = never)")
      ->envname("BINPICK_MALLOC_TRIM_S")->check(CLI::Range(0.0, 3600.0))->capture_default_str();
}

// Calls malloc_trim(0) every `period` on its own thread until destroyed: the pages of freed image and cloud
// buffers inside the arenas go back to the system instead of staying resident.
class MallocTrimmer {
 public:
  explicit MallocTrimmer(double period_s) {
    if (period_s <= 0) return;
    const auto period = std::chrono::milliseconds(static_cast<int64_t>(period_s * 1000));
    thread_ = std::thread([this, period] {
      std::unique_lock<std::mutex> lock(mu_);
      while (!cv_.wait_for(lock, period, [this] { return stop_; })) malloc_trim(0);
    });
  }
  ~MallocTrimmer() {
    if (!thread_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

// Applied before gRPC starts its threads.
void ApplyMallocFlags(const Flags& f) {
  if (f.malloc_arena_max > 0) mallopt(M_ARENA_MAX, f.malloc_arena_max);
  if (f.malloc_mmap_threshold_kib > 0) mallopt(M_MMAP_THRESHOLD, static_cast<int>(f.malloc_mmap_threshold_kib << 10));
}

void AddFlags(CLI::App& app, Flags* f) {
  app.add_option("--listen", f->listen, "address:port to listen on (port 0 = any free port)")
      ->envname("BINPICK_LISTEN")->capture_default_str();
  app.add_option("--db", f->db_path, "SQLite database file (created and migrated when missing), or "
                 "postgresql://user:password@host:port/database (PostgreSQL: several binpickd share one catalog)")
      ->envname("BINPICK_DB")->capture_default_str();
  app.add_option("--admin-token", f->admin_token, "bearer token with full access")->envname("BINPICK_ADMIN_TOKEN");
  app.add_flag("--insecure-no-auth", f->insecure_no_auth, "accept every call as admin (local debugging only)");
  app.add_option("--log-level", f->log_level, "trace|debug|info|warn|error")
      ->envname("BINPICK_LOG_LEVEL")->capture_default_str();
  app.add_option("--max-message-mib", f->max_message_mib, "largest request/reply, MiB (>= 64 for real clouds)")
      ->envname("BINPICK_MAX_MESSAGE_MIB")->check(CLI::Range(1, 2047))->capture_default_str();
  app.add_option("--max-mesh-mib", f->max_mesh_mib, "largest mesh upload, MiB")->capture_default_str();
  app.add_option("--tls-cert", f->tls_cert, "PEM certificate chain: serve TLS instead of plaintext")
      ->envname("BINPICK_TLS_CERT");
  app.add_option("--tls-key", f->tls_key, "PEM private key for --tls-cert")->envname("BINPICK_TLS_KEY");
  app.add_option("--port-file", f->port_file, "write the bound port to this file once serving");
  app.add_option("--tls-client-ca", f->tls_client_ca, "PEM CA bundle: mutual TLS, client certificates required and "
                 "verified against it (needs --tls-cert/--tls-key)")->envname("BINPICK_TLS_CLIENT_CA");
  app.add_option("--max-threads", f->max_threads, "gRPC resource quota: most threads serving calls")
      ->envname("BINPICK_MAX_THREADS")->check(CLI::Range(4, 4096))->capture_default_str();
  app.add_option("--memory-quota-mib", f->memory_quota_mib, "gRPC resource quota: memory for transport buffers and "
                 "messages in flight, MiB (>= 2 x --max-message-mib)")
      ->envname("BINPICK_MEMORY_QUOTA_MIB")->check(CLI::Range(int64_t{64}, int64_t{1} << 20))->capture_default_str();
  app.add_option("--max-picks-per-cell", f->max_picks_per_cell, "concurrent PlanPicks per cell; more are "
                 "RESOURCE_EXHAUSTED (0 = no limit)")
      ->envname("BINPICK_MAX_PICKS_PER_CELL")->check(CLI::Range(0, 1000))->capture_default_str();
  app.add_option("--max-deadline-s", f->max_deadline_s, "deadline of a call that sets none or a longer one, s "
                 "(0 = none)")->envname("BINPICK_MAX_DEADLINE_S")->check(CLI::Range(0.0, 86400.0))->capture_default_str();
  app.add_option("--retain-days", f->retain_days,
                 "delete pick outcomes and superseded revisions older than this many days (0 = keep)")
      ->envname("BINPICK_RETAIN_DAYS")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--retain-per-cell", f->retain_per_cell, "keep only the newest N pick outcomes per cell (0 = all)")
      ->envname("BINPICK_RETAIN_PER_CELL")->check(CLI::NonNegativeNumber)->capture_default_str();
  AddReplicaFlags(app, f);
  AddHttpFlags(app, f);
  app.add_option("--record", f->record_dir, "record every PlanPicks (request, reply) under DIR/<cell>/ for "
                 "'binpick replay' (docs/replay.md)")->envname("BINPICK_RECORD");
  app.add_option("--record-max-mib", f->record_max_mib, "most MiB of records per cell; the oldest are deleted first")
      ->envname("BINPICK_RECORD_MAX_MIB")->capture_default_str();
  AddMallocFlags(app, f);
  app.add_option("--detection-budget-s", f->detection_budget_s, "3D: the detector's time budget per PlanPicks, s, "
                 "by hand for figures on a loaded machine (0 = the default: at most 2 s, within the call's deadline)")
      ->envname("BINPICK_DETECTION_BUDGET_S")->check(CLI::Range(0.0, 600.0))->capture_default_str();
}

// Plaintext, TLS or mTLS from the PEM files, with `gate` checking tokens before bodies are read; an unreadable
// file is an error naming it (not an empty PEM).
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> Credentials(const Flags& f,
                                                                    const binpick::server::AuthGate* gate) {
  binpick::server::TransportSecurity security;
  const std::pair<const std::string*, std::string*> files[] = {{&f.tls_key, &security.private_key_pem},
                                                                {&f.tls_cert, &security.cert_chain_pem},
                                                                {&f.tls_client_ca, &security.client_ca_pem}};
  const char* names[] = {"--tls-key", "--tls-cert", "--tls-client-ca"};
  for (int i = 0; i < 3; ++i) {
    if (files[i].first->empty()) continue;
    absl::StatusOr<std::string> pem = binpick::ReadFileContents(*files[i].first);
    if (!pem.ok()) return absl::Status(pem.status().code(), absl::StrCat(names[i], ": ", pem.status().message()));
    *files[i].second = *std::move(pem);
  }
  return binpick::server::MakeServerCredentials(security, gate);
}

// The five binpick services over one repository, registered with a builder.
struct Services {
  Services(binpick::store::Store* store, const Flags& f, binpick::server::CallRecorder* call_recorder)
      : auth(store, f.admin_token, f.insecure_no_auth), gate(&auth), limits(Limits(f)),
        rpc(&auth, &limits, &metrics), repo(store, MeshLimits(f)),
        recorder(f.record_picks_per_cell, std::set<std::string>(f.record_cells.begin(), f.record_cells.end())),
        parts(&rpc, &repo), grippers(&rpc, &repo), cells(&rpc, &repo), calibrations(&rpc, &repo),
        picks(&rpc, &repo, &recorder, call_recorder), admin(&rpc, store, f.db_path) {
    repo.set_metrics(&metrics);
    picks.set_detection_budget_s(f.detection_budget_s);
    metrics.registry().AddCollector([this] {
      for (const auto& c : picks.models().counts()) metrics.SetCacheCounts(c.cache, c.lookups - c.builds, c.builds);
    });
  }
  static binpick::MeshImportLimits MeshLimits(const Flags& f) {
    binpick::MeshImportLimits limits;
    limits.max_bytes = f.max_mesh_mib << 20;
    return limits;
  }
  static binpick::server::CallLimitsOptions Limits(const Flags& f) {
    binpick::server::CallLimitsOptions options;
    options.max_plan_picks_per_cell = f.max_picks_per_cell;
    options.max_deadline = std::chrono::milliseconds(static_cast<int64_t>(f.max_deadline_s * 1000));
    return options;
  }
  void RegisterWith(grpc::ServerBuilder* builder) {
    builder->RegisterService(&parts);
    builder->RegisterService(&grippers);
    builder->RegisterService(&cells);
    builder->RegisterService(&calibrations);
    builder->RegisterService(&picks);
    builder->RegisterService(&admin);
  }
  binpick::server::Authenticator auth;
  binpick::server::AuthGate gate;
  binpick::server::CallLimits limits;
  binpick::server::ServerMetrics metrics;
  binpick::server::RpcRunner rpc;
  binpick::server::ResourceRepository repo;
  binpick::server::PickRecorder recorder;
  binpick::server::PartServiceImpl parts;
  binpick::server::GripperServiceImpl grippers;
  binpick::server::CellServiceImpl cells;
  binpick::server::CalibrationServiceImpl calibrations;
  binpick::server::PickServiceImpl picks;
  binpick::server::AdminServiceImpl admin;
};

// Keepalive both ways (a dead client or balancer is noticed; clients' own pings every >= 10 s are allowed) and
// the maximum connection age, after which a client reconnects and its balancer may pick another replica.
void SetConnectionArgs(const Flags& f, grpc::ServerBuilder* builder) {
  const auto ms = [](double s) { return static_cast<int>(s * 1000); };
  if (f.keepalive_s > 0) {
    builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, ms(f.keepalive_s));
    builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 10000);
  }
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder->AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
  builder->AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 0);
  if (f.max_connection_age_s > 0) {
    builder->AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS, ms(f.max_connection_age_s));
    builder->AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS, ms(f.max_deadline_s > 0 ? f.max_deadline_s : 30));
  }
}

// Builds and starts the server (health and reflection on); null when it cannot listen. *port: the bound port.
std::unique_ptr<grpc::Server> StartServer(const Flags& f, std::shared_ptr<grpc::ServerCredentials> credentials,
                                          Services* services, int* port) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(f.listen, std::move(credentials), port);
  builder.SetMaxReceiveMessageSize(f.max_message_mib << 20);
  builder.SetMaxSendMessageSize(f.max_message_mib << 20);
  grpc::ResourceQuota quota("binpickd");
  quota.SetMaxThreads(f.max_threads);
  quota.Resize(static_cast<size_t>(f.memory_quota_mib) << 20);
  builder.SetResourceQuota(quota);
  SetConnectionArgs(f, &builder);
  services->RegisterWith(&builder);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || *port == 0) return nullptr;
  server->GetHealthCheckService()->SetServingStatus(true);
  return server;
}

// Written to a temporary file and renamed, so a reader never sees a partial port.
void WritePortFile(const std::string& path, int port) {
  std::ofstream(path + ".tmp") << port << "\n";
  std::rename((path + ".tmp").c_str(), path.c_str());
}

// SIGTERM/SIGINT: NOT_SERVING at once (balancers and health-checking clients stop sending), new binpick calls are
// refused UNAVAILABLE (clients retry them elsewhere), the calls in flight run until they end or `grace_s` has
// passed; then gRPC's shutdown closes the port and cancels what is left (health Watch streams, which would
// otherwise hold the shutdown for the whole grace, and calls over the grace).
void Drain(grpc::Server* server, binpick::server::ServingHealth* health, binpick::server::RpcRunner* rpc, int signal,
           double grace_s) {
  const auto t_signal = std::chrono::steady_clock::now();
  const auto deadline = t_signal + std::chrono::milliseconds(static_cast<int64_t>(grace_s * 1000));
  spdlog::info("signal={} draining: health NOT_SERVING, no new calls, calls in flight get {} s", signal, grace_s);
  health->Drain();
  rpc->StartDrain();
  while (rpc->in_flight() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const int cut = rpc->in_flight();
  server->Shutdown(std::chrono::system_clock::now());
  spdlog::info("drained in {:.3f} s ({} calls cut at the grace), exiting",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t_signal).count(), cut);
}

// The HTTP console over the services' repository, recorder and metrics; writes --http-port-file.
absl::StatusOr<std::unique_ptr<binpick::server::WebConsole>> StartWebConsole(const Flags& f, Services* services) {
  binpick::server::WebConsoleOptions options;
  options.listen = f.http_listen;
  options.threads = f.http_threads;
  binpick::server::WebConsoleSources sources;
  sources.repo = &services->repo;
  sources.recorder = &services->recorder;
  sources.metrics = &services->metrics;
  absl::StatusOr<std::unique_ptr<binpick::server::WebConsole>> console =
      binpick::server::WebConsole::Start(options, &services->auth, sources, &services->metrics.registry());
  if (!console.ok()) return console.status();
  spdlog::info("http console listen={} port={} threads={} record_picks_per_cell={} record_cells={}", f.http_listen,
               (*console)->port(), f.http_threads, f.record_picks_per_cell,
               f.record_cells.empty() ? std::string("all") : absl::StrJoin(f.record_cells, ","));
  if (!f.http_port_file.empty()) WritePortFile(f.http_port_file, (*console)->port());
  return console;
}

// --record: the PlanPicks recorder, or null without the flag.
absl::StatusOr<std::unique_ptr<binpick::server::CallRecorder>> OpenRecorder(const Flags& f) {
  if (f.record_dir.empty()) return std::unique_ptr<binpick::server::CallRecorder>();
  binpick::server::CallRecorderOptions options;
  options.dir = f.record_dir;
  options.max_bytes_per_cell = f.record_max_mib << 20;
  absl::StatusOr<std::unique_ptr<binpick::server::CallRecorder>> recorder = binpick::server::CallRecorder::Open(options);
  if (recorder.ok()) spdlog::info("recording PlanPicks dir={} max_mib_per_cell={}", f.record_dir, f.record_max_mib);
  return recorder;
}

int Fail(const std::string& message) {
  std::fprintf(stderr, "binpickd: %s\n", message.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"binpickd: binpick vision server (gRPC)"};
  Flags flags;
  AddFlags(app, &flags);
  CLI11_PARSE(app, argc, argv);
  ApplyMallocFlags(flags);

  spdlog::set_level(spdlog::level::from_str(flags.log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %l %v", spdlog::pattern_time_type::utc);
  if (flags.admin_token.empty() && !flags.insecure_no_auth) {
    spdlog::warn("no --admin-token: only cell tokens are accepted, nobody can create resources");
  }
  if (flags.insecure_no_auth) spdlog::warn("--insecure-no-auth: every caller is admin; never use this on a network");
  if (flags.tls_cert.empty() != flags.tls_key.empty()) return Fail("--tls-cert and --tls-key go together");
  absl::StatusOr<std::vector<std::string>> warnings =
      binpick::server::CheckListenPolicy(flags.listen, flags.tls_cert.empty(), flags.insecure_no_auth);
  if (!warnings.ok()) return Fail(std::string(warnings.status().message()));
  for (const std::string& warning : *warnings) spdlog::warn("{}", warning);

  binpick::store::StoreOptions store_options;
  store_options.path = flags.db_path;
  store_options.retain_days = flags.retain_days;
  store_options.retain_per_cell = flags.retain_per_cell;
  absl::StatusOr<std::unique_ptr<binpick::store::Store>> store = binpick::store::Store::Open(store_options);
  if (!store.ok()) return Fail(std::string(store.status().message()));
  spdlog::info("database path={} schema_version={}", binpick::store::DatabaseForLog(flags.db_path),
               (*store)->schema_version());
  if (absl::StatusOr<binpick::store::PruneCounts> pruned = (*store)->Prune(); pruned.ok()) {
    spdlog::info("retention days={} per_cell={}: deleted outcomes={} history={}", flags.retain_days,
                 flags.retain_per_cell, pruned->outcomes, pruned->history);
  } else {
    spdlog::warn("retention not applied at start: {}", std::string(pruned.status().message()));
  }
  absl::StatusOr<std::unique_ptr<binpick::server::CallRecorder>> call_recorder = OpenRecorder(flags);
  if (!call_recorder.ok()) return Fail(std::string(call_recorder.status().message()));
  Services services(store->get(), flags, call_recorder->get());
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      Credentials(flags, flags.insecure_no_auth ? nullptr : &services.gate);
  if (!credentials.ok()) return Fail(std::string(credentials.status().message()));

  // Block SIGINT/SIGTERM before gRPC starts its threads, so only sigwait below sees them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  const MallocTrimmer trimmer(flags.malloc_trim_s);  // after the mask: its thread must not take SIGTERM

  int port = 0;
  std::unique_ptr<grpc::Server> server = StartServer(flags, *std::move(credentials), &services, &port);
  if (server == nullptr) return Fail("cannot listen on " + flags.listen + " (address in use or invalid)");
  spdlog::info("serving listen={} port={} tls={} mtls={} max_message_mib={} max_threads={} memory_quota_mib={} "
               "max_picks_per_cell={} max_deadline_s={}", flags.listen, port, !flags.tls_cert.empty(),
               !flags.tls_client_ca.empty(), flags.max_message_mib, flags.max_threads, flags.memory_quota_mib,
               flags.max_picks_per_cell, flags.max_deadline_s);
  std::unique_ptr<binpick::server::WebConsole> console;
  if (!flags.http_listen.empty()) {
    absl::StatusOr<std::unique_ptr<binpick::server::WebConsole>> started = StartWebConsole(flags, &services);
    if (!started.ok()) {
      server->Shutdown();
      return Fail(std::string(started.status().message()));
    }
    console = *std::move(started);
  }
  if (!flags.port_file.empty()) WritePortFile(flags.port_file, port);

  binpick::server::ServingHealthOptions health_options;
  health_options.period = std::chrono::milliseconds(static_cast<int64_t>(flags.health_probe_s * 1000));
  health_options.stale_after = health_options.period * 5 / 2;
  binpick::server::ServingHealth health(server->GetHealthCheckService(), [&store] {
    return (*store)->List("parts", "", 1, "").status();
  }, health_options);
  int received = 0;
  sigwait(&signals, &received);
  Drain(server.get(), &health, &services.rpc, received, flags.drain_grace_s);
  return 0;
}
