// binpick-load: N simulated cells against a real binpickd (started here on loopback with a temporary database),
// each a loop of 2D picks (a synthetic belt image), 3D picks (a synthetic bin depth image) and catalog reads with
// its own cell token; optionally one hostile client beside them sending bombs and oversize messages.
// Prints per call kind: count, errors, p50, p99; per gRPC method and status code the calls made in the timed
// phases; binpickd's RSS after warm-up and at the end.
//   build/bin/binpick-load --cells 16 --duration-s 600                 # the plant load, 0 errors expected
//   build/bin/binpick-load --cells 16 --duration-s 300 --compare       # same load without, then with, the bomber
//   build/bin/binpick-load --replicas 3 --only 3d --cells 6 --duration-s 60   # 3 binpickd on one database, the
//       cells balancing over them (round robin); prints picks/s and the replicas' CPU-s per pick
//   build/bin/binpick-load --cells 2 --duration-s 3 --warmup-s 0 --metrics-out m.txt   # binpickd with its HTTP
//       console: /metrics scraped right before the timed phases (m.txt.before) and after them (m.txt)
//   build/bin/binpick-load --db sqlite,postgresql --replicas 1,2,3 --only 3d --cells 6 --duration-s 40
//       # the throughput table: one run per backend and replica count, each on a fresh database (PostgreSQL: a
//       # throw-away server started here with initdb + pg_ctl, fsync on, as tests/server/postgres_fixture does),
//       # side by side: picks/s, the replicas' and PostgreSQL's CPU-s per pick, the load average
// Exit code: 0 when no cell call failed and every bomb was refused (and, with --max-p99-ratio R, no kind's p99
// with the bomber exceeded R times its p99 without); 1 otherwise.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "engine/common/percentile.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/http_get.h"
#include "tests/e2e/plant_fixture.h"
#include "tests/e2e/process_memory.h"
#include "tests/engine/common/hostile_input.h"
#include "tests/server/postgres_fixture.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;
using Clock = std::chrono::steady_clock;

struct LoadOptions {
  int cells = 16;
  double duration_s = 600;
  bool bomber = false;
  bool compare = false;
  double max_p99_ratio = 0;  // 0 = report only
  double warmup_s = 30;       // all cells, not timed: RSS is measured from the end of it
  double rss_every_s = 60;    // binpickd's RSS printed this often during a phase
  std::string binpickd_flags;  // extra flags, space separated
  // binpickd processes on the one database (cells use the list of all of them); several counts, or several
  // backends below: one throughput run for each (the table).
  std::vector<int> replicas = {1};
  std::vector<std::string> dbs = {"sqlite"};  // "sqlite" (a file) or "postgresql" (a throw-away server)
  std::string only;            // "2d" or "3d": cells send only that pick (no catalog reads); "" = the mix
  std::string metrics_out;     // "": no HTTP console; else /metrics after the timed phases (and FILE.before)
};

// Set-up must work; a failure ends the run (exit 2) with its message.
void Require(const absl::Status& status) {
  if (status.ok()) return;
  std::fprintf(stderr, "binpick-load: set-up failed: %s\n", std::string(status.message()).c_str());
  std::exit(2);
}
template <typename T>
T Require(absl::StatusOr<T> value) {
  Require(value.status());
  return *std::move(value);
}

// Latencies (ms) and failures per call kind, and the calls per gRPC method and status code, shared by the cell
// threads.
class Recorder {
 public:
  // `method`: the short gRPC method name ("PlanPicks"), as binpickd's metrics label it.
  void Add(const std::string& kind, const std::string& method, double ms, const grpc::Status& status) {
    std::lock_guard<std::mutex> lock(mu_);
    ++calls_[{method, absl::StatusCodeToString(static_cast<absl::StatusCode>(status.error_code()))}];
    Kind& k = kinds_[kind];
    k.ms.push_back(ms);
    if (!status.ok()) {
      ++k.errors;
      if (k.errors <= 3) std::fprintf(stderr, "%s failed: %d %s\n", kind.c_str(), status.error_code(),
                                      status.error_message().c_str());
    }
  }
  struct Kind {
    std::vector<double> ms;
    int64_t errors = 0;
  };
  std::map<std::string, Kind> kinds() const {
    std::lock_guard<std::mutex> lock(mu_);
    return kinds_;
  }
  using MethodCalls = std::map<std::pair<std::string, std::string>, int64_t>;  // (method, code) -> calls
  MethodCalls calls() const {
    std::lock_guard<std::mutex> lock(mu_);
    return calls_;
  }

