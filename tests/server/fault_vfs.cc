#include "tests/server/fault_vfs.h"

#include <sqlite3.h>

#include <cstdlib>

namespace binpick::testing {
namespace {

sqlite3_vfs* g_real = nullptr;  // the default VFS everything is forwarded to

// Our file object: our methods first, the real VFS's file right behind it (szOsFile covers both).
struct FaultFile {
  sqlite3_file base;
  int open_flags;
  sqlite3_file* real() { return reinterpret_cast<sqlite3_file*>(this + 1); }
};
FaultFile* Of(sqlite3_file* f) { return reinterpret_cast<FaultFile*>(f); }
sqlite3_file* Real(sqlite3_file* f) { return Of(f)->real(); }
bool Persistent(int flags) { return (flags & (SQLITE_OPEN_MAIN_DB | SQLITE_OPEN_WAL | SQLITE_OPEN_MAIN_JOURNAL)) != 0; }

int Close(sqlite3_file* f) { return Real(f)->pMethods->xClose(Real(f)); }
int Read(sqlite3_file* f, void* buf, int n, sqlite3_int64 off) { return Real(f)->pMethods->xRead(Real(f), buf, n, off); }
int Write(sqlite3_file* f, const void* buf, int n, sqlite3_int64 off) {
  if (!Persistent(Of(f)->open_flags)) return Real(f)->pMethods->xWrite(Real(f), buf, n, off);
  switch (FaultVfs::Get().OnWrite()) {
    case WriteFault::kNone:
      if ((Of(f)->open_flags & SQLITE_OPEN_MAIN_DB) != 0) FaultVfs::Get().OnDbWrite();
      return Real(f)->pMethods->xWrite(Real(f), buf, n, off);
    case WriteFault::kIoError:
      return SQLITE_IOERR_WRITE;
    case WriteFault::kDiskFull:
      return SQLITE_FULL;
    case WriteFault::kShortWrite:
      Real(f)->pMethods->xWrite(Real(f), buf, n / 2, off);
      return SQLITE_IOERR_WRITE;
  }
  return SQLITE_IOERR_WRITE;
}
int Truncate(sqlite3_file* f, sqlite3_int64 size) { return Real(f)->pMethods->xTruncate(Real(f), size); }
int Sync(sqlite3_file* f, int flags) {
  FaultVfs::Get().OnSync((Of(f)->open_flags & SQLITE_OPEN_WAL) != 0);
  return Real(f)->pMethods->xSync(Real(f), flags);
}
int FileSize(sqlite3_file* f, sqlite3_int64* size) { return Real(f)->pMethods->xFileSize(Real(f), size); }
int Lock(sqlite3_file* f, int level) { return Real(f)->pMethods->xLock(Real(f), level); }
int Unlock(sqlite3_file* f, int level) { return Real(f)->pMethods->xUnlock(Real(f), level); }
int CheckReservedLock(sqlite3_file* f, int* out) { return Real(f)->pMethods->xCheckReservedLock(Real(f), out); }
int FileControl(sqlite3_file* f, int op, void* arg) { return Real(f)->pMethods->xFileControl(Real(f), op, arg); }
int SectorSize(sqlite3_file* f) { return Real(f)->pMethods->xSectorSize(Real(f)); }
int DeviceCharacteristics(sqlite3_file* f) { return Real(f)->pMethods->xDeviceCharacteristics(Real(f)); }
int ShmMap(sqlite3_file* f, int region, int size, int extend, void volatile** p) {
  return Real(f)->pMethods->xShmMap(Real(f), region, size, extend, p);
}
int ShmLock(sqlite3_file* f, int offset, int n, int flags) { return Real(f)->pMethods->xShmLock(Real(f), offset, n, flags); }
void ShmBarrier(sqlite3_file* f) { Real(f)->pMethods->xShmBarrier(Real(f)); }
int ShmUnmap(sqlite3_file* f, int delete_flag) { return Real(f)->pMethods->xShmUnmap(Real(f), delete_flag); }
int Fetch(sqlite3_file* f, sqlite3_int64 off, int n, void** p) { return Real(f)->pMethods->xFetch(Real(f), off, n, p); }
int Unfetch(sqlite3_file* f, sqlite3_int64 off, void* p) { return Real(f)->pMethods->xUnfetch(Real(f), off, p); }

const sqlite3_io_methods kWithShm = {3,          Close,     Read,     Write,       Truncate,  Sync,
                                     FileSize,   Lock,      Unlock,   CheckReservedLock, FileControl,
                                     SectorSize, DeviceCharacteristics, ShmMap, ShmLock, ShmBarrier,
                                     ShmUnmap,   Fetch,     Unfetch};
const sqlite3_io_methods kWithoutShm = {1,        Close,    Read,   Write,      Truncate,          Sync,
                                        FileSize, Lock,     Unlock, CheckReservedLock, FileControl, SectorSize,
                                        DeviceCharacteristics, nullptr, nullptr,          nullptr,
                                        nullptr,  nullptr, nullptr};

int Open(sqlite3_vfs*, const char* name, sqlite3_file* f, int flags, int* out_flags) {
  FaultFile* file = Of(f);
  file->open_flags = flags;
  const int rc = g_real->xOpen(g_real, name, file->real(), flags, out_flags);
  file->base.pMethods = file->real()->pMethods == nullptr ? nullptr
                        : FaultVfs::Get().no_shared_memory() ? &kWithoutShm
                                                              : &kWithShm;
  return rc;
}
int Delete(sqlite3_vfs*, const char* name, int sync_dir) { return g_real->xDelete(g_real, name, sync_dir); }
int Access(sqlite3_vfs*, const char* name, int flags, int* out) { return g_real->xAccess(g_real, name, flags, out); }
int FullPathname(sqlite3_vfs*, const char* name, int n, char* out) {
  return g_real->xFullPathname(g_real, name, n, out);
}
void* DlOpen(sqlite3_vfs*, const char* name) { return g_real->xDlOpen(g_real, name); }
void DlError(sqlite3_vfs*, int n, char* out) { g_real->xDlError(g_real, n, out); }
void (*DlSym(sqlite3_vfs*, void* handle, const char* symbol))(void) { return g_real->xDlSym(g_real, handle, symbol); }
void DlClose(sqlite3_vfs*, void* handle) { g_real->xDlClose(g_real, handle); }
int Randomness(sqlite3_vfs*, int n, char* out) { return g_real->xRandomness(g_real, n, out); }
int Sleep(sqlite3_vfs*, int us) { return g_real->xSleep(g_real, us); }
int CurrentTime(sqlite3_vfs*, double* out) { return g_real->xCurrentTime(g_real, out); }
int GetLastError(sqlite3_vfs*, int n, char* out) { return g_real->xGetLastError(g_real, n, out); }
int CurrentTimeInt64(sqlite3_vfs*, sqlite3_int64* out) { return g_real->xCurrentTimeInt64(g_real, out); }

void Register() {
  g_real = sqlite3_vfs_find(nullptr);
  if (g_real == nullptr || g_real->iVersion < 2) abort();
  static sqlite3_vfs vfs = {};
  vfs.iVersion = 2;
  vfs.szOsFile = static_cast<int>(sizeof(FaultFile)) + g_real->szOsFile;
  vfs.mxPathname = g_real->mxPathname;
  vfs.zName = FaultVfs::kName;
  vfs.xOpen = Open;
  vfs.xDelete = Delete;
  vfs.xAccess = Access;
  vfs.xFullPathname = FullPathname;
  vfs.xDlOpen = DlOpen;
  vfs.xDlError = DlError;
  vfs.xDlSym = DlSym;
  vfs.xDlClose = DlClose;
  vfs.xRandomness = Randomness;
  vfs.xSleep = Sleep;
  vfs.xCurrentTime = CurrentTime;
  vfs.xGetLastError = GetLastError;
  vfs.xCurrentTimeInt64 = CurrentTimeInt64;
  if (sqlite3_vfs_register(&vfs, /*makeDflt=*/0) != SQLITE_OK) abort();
}

}  // namespace

FaultVfs& FaultVfs::Get() {
  static FaultVfs* instance = [] {
    auto* v = new FaultVfs();
    Register();
    return v;
  }();
  return *instance;
}

void FaultVfs::FailWritesAfter(int writes_before, WriteFault fault) {
  std::lock_guard<std::mutex> lock(mu_);
  fault_ = fault;
  writes_before_fault_ = writes_before;
}

void FaultVfs::PauseWrites() {
  std::lock_guard<std::mutex> lock(mu_);
  paused_ = true;
}

void FaultVfs::ReleaseWrites() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    paused_ = false;
  }
  released_.notify_all();
}

void FaultVfs::Clear() {
  ReleaseWrites();
  std::lock_guard<std::mutex> lock(mu_);
  writes_before_fault_ = -1;
  fault_ = WriteFault::kNone;
  failed_writes_ = 0;
  wal_syncs_ = 0;
  db_writes_ = 0;
  no_shm_ = false;
}

WriteFault FaultVfs::OnWrite() {
  std::unique_lock<std::mutex> lock(mu_);
  if (paused_) {
    ++blocked_writers_;
    released_.wait(lock, [&] { return !paused_; });
    --blocked_writers_;
  }
  if (writes_before_fault_ < 0) return WriteFault::kNone;
  if (writes_before_fault_ > 0) {
    --writes_before_fault_;
    return WriteFault::kNone;
  }
  ++failed_writes_;
  return fault_;
}

}  // namespace binpick::testing
