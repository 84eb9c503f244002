// binpick-load: N simulated cells against a real binpickd (started here on loopback with a temporary database),
// each a loop of 2D picks (a synthetic belt image), 3D picks (a synthetic bin depth image) and catalog reads with
// its own cell token; optionally one hostile client beside them sending bombs and oversize messages.
// Prints per call kind: count, errors, p50, p99; binpickd's RSS after warm-up and at the end.
//   build/bin/binpick-load --cells 16 --duration-s 600                 # the plant load, 0 errors expected
//   build/bin/binpick-load --cells 16 --duration-s 300 --compare       # same load without, then with, the bomber
//   build/bin/binpick-load --replicas 3 --only 3d --cells 6 --duration-s 60   # 3 binpickd on one database, the
//       cells balancing over them (round robin); prints picks/s and the replicas' CPU-s per pick
// Exit code: 0 when no cell call failed and every bomb was refused (and, with --max-p99-ratio R, no kind's p99
// with the bomber exceeded R times its p99 without); 1 otherwise.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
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

#include "engine/common/percentile.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/http_get.h"
#include "tests/e2e/plant_fixture.h"
#include "tests/e2e/process_memory.h"
#include "tests/engine/common/hostile_input.h"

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
  int replicas = 1;            // binpickd processes on the one database; cells use the list of all of them
  std::string only;            // "2d" or "3d": cells send only that pick (no catalog reads); "" = the mix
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