 private:
  mutable std::mutex mu_;
  std::map<std::string, Kind> kinds_;
  MethodCalls calls_;
};

template <typename F>
void Timed(Recorder* rec, const std::string& kind, const std::string& method, F call) {
  const auto start = Clock::now();
  const grpc::Status s = call();
  rec->Add(kind, method, std::chrono::duration<double, std::milli>(Clock::now() - start).count(), s);
}

// One simulated cell: 2D pick, catalog read, 3D pick, catalog read, ... until `end` (with `only`: that pick alone),
// against `address` (one replica or the list of all).
void CellLoop(const std::string& address, const std::string& only, const PlantInputs& in, int index,
              const std::string& token, Clock::time_point end, Recorder* rec) {
  client::ClientOptions options;
  options.address = address;
  options.token = token;
  options.timeout = std::chrono::seconds(20);
  client::Client c(options);
  const std::string cell = "cells/cell-" + std::to_string(index);
  const v1::PlanPicksRequest pick2d = PlantPickRequest(in, cell, false), pick3d = PlantPickRequest(in, cell, true);
  for (int64_t i = index; Clock::now() < end; ++i) {
    switch (only == "2d" ? 0 : only == "3d" ? 2 : i % 4) {
      case 0: Timed(rec, "pick_2d", "PlanPicks", [&] { v1::PlanPicksResponse r; return c.picks().PlanPicks(c.NewContext().get(), pick2d, &r); }); break;
      case 2: Timed(rec, "pick_3d", "PlanPicks", [&] { v1::PlanPicksResponse r; return c.picks().PlanPicks(c.NewContext().get(), pick3d, &r); }); break;
      case 1: Timed(rec, "catalog", "ListParts", [&] { v1::ListPartsRequest q; q.set_page_size(10); v1::ListPartsResponse r; return c.parts().ListParts(c.NewContext().get(), q, &r); }); break;
      default: Timed(rec, "catalog", "GetCell", [&] { v1::GetCellRequest q; q.set_name(cell); v1::Cell r; return c.cells().GetCell(c.NewContext().get(), q, &r); }); break;
    }
  }
}

// One unary call of a pre-serialized request (so the bomber does not spend this machine's CPU serializing 300 MiB
// per call: the cells' latencies then measure the server, not the client).
grpc::Status CallSerialized(grpc::GenericStub* stub, const std::string& path, const grpc::ByteBuffer& request,
                            const std::string& token) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
  grpc::CompletionQueue cq;
  grpc::ByteBuffer response;
  grpc::Status status;
  auto call = stub->PrepareUnaryCall(&context, path, request, &cq);
  call->StartCall();
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  cq.Next(&tag, &ok);
  return status;
}

