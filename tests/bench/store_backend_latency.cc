// Timed CLI (by hand): latency of the store's operations on SQLite and on PostgreSQL, side by side in one run.
//   build/bin/binpick-store-backend-latency [OPS] [POSTGRES_URI]
// Without a URI it starts a PostgreSQL 15 server of its own (initdb + pg_ctl, fsync ON, unix socket; as the
// tests do) and the SQLite file is in the same temporary file system. For each backend: OPS updates of one
// 1 KiB resource (durable = synchronous=FULL on SQLite; PostgreSQL commits are always durable), OPS plain updates,
// OPS Get of the current revision, OPS RecordPickOutcome, OPS uncached CellOfToken. Prints p50 / p99 in ms and
// the ratio PostgreSQL / SQLite of the p50s.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "server/store/store.h"
#include "tests/server/postgres_fixture.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace store = binpick::store;

struct Figures {
  double p50_ms = 0, p99_ms = 0;
};

// Runs `op` `n` times; its latency percentiles. A failed op aborts the run.
Figures Time(int n, const std::function<bool(int)>& op) {
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const auto start = Clock::now();
    if (!op(i)) {
      std::fprintf(stderr, "operation %d failed\n", i);
      std::exit(1);
    }
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms[std::min(ms.size() - 1, ms.size() * 99 / 100)]};
}

constexpr const char* kOps[] = {"update durable", "update", "get", "record outcome", "cell of token (uncached)"};

std::vector<Figures> Measure(const std::string& db, int n) {
  store::StoreOptions options;
  options.path = db;
  options.token_cache_ttl_ms = 0;  // every CellOfToken reads the database
  auto opened = store::Store::Open(options);
  if (!opened.ok()) {
    std::fprintf(stderr, "%s\n", std::string(opened.status().message()).c_str());
    std::exit(1);
  }
  store::Store& s = **opened;
  store::ResourceWrite part;
  part.resource = {"parts/p", "parts", "", 0, std::string(1024, 'b')};
  store::ResourceWrite cell;
  cell.resource = {"cells/c", "cells", "", 0, "cell"};
  cell.token_sha256 = "token-hash";
  if (!s.Write({part, cell}, false).ok()) std::exit(1);
  int64_t revision = 1;
  auto update = [&](bool durable) {
    return [&, durable](int) {
      part.expected_revision = revision;
      const bool ok = s.Write({part}, durable).ok();
      ++revision;
      return ok;
    };
  };
  std::vector<Figures> out;
  out.push_back(Time(n, update(true)));
  out.push_back(Time(n, update(false)));
  out.push_back(Time(n, [&](int) { return s.Get("parts/p").ok(); }));
  out.push_back(Time(n, [&](int i) {
    return s.RecordPickOutcome({"cells/c", "parts/p", "g" + std::to_string(i % 8), i % 3 != 0, "", 0.1, 0.2, 0.3, 0})
        .ok();
  }));
  out.push_back(Time(n, [&](int) { return s.CellOfToken("token-hash").ok(); }));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 500;
  std::string uri = argc > 2 ? argv[2] : "";
  std::unique_ptr<binpick::testing::PostgresServer> pg;
  if (uri.empty()) {
    auto started = binpick::testing::PostgresServer::Start(/*fsync=*/true);
    if (!started.ok()) return std::fprintf(stderr, "%s\n", std::string(started.status().message()).c_str()), 1;
    pg = *std::move(started);
    auto created = pg->CreateDatabase();
    if (!created.ok()) return 1;
    uri = *created;
  }
  std::string tmpl = (std::filesystem::temp_directory_path() / "binpick-latency-XXXXXX").string();
  const std::string dir = mkdtemp(tmpl.data());
  const std::vector<Figures> sqlite = Measure(dir + "/bench.db", n);
  const std::vector<Figures> postgres = Measure(uri, n);
  std::printf("%d ops each; ms p50 / p99\n%-26s %-20s %-20s %s\n", n, "operation", "SQLite", "PostgreSQL",
              "PostgreSQL/SQLite p50");
  for (size_t i = 0; i < sqlite.size(); ++i) {
    std::printf("%-26s %7.3f / %-10.3f %7.3f / %-10.3f %.1fx\n", kOps[i], sqlite[i].p50_ms, sqlite[i].p99_ms,
                postgres[i].p50_ms, postgres[i].p99_ms, postgres[i].p50_ms / sqlite[i].p50_ms);
  }
  std::filesystem::remove_all(dir);
  return 0;
}
