#include "server/call_recorder.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace binpick::server {
namespace fs = std::filesystem;
namespace v1 = binpick::v1;

namespace {

// A record file: 12 digits and .binpb (the digits sort as the sequence).
bool IsRecordName(const std::string& name, uint64_t* sequence) {
  static const std::regex kRecord("^([0-9]{12})\\.binpb$");
  std::smatch m;
  if (!std::regex_match(name, m, kRecord)) return false;
  *sequence = std::stoull(m[1].str());
  return true;
}

void SetTimestampNow(google::protobuf::Timestamp* t) {
  const auto since_epoch = std::chrono::system_clock::now().time_since_epoch();
  const int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(since_epoch).count();
  t->set_seconds(ns / 1000000000);
  t->set_nanos(static_cast<int32_t>(ns % 1000000000));
}

// Writes `bytes` to path.tmp and renames it to path; false (and *error) when any step fails.
bool WriteAtomically(const std::string& path, const std::string& bytes, std::string* error) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      *error = "cannot write " + tmp;
      std::error_code ec;
      fs::remove(tmp, ec);
      return false;
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    *error = absl::StrCat("cannot rename ", tmp, ": ", ec.message());
    fs::remove(tmp, ec);
    return false;
  }
  return true;
}

}  // namespace

absl::StatusOr<std::unique_ptr<CallRecorder>> CallRecorder::Open(const CallRecorderOptions& options) {
  if (options.max_bytes_per_cell <= 0 || options.max_pending_bytes <= 0) {
    return absl::InvalidArgumentError("--record-max-mib must be > 0");
  }
  std::error_code ec;
  fs::create_directories(options.dir, ec);
  if (!fs::is_directory(options.dir, ec)) {
    return absl::FailedPreconditionError("--record " + options.dir + ": cannot create the folder");
  }
  std::string error;
  const std::string probe = (fs::path(options.dir) / ".write-probe").string();
  if (!WriteAtomically(probe, "binpickd", &error)) {
    return absl::FailedPreconditionError("--record " + options.dir + " is not writable: " + error);
  }
  fs::remove(probe, ec);
  return std::unique_ptr<CallRecorder>(new CallRecorder(options));
}

CallRecorder::CallRecorder(CallRecorderOptions options) : options_(std::move(options)) {
  writer_ = std::thread([this] { WriterLoop(); });
}

CallRecorder::~CallRecorder() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  writer_.join();
  const Counts c = counts();
  spdlog::info("recording dir={} written={} evicted={} dropped={} write_errors={}", options_.dir, c.written,
               c.evicted, c.dropped, c.write_errors);
}

std::string CallRecorder::CellFolder(const std::string& cell) {
  if (cell.empty()) return "_no_cell";
  const std::string id = cell.rfind("cells/", 0) == 0 ? cell.substr(6) : cell;
  const bool safe = !id.empty() && id.size() <= 63 && id[0] != '.' &&
                    std::all_of(id.begin(), id.end(), [](unsigned char ch) {
                      return std::isalnum(ch) || ch == '.' || ch == '_' || ch == '-';
                    });
  return safe ? id : "_invalid_cell";
}

void CallRecorder::Record(const v1::PlanPicksRequest& request, const grpc::Status& status,
                          const v1::PlanPicksResponse& response, std::chrono::nanoseconds server_duration) {
  if (status.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
      status.error_code() == grpc::StatusCode::PERMISSION_DENIED) {
    return;
  }
  try {
    Enqueue(request, status, response, server_duration);
  } catch (const std::exception& e) {  // bad_alloc copying a large cloud: the call must not fail for a record
    WriteFailed(absl::StrCat("a record could not be queued: ", e.what()));
  }
}