grpc::ByteBuffer Serialized(const v1::PlanPicksRequest& request) {
  const std::string bytes = request.SerializeAsString();
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

// What the hostile client sends: with its own cell token a 2 MB PNG declaring 32768 x 32768 px (camera and depth)
// and a 300 MiB message (over the server's 256 MiB limit); without a token a 200 MiB one. Made once, before the
// timed phases.
struct Bomb {
  std::string kind;
  grpc::ByteBuffer request;
  std::string token;
};

std::vector<Bomb> MakeBombs(const std::string& token) {
  v1::PlanPicksRequest png_bomb, depth_bomb, oversize, unauthenticated;
  png_bomb.set_cell("cells/bomber");
  png_bomb.mutable_image()->set_data(ZeroPng(32768, 32768, 8));
  depth_bomb.set_cell("cells/bomber");
  depth_bomb.mutable_depth_image()->set_data(ZeroPng(32768, 32768, 16));
  depth_bomb.mutable_depth_image()->set_fx_px(500);
  depth_bomb.mutable_depth_image()->set_fy_px(500);
  depth_bomb.mutable_depth_image()->set_depth_scale_m(1e-4);
  oversize.set_cell("cells/bomber");
  oversize.mutable_image()->mutable_data()->assign(size_t{300} << 20, '\0');
  unauthenticated.set_cell("cells/bomber");
  unauthenticated.mutable_image()->mutable_data()->assign(size_t{200} << 20, '\0');
  return {{"bomb_png", Serialized(png_bomb), token},
          {"bomb_depth", Serialized(depth_bomb), token},
          {"bomb_oversize", Serialized(oversize), token},
          {"bomb_unauthenticated", Serialized(unauthenticated), ""}};
}

// The hostile client's loop: every answer must be a refusal.
void BomberLoop(const BinpickdProcess& server, const std::vector<Bomb>& bombs, Clock::time_point end,
                Recorder* rec) {
  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(512 << 20);
  grpc::GenericStub stub(grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), args));
  for (size_t i = 0; Clock::now() < end; ++i) {
    const Bomb& bomb = bombs[i % bombs.size()];
    Timed(rec, bomb.kind, "PlanPicks", [&] {
      const grpc::Status s = CallSerialized(&stub, "/binpick.v1.PickService/PlanPicks", bomb.request, bomb.token);
      // A refusal is the expected answer; anything accepted, or a server that stopped answering, is a failure.
      const bool refused = !s.ok() && s.error_code() != grpc::StatusCode::UNAVAILABLE &&
                           s.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED;
      return refused ? grpc::Status::OK
                     : grpc::Status(grpc::StatusCode::INTERNAL,
                                    "bomb not refused: code " + std::to_string(s.error_code()) + " " +
                                        s.error_message());
    });
  }
}

// binpickd's console port (its /metrics), read from the port file binpickd writes; 0 when it has none.
int HttpPort(const std::string& port_file) {
  std::ifstream in(port_file);
  int port = 0;
  return in >> port ? port : 0;
}

// The value of one series of binpickd's /metrics ("binpick_process_heap_bytes{kind=\"in_use\"}"), or -1.
double MetricValue(const std::string& metrics, const std::string& series) {
  const size_t at = metrics.find("\n" + series + " ");
  return at == std::string::npos ? -1 : std::atof(metrics.c_str() + at + series.size() + 2);
}

// Prints binpickd's RSS every `every_s` until `end` (so growth can be told from a working set that levels off), and
// beside it glibc's heap from /metrics: bytes in use (a leak grows them) and free in the arenas (allocator growth).
void SampleRss(const BinpickdProcess& server, int http_port, Clock::time_point start, Clock::time_point end,
               double every_s) {
  if (every_s <= 0) return;
  const auto step = std::chrono::milliseconds(static_cast<int64_t>(every_s * 1000));
  for (auto next = start + step; next < end; next += step) {
    std::this_thread::sleep_until(next);
    const std::string metrics = http_port > 0 ? HttpGet(http_port, "/metrics", kAdminToken).body : "";
    std::printf("  t=%5.0f s binpickd RSS %lld KiB, heap in use %.0f KiB, free in arenas %.0f KiB, mmapped %.0f KiB\n",
                std::chrono::duration<double>(Clock::now() - start).count(),
                static_cast<long long>(ProcessStatusKib(server.pid(), "VmRSS:")),
                MetricValue(metrics, "binpick_process_heap_bytes{kind=\"in_use\"}") / 1024,
                MetricValue(metrics, "binpick_process_heap_bytes{kind=\"free\"}") / 1024,
                MetricValue(metrics, "binpick_process_heap_bytes{kind=\"mmapped\"}") / 1024);
    std::fflush(stdout);
  }
}

// The cells' target: the first replica, or the comma list of every replica.
struct Front {
  std::string address;
  std::string only;
  int http_port = 0;  // the first replica's console (/metrics)
};

