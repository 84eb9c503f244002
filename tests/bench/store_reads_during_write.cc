// Timed CLI (by hand): read latency of the Store while one 256 MiB mesh write is under way, on a real SQLite file.
//   build/bin/binpick-store-reads-during-write [MESH_MIB] [DIR | POSTGRES_URI]
// (a postgresql:// URI of an empty database measures the PostgreSQL backend instead of a SQLite file in DIR)
// Prints the write's duration and the latency of Get / CellOfToken calls made during it (p50, p99, max). With
// readers on their own connections the reads do not wait for the write; before (one connection, one mutex) every
// read issued during the write waited for its end.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "server/store/store.h"

namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

binpick::store::ResourceWrite Resource(const std::string& name, const std::string& collection) {
  binpick::store::ResourceWrite w;
  w.resource.name = name;
  w.resource.collection = collection;
  w.resource.body = "body of " + name;
  return w;
}

}  // namespace

int main(int argc, char** argv) {
  const size_t mesh_mib = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 256;
  std::string dir = argc > 2 ? argv[2] : std::filesystem::temp_directory_path().string();
  const bool postgres = dir.rfind("postgres", 0) == 0;
  binpick::store::StoreOptions options;
  options.path = dir;
  if (!postgres) {
    std::string tmpl = dir + "/binpick-store-bench-XXXXXX";
    dir = mkdtemp(tmpl.data());
    options.path = dir + "/bench.db";
  }
  auto store = binpick::store::Store::Open(options);
  if (!store.ok()) return std::fprintf(stderr, "%s\n", std::string(store.status().message()).c_str()), 1;
  binpick::store::ResourceWrite cell = Resource("cells/c", "cells");
  cell.token_sha256 = "token-hash";
  if (!(*store)->Write({Resource("parts/small", "parts"), cell}, false).ok()) return 1;

  binpick::store::ResourceWrite big = Resource("parts/big", "parts");
  big.meshes.push_back({"big-mesh", std::string(mesh_mib << 20, 'm')});
  std::atomic<bool> writing{true};
  Clock::duration write_time{};
  std::thread writer([&] {
    const auto start = Clock::now();
    const bool ok = (*store)->Write({std::move(big)}, false).ok();
    write_time = Clock::now() - start;
    writing = false;
    if (!ok) std::fprintf(stderr, "the big write failed\n");
  });
  std::vector<double> latencies_ms;
  while (writing) {
    const auto start = Clock::now();
    const bool ok = (*store)->Get("parts/small").ok() && (*store)->CellOfToken("token-hash").ok();
    if (writing) latencies_ms.push_back(Ms(Clock::now() - start));  // only reads that ended during the write
    if (!ok) std::fprintf(stderr, "a read failed\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  writer.join();
  std::sort(latencies_ms.begin(), latencies_ms.end());
  auto at = [&](double q) { return latencies_ms.empty() ? 0.0 : latencies_ms[size_t(q * (latencies_ms.size() - 1))]; };
  std::printf("%zu MiB mesh write: %.0f ms; %zu reads (Get + CellOfToken) during it: p50 %.3f ms, p99 %.3f ms, "
              "max %.3f ms\n",
              mesh_mib, Ms(write_time), latencies_ms.size(), at(0.5), at(0.99), at(1.0));
  store->reset();
  if (!postgres) std::filesystem::remove_all(dir);
  return 0;
}
