#include "server/store/pg_token_listener.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "server/store/pg_db.h"

namespace binpick::store {
namespace {

constexpr std::chrono::milliseconds kPollStep(100);  // how often the thread looks at stop_

}  // namespace

PgTokenListener::PgTokenListener(std::string uri, std::function<void()> on_change, std::chrono::milliseconds retry)
    : uri_(std::move(uri)), on_change_(std::move(on_change)), retry_(retry), thread_([this] { Run(); }) {}

PgTokenListener::~PgTokenListener() {
  stop_ = true;
  thread_.join();
}

std::unique_ptr<PgDb> PgTokenListener::Listen() const {
  absl::StatusOr<std::unique_ptr<PgDb>> db = PgDb::Open(uri_);
  if (!db.ok()) return nullptr;
  if (!(*db)->Exec(absl::StrCat("LISTEN ", kChannel)).ok()) return nullptr;
  return *std::move(db);
}

void PgTokenListener::Run() {
  std::unique_ptr<PgDb> db;
  auto next_try = std::chrono::steady_clock::now();
  while (!stop_) {
    if (db == nullptr) {
      if (std::chrono::steady_clock::now() < next_try) {
        std::this_thread::sleep_for(kPollStep);
        continue;
      }
      db = Listen();
      next_try = std::chrono::steady_clock::now() + retry_;
      if (db != nullptr) on_change_();  // whatever was notified while this listener was away
      continue;
    }
    absl::StatusOr<int> notified = db->WaitForNotifications(kPollStep);
    if (!notified.ok()) {
      db.reset();  // lost: reconnect (and forget) on the next turn
      continue;
    }
    if (*notified > 0) on_change_();
  }
}

}  // namespace binpick::store