void CallRecorder::Enqueue(const v1::PlanPicksRequest& request, const grpc::Status& status,
                           const v1::PlanPicksResponse& response, std::chrono::nanoseconds server_duration) {
  Pending pending;
  pending.folder = CellFolder(request.cell());
  v1::RecordedPlanPicks& r = pending.record;
  SetTimestampNow(r.mutable_answered_time());
  *r.mutable_request() = request;
  r.set_status_code(static_cast<int32_t>(status.error_code()));
  r.set_status_message(status.error_message());
  if (status.ok()) *r.mutable_response() = response;
  const int64_t ns = server_duration.count();
  r.mutable_server_duration()->set_seconds(ns / 1000000000);
  r.mutable_server_duration()->set_nanos(static_cast<int32_t>(ns % 1000000000));
  pending.bytes = static_cast<int64_t>(r.ByteSizeLong());
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (pending_bytes_ + pending.bytes > options_.max_pending_bytes) {
      ++counts_.dropped;
      if (!error_logged_) {
        error_logged_ = true;
        spdlog::warn("recording behind: {} MiB queued, a PlanPicks record of {} is dropped (logged once)",
                     pending_bytes_ >> 20, pending.folder);
      }
      return;
    }
    pending_bytes_ += pending.bytes;
    queue_.push_back(std::move(pending));
  }
  wake_.notify_one();
}

void CallRecorder::Flush() {
  std::unique_lock<std::mutex> lock(mu_);
  idle_.wait(lock, [this] { return queue_.empty() && !writing_; });
}

CallRecorder::Counts CallRecorder::counts() const {
  std::lock_guard<std::mutex> lock(mu_);
  return counts_;
}

void CallRecorder::WriterLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stop_ and nothing left
    Pending pending = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    lock.unlock();
    Write(pending);
    lock.lock();
    pending_bytes_ -= pending.bytes;
    writing_ = false;
    if (queue_.empty()) idle_.notify_all();
  }
}

CallRecorder::Folder& CallRecorder::FolderState(const std::string& folder) {
  auto [it, inserted] = folders_.try_emplace(folder);
  Folder& state = it->second;
  if (!inserted) return state;
  const fs::path dir = fs::path(options_.dir) / folder;
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::vector<std::pair<uint64_t, std::pair<std::string, int64_t>>> found;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    uint64_t sequence = 0;
    if (name.size() > 4 && name.compare(name.size() - 4, 4, ".tmp") == 0) {
      fs::remove(entry.path(), ec);  // a write cut by a crash
    } else if (entry.is_regular_file(ec) && IsRecordName(name, &sequence)) {
      found.push_back({sequence, {entry.path().string(), static_cast<int64_t>(entry.file_size(ec))}});
    }
  }
  std::sort(found.begin(), found.end());
  for (const auto& [sequence, file] : found) {
    state.files.push_back(file);
    state.bytes += file.second;
    state.next_sequence = sequence + 1;
  }
  return state;
}

void CallRecorder::WriteFailed(const std::string& what) {
  std::lock_guard<std::mutex> lock(mu_);
  ++counts_.write_errors;
  if (error_logged_) return;
  error_logged_ = true;
  spdlog::warn("recording failed: {}; PlanPicks replies go out as usual, further errors are counted, not logged",
               what);
}

void CallRecorder::Write(Pending& pending) {
  Folder& folder = FolderState(pending.folder);
  const uint64_t sequence = folder.next_sequence;
  pending.record.set_sequence(sequence);
  std::string bytes;
  if (!pending.record.SerializeToString(&bytes)) return WriteFailed("a record could not be serialized");
  const int64_t size = static_cast<int64_t>(bytes.size());
  if (size > options_.max_bytes_per_cell) {
    std::lock_guard<std::mutex> lock(mu_);
    ++counts_.dropped;
    return;
  }
  int64_t evicted = 0;
  while (!folder.files.empty() && folder.bytes + size > options_.max_bytes_per_cell) {
    std::error_code ec;
    fs::remove(folder.files.front().first, ec);
    folder.bytes -= folder.files.front().second;
    folder.files.pop_front();
    ++evicted;
  }
  const std::string path = (fs::path(options_.dir) / pending.folder / absl::StrFormat("%012u.binpb", sequence)).string();
  std::string error;
  const bool written = WriteAtomically(path, bytes, &error);
  {
    std::lock_guard<std::mutex> lock(mu_);
    counts_.evicted += evicted;
  }
  if (!written) return WriteFailed(error);
  folder.next_sequence = sequence + 1;
  folder.files.emplace_back(path, size);
  folder.bytes += size;
  std::lock_guard<std::mutex> lock(mu_);
  ++counts_.written;
}

}  // namespace binpick::server