std::map<std::string, Recorder::Kind> RunPhase(const BinpickdProcess& server, const Front& front,
                                               const PlantInputs& in, const std::vector<std::string>& tokens,
                                               const std::vector<Bomb>* bombs, double seconds,
                                               double rss_every_s = 0, Recorder::MethodCalls* calls = nullptr) {
  Recorder rec;
  const Clock::time_point start = Clock::now();
  const Clock::time_point end = start + std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
  std::vector<std::thread> threads;
  for (size_t i = 0; i < tokens.size(); ++i) {
    threads.emplace_back([&, i] { CellLoop(front.address, front.only, in, static_cast<int>(i), tokens[i], end, &rec); });
  }
  if (bombs != nullptr) threads.emplace_back([&] { BomberLoop(server, *bombs, end, &rec); });
  threads.emplace_back([&] { SampleRss(server, front.http_port, start, end, rss_every_s); });
  for (std::thread& t : threads) t.join();
  if (calls != nullptr) {
    for (const auto& [key, n] : rec.calls()) (*calls)[key] += n;
  }
  return rec.kinds();
}

// One call of each kind by the first cell: models built and caches filled before anything is timed.
void WarmUp(const BinpickdProcess& server, const PlantInputs& in, const std::string& token) {
  client::Client c = server.NewClient(token);
  for (bool three_d : {false, true}) {
    v1::PlanPicksResponse r;
    Require(FromGrpc(c.picks().PlanPicks(c.NewContext().get(), PlantPickRequest(in, "cells/cell-0", three_d), &r),
                     "warm-up PlanPicks"));
  }
}

void PrintPhase(const char* title, std::map<std::string, Recorder::Kind> kinds) {
  std::printf("%s\n  %-22s %8s %7s %9s %9s\n", title, "kind", "calls", "errors", "p50 ms", "p99 ms");
  for (auto& [kind, k] : kinds) {
    std::printf("  %-22s %8zu %7lld %9.1f %9.1f\n", kind.c_str(), k.ms.size(), static_cast<long long>(k.errors),
                Percentile(k.ms, 0.5), Percentile(k.ms, 0.99));
  }
}

int64_t Errors(const std::map<std::string, Recorder::Kind>& kinds) {
  int64_t n = 0;
  for (const auto& [kind, k] : kinds) n += k.errors;
  return n;
}

// Largest p99(with bomber) / p99(without) over the cells' call kinds.
double WorstP99Ratio(std::map<std::string, Recorder::Kind> quiet, std::map<std::string, Recorder::Kind> bombed) {
  double worst = 0;
  for (auto& [kind, k] : quiet) {
    if (kind.rfind("bomb", 0) == 0 || bombed[kind].ms.empty() || k.ms.empty()) continue;
    const double ratio = Percentile(bombed[kind].ms, 0.99) / std::max(1e-3, Percentile(k.ms, 0.99));
    std::printf("  p99 %-10s without %8.1f ms, with bomber %8.1f ms: x%.2f\n", kind.c_str(), Percentile(k.ms, 0.99),
                Percentile(bombed[kind].ms, 0.99), ratio);
    worst = std::max(worst, ratio);
  }
  return worst;
}

std::vector<std::string> SplitFlags(const std::string& flags) {
  std::vector<std::string> out;
  std::istringstream in(flags);
  for (std::string f; in >> f;) out.push_back(f);
  return out;
}

// binpickd's flags: --binpickd-flags, and with --metrics-out its HTTP console on a free loopback port (the port
// written into `dir`).
std::vector<std::string> BinpickdFlags(const LoadOptions& o, const TempDir& dir) {
  std::vector<std::string> flags = SplitFlags(o.binpickd_flags);
  // The console: for --metrics-out, and for the heap figures beside the RSS samples (--rss-every-s).
  if (!o.metrics_out.empty() || o.rss_every_s > 0) {
    for (const std::string& f : {std::string("--http-listen"), std::string("127.0.0.1:0"),
                                 std::string("--http-port-file"), dir.file("http.port")}) {
      flags.push_back(f);
    }
  }
  return flags;
}