// Latencies (ms) and failures per call kind, shared by the cell threads.
class Recorder {
 public:
  void Add(const std::string& kind, double ms, const grpc::Status& status) {
    std::lock_guard<std::mutex> lock(mu_);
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

 private:
  mutable std::mutex mu_;
  std::map<std::string, Kind> kinds_;
};

template <typename F>
void Timed(Recorder* rec, const std::string& kind, F call) {
  const auto start = Clock::now();
  const grpc::Status s = call();
  rec->Add(kind, std::chrono::duration<double, std::milli>(Clock::now() - start).count(), s);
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
      case 0: Timed(rec, "pick_2d", [&] { v1::PlanPicksResponse r; return c.picks().PlanPicks(c.NewContext().get(), pick2d, &r); }); break;
      case 2: Timed(rec, "pick_3d", [&] { v1::PlanPicksResponse r; return c.picks().PlanPicks(c.NewContext().get(), pick3d, &r); }); break;
      case 1: Timed(rec, "catalog", [&] { v1::ListPartsRequest q; q.set_page_size(10); v1::ListPartsResponse r; return c.parts().ListParts(c.NewContext().get(), q, &r); }); break;
      default: Timed(rec, "catalog", [&] { v1::GetCellRequest q; q.set_name(cell); v1::Cell r; return c.cells().GetCell(c.NewContext().get(), q, &r); }); break;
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
    Timed(rec, bomb.kind, [&] {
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
                                               double rss_every_s = 0) {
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

// Picks per second and the replicas' CPU seconds per pick of a phase (--replicas): what sizes a cluster.
void PrintThroughput(const std::map<std::string, Recorder::Kind>& kinds, double seconds, double cpu_s, int replicas) {
  int64_t picks = 0;
  for (const auto& [kind, k] : kinds) {
    if (kind.rfind("pick_", 0) == 0) picks += static_cast<int64_t>(k.ms.size()) - k.errors;
  }
  std::printf("throughput: %d replicas, %lld picks in %.0f s = %.2f picks/s; replicas' CPU %.1f s = %.3f CPU-s per "
              "pick\n", replicas, static_cast<long long>(picks), seconds, picks / seconds, cpu_s,
              cpu_s / std::max<int64_t>(1, picks));
}

int Main(const LoadOptions& o) {
  TempDir dir;
  std::vector<std::string> flags = SplitFlags(o.binpickd_flags);
  if (o.rss_every_s > 0) {  // its /metrics gives the heap beside the RSS samples
    flags.insert(flags.end(), {"--http-listen", "127.0.0.1:0", "--http-port-file", dir.file("http.port")});
  }
  BinpickdProcess server(dir.file("load.db"), flags);
  if (!server.ok()) {
    std::fprintf(stderr, "binpickd did not start:\n%s\n", server.log().c_str());
    return 2;
  }
  std::vector<std::unique_ptr<BinpickdProcess>> more;  // the other replicas, on the same database file
  Front front{server.address(), o.only, HttpPort(dir.file("http.port"))};
  for (int r = 1; r < o.replicas; ++r) {
    more.push_back(std::make_unique<BinpickdProcess>(dir.file("load.db"), SplitFlags(o.binpickd_flags)));
    if (!more.back()->ok()) return 2;
    front.address += "," + more.back()->address();
  }
  const auto replicas_cpu_s = [&] {
    double s = CpuSeconds(server.pid());
    for (const auto& r : more) s += CpuSeconds(r->pid());
    return s;
  };
  const PlantInputs in = RenderPlantInputs();
  client::Client admin = server.NewClient();
  Require(CreatePlantCatalog(admin));
  std::vector<std::string> tokens;
  for (int i = 0; i < o.cells; ++i) tokens.push_back(Require(CreatePlantCell(admin, in, "cell-" + std::to_string(i))));
  const std::string bomber_token = Require(CreatePlantCell(admin, in, "bomber"));
  WarmUp(server, in, tokens[0]);
  RunPhase(server, front, in, tokens, nullptr, o.warmup_s);  // every cell's working set allocated before RSS is taken
  const std::vector<Bomb> bombs = o.compare || o.bomber ? MakeBombs(bomber_token) : std::vector<Bomb>{};
  const int64_t rss_start = ProcessStatusKib(server.pid(), "VmRSS:");
  std::printf("binpick-load: %d cells, %.0f s%s, binpickd pid %d, RSS after %.0f s of warm-up %lld KiB\n", o.cells,
              o.duration_s, o.compare ? " per phase (without, then with the bomber)" : (o.bomber ? " + bomber" : ""),
              server.pid(), o.warmup_s, static_cast<long long>(rss_start));
  std::map<std::string, Recorder::Kind> quiet, bombed;
  int64_t rss_quiet = rss_start;
  if (o.compare || !o.bomber) {
    const double cpu_before = replicas_cpu_s();
    quiet = RunPhase(server, front, in, tokens, nullptr, o.duration_s, o.rss_every_s);
    const double cpu_s = replicas_cpu_s() - cpu_before;
    rss_quiet = ProcessStatusKib(server.pid(), "VmRSS:");
    PrintPhase("cells alone:", quiet);
    PrintThroughput(quiet, o.duration_s, cpu_s, o.replicas);
    std::printf("binpickd RSS after the cells alone: %lld KiB (%+.1f %% since warm-up)\n",
                static_cast<long long>(rss_quiet), 100.0 * (rss_quiet - rss_start) / std::max<int64_t>(1, rss_start));
  }
  if (o.compare || o.bomber) {
    bombed = RunPhase(server, front, in, tokens, &bombs, o.duration_s, o.rss_every_s);
    const int64_t rss_bombed = ProcessStatusKib(server.pid(), "VmRSS:");
    PrintPhase("cells + bomber:", bombed);
    std::printf("binpickd RSS after the phase with the bomber: %lld KiB (%+.1f %% since warm-up)\n",
                static_cast<long long>(rss_bombed), 100.0 * (rss_bombed - rss_start) / std::max<int64_t>(1, rss_start));
  }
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
  app.add_option("--replicas", o.replicas, "binpickd processes on one database; the cells balance over all of them")
      ->check(CLI::Range(1, 16))->capture_default_str();
  app.add_option("--only", o.only, "cells send only this pick: 2d or 3d (default: 2D, catalog, 3D, catalog)")
      ->check(CLI::IsMember({"2d", "3d"}));
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines as they come
  return binpick::testing::Main(o);
}
