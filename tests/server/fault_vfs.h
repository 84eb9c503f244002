#pragma once
// FaultVfs: an SQLite VFS for tests that forwards to the default one and, on command, makes writes fail (I/O
// error, disk full, or a short write that puts half the bytes on disk and then fails), blocks them until
// released, counts syncs per file kind, or offers no shared memory (so WAL cannot be set). Selected per
// connection by name (StoreOptions::vfs = FaultVfs::kName). One process-wide instance; thread-safe.

#include <atomic>
#include <condition_variable>
#include <mutex>

namespace binpick::testing {

enum class WriteFault {
  kNone,
  kIoError,     // the write returns SQLITE_IOERR_WRITE, nothing written
  kDiskFull,    // SQLITE_FULL, nothing written
  kShortWrite,  // the first half of the buffer is written, then SQLITE_IOERR_WRITE
};

class FaultVfs {
 public:
  static constexpr char kName[] = "binpick_fault";
  // Registers the VFS (once) and returns the instance.
  static FaultVfs& Get();

  // From the next write on, `writes_before` writes go through, then every write fails with `fault` until Clear.
  void FailWritesAfter(int writes_before, WriteFault fault);
  // Every write blocks until ReleaseWrites (or Clear).
  void PauseWrites();
  void ReleaseWrites();
  // Back to plain forwarding; counters reset.
  void Clear();
  // WAL needs the VFS's shared-memory methods: without them journal_mode=WAL answers "delete".
  void SetNoSharedMemory(bool no_shm) { no_shm_ = no_shm; }

  int failed_writes() const { return failed_writes_; }
  int blocked_writers() const { return blocked_writers_; }
  int wal_syncs() const { return wal_syncs_; }
  int db_writes() const { return db_writes_; }

  // Called by the VFS's file methods: what this write should do.
  WriteFault OnWrite();
  void OnSync(bool wal) {
    if (wal) ++wal_syncs_;
  }
  void OnDbWrite() { ++db_writes_; }
  bool no_shared_memory() const { return no_shm_; }

 private:
  FaultVfs() = default;
  std::atomic<int> writes_before_fault_{-1};  // -1: no fault armed
  std::atomic<WriteFault> fault_{WriteFault::kNone};
  std::atomic<int> failed_writes_{0}, blocked_writers_{0}, wal_syncs_{0}, db_writes_{0};
  std::atomic<bool> no_shm_{false};
  std::mutex mu_;
  std::condition_variable released_;
  bool paused_ = false;
};

}  // namespace binpick::testing