// GET /metrics of the binpickd started with BinpickdFlags (admin token) into `path`; a set-up failure when it
// does not answer 200.
void ScrapeMetrics(const TempDir& dir, const std::string& path) {
  int port = 0;
  std::ifstream(dir.file("http.port")) >> port;
  const HttpResponse r = HttpGet(port, "/metrics", kAdminToken);
  if (r.status != 200) Require(absl::InternalError("GET /metrics answered " + std::to_string(r.status)));
  std::ofstream(path, std::ios::binary) << r.body;
}

// The calls of the timed phases per gRPC method and status code, one "  calls METHOD CODE N" line each (what
// binpick_grpc_requests_total{method,code} must have grown by).
void PrintMethodCalls(const Recorder::MethodCalls& calls) {
  std::printf("calls by method and code in the timed phases:\n");
  for (const auto& [key, n] : calls) {
    std::printf("  calls %s %s %lld\n", key.first.c_str(), key.second.c_str(), static_cast<long long>(n));
  }
}

// utime + stime of a process, seconds.
double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(in, line);
  std::istringstream fields(line.substr(line.rfind(')') + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; fields >> field && i <= 15; ++i) {
    if (i >= 14) ticks += std::stod(field);
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// utime + stime of the PostgreSQL server whose data directory is `data_dir` (the postmaster and every process it
// started: the replicas' backends, the writer, the WAL writer...), seconds; 0 without a server.
double PostgresCpuSeconds(const std::string& data_dir) {
  std::ifstream pid_file(data_dir + "/postmaster.pid");
  pid_t postmaster = 0;
  if (!(pid_file >> postmaster)) return 0;
  double s = CpuSeconds(postmaster);
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    std::getline(stat, line);
    std::istringstream fields(line.substr(line.rfind(')') + 2));
    std::string state;
    pid_t ppid = 0;
    if (fields >> state >> ppid && ppid == postmaster) s += CpuSeconds(std::stoi(name));
  }
  return s;
}

int64_t SuccessfulPicks(const std::map<std::string, Recorder::Kind>& kinds) {
  int64_t picks = 0;
  for (const auto& [kind, k] : kinds) {
    if (kind.rfind("pick_", 0) == 0) picks += static_cast<int64_t>(k.ms.size()) - k.errors;
  }
  return picks;
}

// Picks per second and the replicas' CPU seconds per pick of a phase (--replicas): what sizes a cluster.
void PrintThroughput(const std::map<std::string, Recorder::Kind>& kinds, double seconds, double cpu_s, int replicas) {
  const int64_t picks = SuccessfulPicks(kinds);
  std::printf("throughput: %d replicas, %lld picks in %.0f s = %.2f picks/s; replicas' CPU %.1f s = %.3f CPU-s per "
              "pick\n", replicas, static_cast<long long>(picks), seconds, picks / seconds, cpu_s,
              cpu_s / std::max<int64_t>(1, picks));
}

// The replicas of one run on one fresh database: the first creates and migrates it, then the others open it.
struct Deployment {
  std::vector<std::unique_ptr<BinpickdProcess>> replicas;

  const BinpickdProcess& first() const { return *replicas.front(); }
  // The comma list of every replica (the cells balance over it with round robin).
  std::string ListAddress() const {
    std::string list;
    for (const auto& r : replicas) list += (list.empty() ? "" : ",") + r->address();
    return list;
  }
  double CpuS() const {
    double s = 0;
    for (const auto& r : replicas) s += CpuSeconds(r->pid());
    return s;
  }
};

// `n` replicas on `db`, the first with `first_flags`, the others with `flags`; nullptr (with the failing replica's
// log printed) when one does not start.
std::unique_ptr<Deployment> Deploy(const std::string& db, int n, const std::vector<std::string>& first_flags,
                                   const std::vector<std::string>& flags) {
  auto d = std::make_unique<Deployment>();
  for (int r = 0; r < n; ++r) {
    d->replicas.push_back(std::make_unique<BinpickdProcess>(db, r == 0 ? first_flags : flags));
    if (!d->replicas.back()->ok()) {
      std::fprintf(stderr, "binpickd did not start:\n%s\n", d->replicas.back()->log().c_str());
      return nullptr;
    }
  }
  return d;
}

// A new database for `backend`: a SQLite file in `dir`, or a new database on this run's PostgreSQL server (started
// on first use with fsync on, as in production; stopped when the run ends).
std::string NewDatabase(const std::string& backend, const TempDir& dir, std::unique_ptr<PostgresServer>* pg) {
  static int count = 0;
  if (backend == "sqlite") return dir.file("load-" + std::to_string(count++) + ".db");
  if (*pg == nullptr) *pg = Require(PostgresServer::Start(/*fsync=*/true));
  return Require((*pg)->CreateDatabase());
}

// The plant catalog, the cells (each with its token) and the bomber's cell, through the first replica.
struct Plant {
  std::vector<std::string> tokens;
  std::string bomber_token;
};
Plant CreatePlant(const Deployment& d, const PlantInputs& in, int cells) {
  client::Client admin = d.first().NewClient();
  Require(CreatePlantCatalog(admin));
  Plant plant;
  for (int i = 0; i < cells; ++i) plant.tokens.push_back(Require(CreatePlantCell(admin, in, "cell-" + std::to_string(i))));
  plant.bomber_token = Require(CreatePlantCell(admin, in, "bomber"));
  return plant;
}

double LoadAverage1Min() {
  std::ifstream in("/proc/loadavg");
  double load = -1;
  in >> load;
  return load;
}

// One line of the throughput table.
struct ThroughputRow {
  std::string backend;
  int replicas = 0;
  int64_t picks = 0, errors = 0;
  double picks_per_s = 0, replicas_cpu_s = 0, postgres_cpu_s = 0, load_average = 0, p50_ms = 0, p99_ms = 0;
};

void PrintRow(const ThroughputRow& r) {
  const double per_pick = 1.0 / std::max<int64_t>(1, r.picks);
  std::printf("  %-10s %8d %7lld %7lld %8.2f %12.3f %12.4f %12.3f %8.0f %8.0f %6.1f\n", r.backend.c_str(), r.replicas,
              static_cast<long long>(r.picks), static_cast<long long>(r.errors), r.picks_per_s,
              r.replicas_cpu_s * per_pick, r.postgres_cpu_s * per_pick,
              (r.replicas_cpu_s + r.postgres_cpu_s) * per_pick, r.p50_ms, r.p99_ms, r.load_average);
}

void PrintRowHeader() {
  std::printf("  %-10s %8s %7s %7s %8s %12s %12s %12s %8s %8s %6s\n", "backend", "replicas", "picks", "errors",
              "picks/s", "CPU-s/pick", "db CPU-s/pk", "total/pick", "p50 ms", "p99 ms", "load");
}

// One run of the table: a fresh database, `n` replicas, the plant, the warm-up, then the timed phase.
ThroughputRow MeasureThroughput(const LoadOptions& o, const std::string& backend, int n, const PlantInputs& in,
                                const TempDir& dir, std::unique_ptr<PostgresServer>* pg) {
  const std::vector<std::string> flags = SplitFlags(o.binpickd_flags);
  std::unique_ptr<Deployment> d = Deploy(NewDatabase(backend, dir, pg), n, flags, flags);
  if (d == nullptr) std::exit(2);
  const Plant plant = CreatePlant(*d, in, o.cells);
  const Front front{d->ListAddress(), o.only};
  WarmUp(d->first(), in, plant.tokens[0]);
  RunPhase(d->first(), front, in, plant.tokens, nullptr, o.warmup_s);
  const std::string pg_data = *pg != nullptr && backend != "sqlite" ? (*pg)->dir() + "/data" : "";
  ThroughputRow row{backend, n};
  row.load_average = LoadAverage1Min();
  const double cpu_before = d->CpuS(), pg_before = PostgresCpuSeconds(pg_data);
  std::map<std::string, Recorder::Kind> kinds = RunPhase(d->first(), front, in, plant.tokens, nullptr, o.duration_s);
  row.replicas_cpu_s = d->CpuS() - cpu_before;
  row.postgres_cpu_s = PostgresCpuSeconds(pg_data) - pg_before;
  row.picks = SuccessfulPicks(kinds);
  row.errors = Errors(kinds);
  row.picks_per_s = row.picks / o.duration_s;
  std::vector<double> ms;
  for (auto& [kind, k] : kinds) {
    if (kind.rfind("pick_", 0) == 0) ms.insert(ms.end(), k.ms.begin(), k.ms.end());
  }
  row.p50_ms = Percentile(ms, 0.5);
  row.p99_ms = Percentile(ms, 0.99);
  return row;
}

// --db and --replicas with more than one value: every backend with every replica count, one after the other, each
// row printed as it is measured, then the whole table.
int ThroughputTableMain(const LoadOptions& o) {
  TempDir dir;
  std::unique_ptr<PostgresServer> pg;
  const PlantInputs in = RenderPlantInputs();
  std::printf("binpick-load: throughput table, %d cells, %s picks, %.0f s warm-up + %.0f s timed per run, %u cores\n",
              o.cells, o.only.empty() ? "mixed" : o.only.c_str(), o.warmup_s, o.duration_s,
              std::thread::hardware_concurrency());
  PrintRowHeader();
  std::vector<ThroughputRow> rows;
  for (const std::string& backend : o.dbs) {
    for (const int n : o.replicas) {
      rows.push_back(MeasureThroughput(o, backend, n, in, dir, &pg));
      PrintRow(rows.back());
    }
  }
  std::printf("throughput table (CPU-s/pick: the replicas' CPU per successful pick; db: PostgreSQL's server processes; "
              "load: 1-min load average at the start of the timed phase):\n");
  PrintRowHeader();
  int64_t errors = 0;
  for (const ThroughputRow& r : rows) {
    PrintRow(r);
    errors += r.errors;
  }
  std::printf("%s\n", errors == 0 ? "PASS" : "FAIL");
  return errors == 0 ? 0 : 1;
}

int Main(const LoadOptions& o) {
  if (o.dbs.size() > 1 || o.replicas.size() > 1) return ThroughputTableMain(o);
  TempDir dir;
  if (!o.metrics_out.empty() && o.replicas.front() != 1) {
    std::fprintf(stderr, "binpick-load: --metrics-out scrapes one binpickd: use it with --replicas 1\n");
    return 2;
  }
  std::unique_ptr<PostgresServer> pg;
  std::unique_ptr<Deployment> d = Deploy(NewDatabase(o.dbs.front(), dir, &pg), o.replicas.front(),
                                         BinpickdFlags(o, dir), SplitFlags(o.binpickd_flags));
  if (d == nullptr) return 2;
  const BinpickdProcess& server = d->first();
  const Front front{d->ListAddress(), o.only, HttpPort(dir.file("http.port"))};
  const PlantInputs in = RenderPlantInputs();
  const Plant plant = CreatePlant(*d, in, o.cells);
  const std::vector<std::string>& tokens = plant.tokens;
  WarmUp(server, in, tokens[0]);
  RunPhase(server, front, in, tokens, nullptr, o.warmup_s);  // every cell's working set allocated before RSS is taken
  const std::vector<Bomb> bombs = o.compare || o.bomber ? MakeBombs(plant.bomber_token) : std::vector<Bomb>{};
  const int64_t rss_start = ProcessStatusKib(server.pid(), "VmRSS:");
  std::printf("binpick-load: %d cells, %.0f s%s, binpickd pid %d, RSS after %.0f s of warm-up %lld KiB\n", o.cells,
              o.duration_s, o.compare ? " per phase (without, then with the bomber)" : (o.bomber ? " + bomber" : ""),
              server.pid(), o.warmup_s, static_cast<long long>(rss_start));
  std::map<std::string, Recorder::Kind> quiet, bombed;
  Recorder::MethodCalls calls;
  if (!o.metrics_out.empty()) ScrapeMetrics(dir, o.metrics_out + ".before");
  int64_t rss_quiet = rss_start;
  if (o.compare || !o.bomber) {
    const double cpu_before = d->CpuS();
    quiet = RunPhase(server, front, in, tokens, nullptr, o.duration_s, o.rss_every_s, &calls);
    const double cpu_s = d->CpuS() - cpu_before;
    rss_quiet = ProcessStatusKib(server.pid(), "VmRSS:");
    PrintPhase("cells alone:", quiet);
    PrintThroughput(quiet, o.duration_s, cpu_s, o.replicas.front());
    std::printf("binpickd RSS after the cells alone: %lld KiB (%+.1f %% since warm-up)\n",
                static_cast<long long>(rss_quiet), 100.0 * (rss_quiet - rss_start) / std::max<int64_t>(1, rss_start));
  }
  if (o.compare || o.bomber) {
    bombed = RunPhase(server, front, in, tokens, &bombs, o.duration_s, o.rss_every_s, &calls);
    const int64_t rss_bombed = ProcessStatusKib(server.pid(), "VmRSS:");
    PrintPhase("cells + bomber:", bombed);
    std::printf("binpickd RSS after the phase with the bomber: %lld KiB (%+.1f %% since warm-up)\n",
                static_cast<long long>(rss_bombed), 100.0 * (rss_bombed - rss_start) / std::max<int64_t>(1, rss_start));
  }
  PrintMethodCalls(calls);
  if (!o.metrics_out.empty()) ScrapeMetrics(dir, o.metrics_out);
  std::printf("binpickd peak RSS: %lld KiB\n", static_cast<long long>(ProcessStatusKib(server.pid(), "VmHWM:")));
  bool ok = Errors(quiet) == 0 && Errors(bombed) == 0;
  if (o.compare) {
    const double worst = WorstP99Ratio(quiet, bombed);
    if (o.max_p99_ratio > 0 && worst > o.max_p99_ratio) ok = false;
  }
  std::printf("%s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace binpick::testing

int main(int argc, char** argv) {
  CLI::App app{"binpick-load: simulated cells against a real binpickd"};
  binpick::testing::LoadOptions o;
  app.add_option("--cells", o.cells, "simulated cells, each with its own token")->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--duration-s", o.duration_s, "seconds of load (per phase with --compare)")->capture_default_str();
  app.add_flag("--bomber", o.bomber, "one more client sending bombs and oversize messages");
  app.add_flag("--compare", o.compare, "run without, then with, the bomber and compare the cells' p99");
  app.add_option("--max-p99-ratio", o.max_p99_ratio, "with --compare: fail when a p99 grows more than this");
  app.add_option("--warmup-s", o.warmup_s, "seconds of untimed load by all cells before RSS is taken")
      ->capture_default_str();
  app.add_option("--rss-every-s", o.rss_every_s, "print binpickd's RSS this often (0 = never)")->capture_default_str();
  app.add_option("--binpickd-flags", o.binpickd_flags, "extra binpickd flags, space separated");
  app.add_option("--replicas", o.replicas,
                 "binpickd processes on one database; the cells balance over all of them (a list, e.g. 1,2,3: one "
                 "throughput run per count)")
      ->delimiter(',')->check(CLI::Range(1, 16));
  app.add_option("--db", o.dbs,
                 "the database: sqlite (a file) or postgresql (a throw-away PostgreSQL 15 started here: initdb + "
                 "pg_ctl, as root as the postgres user); both, e.g. sqlite,postgresql: the table side by side")
      ->delimiter(',')->check(CLI::IsMember({"sqlite", "postgresql"}));
  app.add_option("--only", o.only, "cells send only this pick: 2d or 3d (default: 2D, catalog, 3D, catalog)")
      ->check(CLI::IsMember({"2d", "3d"}));
  app.add_option("--metrics-out", o.metrics_out, "start binpickd with its HTTP console and write its /metrics "
                 "right before the timed phases (FILE.before) and after them (FILE)");
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines as they come
  return binpick::testing::Main(o);
}
