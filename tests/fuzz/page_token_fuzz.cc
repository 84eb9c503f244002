// Fuzz target: List page tokens (server/store: Store::List decodes the client's page_token). Input: a collection
// pick, a page size byte, then the token. The store is a temporary SQLite file holding three parts, opened once.
// A token must give a page or InvalidArgument, never another error; a page must hold at most page_size resources.
#include <unistd.h>

#include <cstdlib>
#include <memory>
#include <string>

#include "server/store/store.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

binpick::store::Store& FuzzStore() {
  static std::unique_ptr<binpick::store::Store> store = [] {
    char path[] = "/tmp/binpick_page_token_fuzz_XXXXXX";
    const int fd = mkstemp(path);
    close(fd);
    binpick::store::StoreOptions options;
    options.path = path;
    auto opened = binpick::store::Store::Open(options);
    if (!opened.ok()) std::abort();
    std::vector<binpick::store::ResourceWrite> writes(3);
    for (int i = 0; i < 3; ++i) {
      writes[i].resource.name = "parts/p" + std::to_string(i);
      writes[i].resource.collection = "parts";
      writes[i].resource.body = "body";
    }
    if (!(*opened)->Write(std::move(writes), false).ok()) std::abort();
    unlink(path);  // the open connection keeps it
    return std::move(*opened);
  }();
  return *store;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using binpick::fuzz::Require;
  binpick::fuzz::FuzzInput input(data, size);
  static const char* const kCollections[] = {"parts", "grippers", "cells", "calibrations"};
  const std::string collection = input.Pick(kCollections);
  const int page_size = 1 + input.Byte() % 4;
  const std::string token = input.Rest();
  absl::StatusOr<binpick::store::ListPage> page = FuzzStore().List(collection, "", page_size, token);
  if (!page.ok()) {
    Require(page.status().code() == absl::StatusCode::kInvalidArgument);
    return 0;
  }
  Require(static_cast<int>(page->resources.size()) <= page_size);
  if (!page->next_page_token.empty()) Require(FuzzStore().List(collection, "", page_size, page->next_page_token).ok());
  return 0;
}
