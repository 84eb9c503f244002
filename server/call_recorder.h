#pragma once
// CallRecorder: `binpickd --record DIR` keeps every PlanPicks call (request, status, reply, server time) as one
// binpick.v1.RecordedPlanPicks per file, DIR/<cell id>/<sequence, 12 digits>.binpb, for `binpick replay`
// (docs/replay.md). Calls without a cell go to DIR/_no_cell; calls refused as UNAUTHENTICATED or PERMISSION_DENIED
// are not recorded (the caller may not write into that cell's folder). Call metadata, so the bearer token, is never
// part of a record. Each file is written to <name>.tmp and renamed, so a reader never sees half a record; a cell's
// folder is kept under max_bytes_per_cell by deleting its oldest records first; the sequence continues after a
// restart. Record() never blocks on the disk and never fails the call: records are queued for one writer thread
// (beyond max_pending_bytes they are dropped), and a write error is logged once (then counted) while the replies
// go out as usual. Thread-safe.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <grpcpp/support/status.h>

#include "absl/status/statusor.h"
#include "binpick/v1/recording.pb.h"

namespace binpick::server {

struct CallRecorderOptions {
  std::string dir;                                 // created when missing
  int64_t max_bytes_per_cell = int64_t{1024} << 20;  // a cell folder's records; oldest dropped first
  int64_t max_pending_bytes = int64_t{256} << 20;    // queued, not yet written; more: the record is dropped
};

class CallRecorder {
 public:
  struct Counts {
    int64_t written = 0;       // records on disk (this process)
    int64_t evicted = 0;       // oldest records deleted to keep a folder under its bound
    int64_t dropped = 0;       // never written: queue full or one record larger than a folder's bound
    int64_t write_errors = 0;  // never written: the file system refused
  };

  // Creates `dir` and checks it is writable: FailedPrecondition naming it otherwise; InvalidArgument for a bound
  // <= 0.
  static absl::StatusOr<std::unique_ptr<CallRecorder>> Open(const CallRecorderOptions& options);
  // Writes what is queued, then stops the writer.
  ~CallRecorder();

  // Queues one answered call (copies request and, when `status` is OK, the reply).
  void Record(const binpick::v1::PlanPicksRequest& request, const grpc::Status& status,
              const binpick::v1::PlanPicksResponse& response, std::chrono::nanoseconds server_duration);
  // Returns once every record queued before the call is written or given up (tests, shutdown).
  void Flush();
  Counts counts() const;

  // The folder name of a request's cell: its id when it is 1-63 of [A-Za-z0-9._-] not starting with '.', "_no_cell"
  // without a cell, "_invalid_cell" otherwise (a name never leaves DIR).
  static std::string CellFolder(const std::string& cell);

 private:
  struct Pending {
    std::string folder;
    binpick::v1::RecordedPlanPicks record;
    int64_t bytes = 0;
  };
  struct Folder {  // what is on disk in one cell folder (writer thread only)
    uint64_t next_sequence = 1;
    std::deque<std::pair<std::string, int64_t>> files;  // path, size; oldest first
    int64_t bytes = 0;
  };

  explicit CallRecorder(CallRecorderOptions options);
  void Enqueue(const binpick::v1::PlanPicksRequest& request, const grpc::Status& status,
               const binpick::v1::PlanPicksResponse& response, std::chrono::nanoseconds server_duration);
  void WriterLoop();
  void Write(Pending& pending);
  Folder& FolderState(const std::string& folder);
  void WriteFailed(const std::string& what);

  const CallRecorderOptions options_;
  mutable std::mutex mu_;
  std::condition_variable wake_, idle_;
  std::deque<Pending> queue_;
  int64_t pending_bytes_ = 0;
  bool writing_ = false, stop_ = false, error_logged_ = false;
  Counts counts_;
  std::map<std::string, Folder> folders_;  // writer thread only
  std::thread writer_;
};

}  // namespace binpick::server
