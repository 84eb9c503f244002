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

#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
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
  std::string binpickd_log;    // "": none; else the first binpickd's log is copied there at the end
  std::vector<std::string> bombs;  // the bomb kinds the bomber sends (MakeBombs); empty = the default four
  int rounds = 1;                  // --compare: alternating pairs of segments (cells alone, with the bomber)
  int max_message_mib = 256;       // binpickd's --max-message-mib (its default: 256); the bombs are sized from it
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
    AddCode(kind, method, absl::StatusCodeToString(static_cast<absl::StatusCode>(status.error_code())), ms,
            status.ok() ? "" : std::to_string(status.error_code()) + " " + status.error_message());
  }
  // As Add, with the code's name and the failure ("" when the call did what it should).
  void AddCode(const std::string& kind, const std::string& method, const std::string& code, double ms,
               const std::string& failure) {
    std::lock_guard<std::mutex> lock(mu_);
    ++calls_[{method, code}];
    Kind& k = kinds_[kind];
    k.ms.push_back(ms);
    if (!failure.empty()) {
      ++k.errors;
      if (k.errors <= 3) std::fprintf(stderr, "%s failed: %s\n", kind.c_str(), failure.c_str());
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

template <typename Sink, typename F>
void Timed(Sink* rec, const std::string& kind, const std::string& method, F call) {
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
  options.own_connection = true;  // each cell is a machine of its own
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

grpc::ByteBuffer Serialized(const google::protobuf::Message& request) {
  const std::string bytes = request.SerializeAsString();
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

// What the hostile client sends: with its own cell token a 2 MB PNG declaring 32768 x 32768 px (camera and depth)
// and a 300 MiB message (over the server's 256 MiB limit); without a token a 200 MiB one. Made once, before the
// timed phases. With another --max-message-mib M the messages are 75/64 M (over it) and 25/32 M (under it).
struct Bomb {
  std::string kind;
  grpc::ByteBuffer request;
  std::string token;
  std::string path = "/binpick.v1.PickService/PlanPicks";
};

// `kinds`: which of them (bomb_png, bomb_depth, bomb_oversize, bomb_unauthenticated, bomb_catalog: a valid-token
// 200 MiB ListParts); empty: the first four.
// One bomb of `kind` (see MakeBombs) for a server whose message limit is `max_message_mib`; `path` empty when the
// kind is unknown.
Bomb MakeBomb(const std::string& kind, const std::string& token, int max_message_mib) {
  const size_t over = (size_t{75} * max_message_mib / 64) << 20, under = (size_t{25} * max_message_mib / 32) << 20;
  v1::PlanPicksRequest pick;
  pick.set_cell("cells/bomber");
  if (kind == "bomb_png") {
    pick.mutable_image()->set_data(ZeroPng(32768, 32768, 8));
  } else if (kind == "bomb_depth") {
    pick.mutable_depth_image()->set_data(ZeroPng(32768, 32768, 16));
    pick.mutable_depth_image()->set_fx_px(500);
    pick.mutable_depth_image()->set_fy_px(500);
    pick.mutable_depth_image()->set_depth_scale_m(1e-4);
  } else if (kind == "bomb_oversize" || kind == "bomb_unauthenticated") {
    pick.mutable_image()->mutable_data()->assign(kind == "bomb_oversize" ? over : under, '\0');
  } else if (kind == "bomb_catalog") {
    // A catalog read (ListParts, which a cell token may call) carrying 200 MiB in an unknown field: under the
    // message limit, so only a per-method bound could refuse it before it is read and parsed.
    v1::ListPartsRequest catalog;
    catalog.set_page_size(10);
    v1::ListPartsRequest::GetReflection()->MutableUnknownFields(&catalog)->AddLengthDelimited(
        1023, std::string(under, '\0'));
    return {kind, Serialized(catalog), token, "/binpick.v1.PartService/ListParts"};
  } else {
    return {kind, grpc::ByteBuffer(), token, ""};
  }
  return {kind, Serialized(pick), kind == "bomb_unauthenticated" ? "" : token};
}

std::vector<Bomb> MakeBombs(const std::string& token, const std::vector<std::string>& kinds, int max_message_mib) {
  const std::vector<std::string> wanted =
      kinds.empty() ? std::vector<std::string>{"bomb_png", "bomb_depth", "bomb_oversize", "bomb_unauthenticated"} : kinds;
  std::vector<Bomb> bombs;
  for (const std::string& kind : wanted) {
    bombs.push_back(MakeBomb(kind, token, max_message_mib));
    if (bombs.back().path.empty()) Require(absl::InvalidArgumentError("--bombs: unknown bomb kind " + kind));
  }
  return bombs;
}

// The hostile client's loop: every answer must be a refusal.
template <typename Sink>
void BomberLoop(const std::string& address, const std::vector<Bomb>& bombs, Clock::time_point end, Sink* rec) {
  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(512 << 20);
  grpc::GenericStub stub(grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
  for (size_t i = 0; Clock::now() < end; ++i) {
    const Bomb& bomb = bombs[i % bombs.size()];
    Timed(rec, bomb.kind, bomb.path.substr(bomb.path.rfind('/') + 1), [&] {
      const grpc::Status s = CallSerialized(&stub, bomb.path, bomb.request, bomb.token);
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

// Prints one "call KIND METHOD CODE MS FAILURE" line per call (the bomber process's side of BomberProcess).
struct PrintingSink {
  void Add(const std::string& kind, const std::string& method, double ms, const grpc::Status& status) const {
    std::printf("call %s %s %s %.3f %s\n", kind.c_str(), method.c_str(),
                absl::StatusCodeToString(static_cast<absl::StatusCode>(status.error_code())).c_str(), ms,
                status.ok() ? "" : (std::to_string(status.error_code()) + " " + status.error_message()).c_str());
  }
};

// binpick-load --bomber-only: the hostile client alone. Prints "ready" once its bombs are made; each "go SECONDS"
// on stdin runs BomberLoop that long, one line per call (PrintingSink), then "done".
int BomberOnlyMain(const std::string& address, const std::string& token, const std::vector<std::string>& kinds,
                   int max_message_mib) {
  const std::vector<Bomb> bombs = MakeBombs(token, kinds, max_message_mib);
  std::printf("ready\n");
  std::fflush(stdout);
  char line[256];
  double seconds = 0;
  while (std::fgets(line, sizeof line, stdin) != nullptr && std::sscanf(line, "go %lf", &seconds) == 1) {
    PrintingSink sink;
    BomberLoop(address, bombs, Clock::now() + std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)), &sink);
    std::printf("done\n");
    std::fflush(stdout);
  }
  return 0;
}

// The hostile client in its own process (this program with --bomber-only), as on another machine of the plant:
// sending its 200-300 MiB messages then costs the cells' client threads nothing, so the cells' latencies measure
// binpickd. Run() bombs for a phase and adds every call to the phase's Recorder.
class BomberProcess {
 public:
  BomberProcess(const std::string& address, const std::string& token, const std::vector<std::string>& kinds,
                int max_message_mib) {
    std::vector<std::string> args = {std::filesystem::read_symlink("/proc/self/exe").string(), "--bomber-only",
                                     "--bomber-address", address, "--bomber-token", token, "--max-message-mib",
                                     std::to_string(max_message_mib)};
    if (!kinds.empty()) args.insert(args.end(), {"--bombs", absl::StrJoin(kinds, ",")});
    int to_child[2], from_child[2];
    if (pipe(to_child) != 0 || pipe(from_child) != 0) Require(absl::InternalError("pipe() failed"));
    pid_ = fork();
    if (pid_ == 0) {
      dup2(to_child[0], 0);
      dup2(from_child[1], 1);
      for (int fd : {to_child[0], to_child[1], from_child[0], from_child[1]}) close(fd);
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(to_child[0]);
    close(from_child[1]);
    to_ = fdopen(to_child[1], "w");
    from_ = fdopen(from_child[0], "r");
    if (ReadLine() != "ready") Require(absl::InternalError("the bomber process did not start"));
  }
  ~BomberProcess() {
    std::fclose(to_);  // end of its input: it exits
    waitpid(pid_, nullptr, 0);
    std::fclose(from_);
  }
  BomberProcess(const BomberProcess&) = delete;
  BomberProcess& operator=(const BomberProcess&) = delete;

  void Run(double seconds, Recorder* rec) {
    std::fprintf(to_, "go %.3f\n", seconds);
    std::fflush(to_);
    for (std::string line = ReadLine(); line != "done"; line = ReadLine()) {
      if (line.empty()) Require(absl::InternalError("the bomber process ended before its phase did"));
      std::istringstream in(line);
      std::string tag, kind, method, code, failure;
      double ms = 0;
      in >> tag >> kind >> method >> code >> ms;
      std::getline(in >> std::ws, failure);
      if (tag == "call") rec->AddCode(kind, method, code, ms, failure);
    }
  }

 private:
  std::string ReadLine() {
    char buf[8192];
    if (std::fgets(buf, sizeof buf, from_) == nullptr) return "";
    std::string line(buf);
    if (!line.empty() && line.back() == '\n') line.pop_back();
    return line;
  }

  pid_t pid_ = -1;
  FILE* to_ = nullptr;
  FILE* from_ = nullptr;
};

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
               double every_s, std::vector<int64_t>* samples_kib) {
  if (every_s <= 0) return;
  const auto step = std::chrono::milliseconds(static_cast<int64_t>(every_s * 1000));
  for (auto next = start + step; next < end; next += step) {
    std::this_thread::sleep_until(next);
    const std::string metrics = http_port > 0 ? HttpGet(http_port, "/metrics", kAdminToken).body : "";
    const int64_t rss_kib = ProcessStatusKib(server.pid(), "VmRSS:");
    samples_kib->push_back(rss_kib);
    std::printf("  t=%5.0f s binpickd RSS %lld KiB, heap in use %.0f KiB, free in arenas %.0f KiB, mmapped %.0f KiB\n",
                std::chrono::duration<double>(Clock::now() - start).count(), static_cast<long long>(rss_kib),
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
                                               BomberProcess* bomber, double seconds,
                                               double rss_every_s = 0, Recorder::MethodCalls* calls = nullptr,
                                               std::vector<int64_t>* rss_samples_kib = nullptr) {
  std::vector<int64_t> unused;
  if (rss_samples_kib == nullptr) rss_samples_kib = &unused;
  Recorder rec;
  const Clock::time_point start = Clock::now();
  const Clock::time_point end = start + std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
  std::vector<std::thread> threads;
  for (size_t i = 0; i < tokens.size(); ++i) {
    threads.emplace_back([&, i] { CellLoop(front.address, front.only, in, static_cast<int>(i), tokens[i], end, &rec); });
  }
  if (bomber != nullptr) threads.emplace_back([&] { bomber->Run(seconds, &rec); });
  threads.emplace_back([&] { SampleRss(server, front.http_port, start, end, rss_every_s, rss_samples_kib); });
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

void PrintPhase(const char* title, const std::map<std::string, Recorder::Kind>& kinds) {
  std::printf("%s\n  %-22s %8s %7s %9s %9s\n", title, "kind", "calls", "errors", "p50 ms", "p99 ms");
  for (const auto& [kind, k] : kinds) {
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
double WorstP99Ratio(const std::map<std::string, Recorder::Kind>& quiet, std::map<std::string, Recorder::Kind> bombed) {
  double worst = 0;
  for (const auto& [kind, k] : quiet) {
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
  if (o.max_message_mib != 256) flags.insert(flags.end(), {"--max-message-mib", std::to_string(o.max_message_mib)});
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

void Merge(const std::map<std::string, Recorder::Kind>& from, std::map<std::string, Recorder::Kind>* into) {
  for (const auto& [kind, k] : from) {
    Recorder::Kind& to = (*into)[kind];
    to.ms.insert(to.ms.end(), k.ms.begin(), k.ms.end());
    to.errors += k.errors;
  }
}

// The calls of the timed phases by kind (merged over the rounds), binpickd's CPU while the cells ran alone and its
// RSS after each phase.
struct TimedPhases {
  std::map<std::string, Recorder::Kind> quiet, bombed;
  double quiet_cpu_s = 0, bombed_cpu_s = 0;
  int64_t rss_quiet = 0, rss_bombed = 0;
  std::vector<int64_t> quiet_rss_samples_kib;  // --rss-every-s, while the cells ran alone
};

// The RSS trend of the samples taken while the cells ran alone: the mean of the last quarter of the samples against
// the mean of the first quarter (one sample holds whatever the calls in flight hold at that instant, 40-150 MB,
// so one sample against another measures those calls as much as growth).
void PrintRssTrend(const std::vector<int64_t>& kib) {
  if (kib.size() < 4) return;
  const size_t quarter = kib.size() / 4;
  double first = 0, last = 0;
  for (size_t i = 0; i < quarter; ++i) {
    first += static_cast<double>(kib[i]) / quarter;
    last += static_cast<double>(kib[kib.size() - quarter + i]) / quarter;
  }
  std::printf("binpickd RSS trend: mean of the first %zu samples %.0f KiB, of the last %zu %.0f KiB: %+.1f %%\n",
              quarter, first, quarter, last, 100.0 * (last - first) / first);
}

// The cells alone (unless --bomber alone), then with the bomber (with --compare or --bomber); with --compare
// --rounds N, N alternating pairs of segments of duration/N s each, so a change in the machine's other load falls
// on both sides alike.
TimedPhases RunTimedPhases(const LoadOptions& o, const Deployment& d, const Front& front, const PlantInputs& in,
                           const std::vector<std::string>& tokens, BomberProcess* bomber, Recorder::MethodCalls* calls) {
  const BinpickdProcess& server = d.first();
  const int rounds = o.compare ? o.rounds : 1;
  const double segment_s = o.duration_s / rounds;
  TimedPhases out;
  for (int r = 0; r < rounds; ++r) {
    if (o.compare || !o.bomber) {
      const double cpu_before = d.CpuS();
      Merge(RunPhase(server, front, in, tokens, nullptr, segment_s, o.rss_every_s, calls, &out.quiet_rss_samples_kib),
            &out.quiet);
      out.quiet_cpu_s += d.CpuS() - cpu_before;
      out.rss_quiet = ProcessStatusKib(server.pid(), "VmRSS:");
    }
    if (o.compare || o.bomber) {
      const double cpu_before = d.CpuS();
      Merge(RunPhase(server, front, in, tokens, bomber, segment_s, o.rss_every_s, calls), &out.bombed);
      out.bombed_cpu_s += d.CpuS() - cpu_before;
      out.rss_bombed = ProcessStatusKib(server.pid(), "VmRSS:");
    }
  }
  return out;
}

// Wall seconds of the set-up steps, printed as one line ("set-up 9.1 s: binpickd 0.4, inputs 3.2, ...").
class SetupClock {
 public:
  void Mark(const char* step) {
    const Clock::time_point now = Clock::now();
    steps_ += absl::StrFormat("%s %s %.1f", steps_.empty() ? "" : ",", step,
                              std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }
  void Print() const {
    std::printf("binpick-load: set-up %.1f s:%s\n", std::chrono::duration<double>(last_ - start_).count(),
                steps_.c_str());
  }

 private:
  Clock::time_point start_ = Clock::now(), last_ = start_;
  std::string steps_;
};

int Main(const LoadOptions& o) {
  if (o.dbs.size() > 1 || o.replicas.size() > 1) return ThroughputTableMain(o);
  SetupClock setup;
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
  setup.Mark("binpickd");
  const PlantInputs in = RenderPlantInputs();
  setup.Mark("inputs");
  const Plant plant = CreatePlant(*d, in, o.cells);
  const std::vector<std::string>& tokens = plant.tokens;
  setup.Mark("catalog");
  WarmUp(server, in, tokens[0]);
  setup.Mark("first picks");
  RunPhase(server, front, in, tokens, nullptr, o.warmup_s);  // every cell's working set allocated before RSS is taken
  setup.Mark("warm-up");
  std::unique_ptr<BomberProcess> bomber;
  if (o.compare || o.bomber) {
    bomber = std::make_unique<BomberProcess>(server.address(), plant.bomber_token, o.bombs, o.max_message_mib);
  }
  setup.Mark("bomber");
  setup.Print();
  const int64_t rss_start = ProcessStatusKib(server.pid(), "VmRSS:");
  std::printf("binpick-load: %d cells, %.0f s%s, binpickd pid %d, RSS after %.0f s of warm-up %lld KiB\n", o.cells,
              o.duration_s, o.compare ? " per phase (without, then with the bomber)" : (o.bomber ? " + bomber" : ""),
              server.pid(), o.warmup_s, static_cast<long long>(rss_start));
  Recorder::MethodCalls calls;
  if (!o.metrics_out.empty()) ScrapeMetrics(dir, o.metrics_out + ".before");
  const TimedPhases phases = RunTimedPhases(o, *d, front, in, tokens, bomber.get(), &calls);
  const auto growth = [rss_start](int64_t rss) { return 100.0 * (rss - rss_start) / std::max<int64_t>(1, rss_start); };
  if (o.compare || !o.bomber) {
    PrintPhase("cells alone:", phases.quiet);
    PrintThroughput(phases.quiet, o.duration_s, phases.quiet_cpu_s, o.replicas.front());
    std::printf("binpickd RSS after the cells alone: %lld KiB (%+.1f %% since warm-up)\n",
                static_cast<long long>(phases.rss_quiet), growth(phases.rss_quiet));
    PrintRssTrend(phases.quiet_rss_samples_kib);
  }
  if (o.compare || o.bomber) {
    PrintPhase("cells + bomber:", phases.bombed);
    PrintThroughput(phases.bombed, o.duration_s, phases.bombed_cpu_s, o.replicas.front());
    std::printf("binpickd RSS after the phase with the bomber: %lld KiB (%+.1f %% since warm-up)\n",
                static_cast<long long>(phases.rss_bombed), growth(phases.rss_bombed));
  }
  const std::map<std::string, Recorder::Kind>& quiet = phases.quiet;
  const std::map<std::string, Recorder::Kind>& bombed = phases.bombed;
  PrintMethodCalls(calls);
  if (!o.metrics_out.empty()) ScrapeMetrics(dir, o.metrics_out);
  std::printf("binpickd peak RSS: %lld KiB\n", static_cast<long long>(ProcessStatusKib(server.pid(), "VmHWM:")));
  if (!o.binpickd_log.empty()) std::ofstream(o.binpickd_log) << server.log();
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
  app.add_option("--binpickd-log", o.binpickd_log, "copy binpickd's log to this file at the end (with "
                 "--binpickd-flags '--log-level info': one line per call with its server-side latency)");
  app.add_option("--bombs", o.bombs, "the bomber's bombs: bomb_png, bomb_depth, bomb_oversize, "
                 "bomb_unauthenticated (default: these four), bomb_catalog (a valid-token 200 MiB ListParts)")
      ->delimiter(',');
  app.add_option("--rounds", o.rounds, "with --compare: split each phase into this many segments, alternating "
                 "without and with the bomber (other load on the machine then falls on both alike)")
      ->check(CLI::Range(1, 100))->capture_default_str();
  app.add_option("--max-message-mib", o.max_message_mib, "binpickd's --max-message-mib; the oversize bombs are "
                 "75/64 of it, the unauthenticated and catalog ones 25/32 (smaller messages: a shorter run)")
      ->check(CLI::Range(8, 2047))->capture_default_str();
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
  bool bomber_only = false;
  std::string bomber_address, bomber_token;
  app.add_flag("--bomber-only", bomber_only, "internal: be the bomber process of a --compare/--bomber run");
  app.add_option("--bomber-address", bomber_address, "internal: with --bomber-only");
  app.add_option("--bomber-token", bomber_token, "internal: with --bomber-only");
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines as they come
  if (bomber_only) return binpick::testing::BomberOnlyMain(bomber_address, bomber_token, o.bombs, o.max_message_mib);
  return binpick::testing::Main(o);
}
