#pragma once
// BackgroundSync: an exec::Storage over a FileStorage whose flush() never blocks the scheduler.
//
// append() writes into the page cache in the caller's thread (microseconds: the data then
// survives a crash of the process); flush() only asks a thread of its own to fdatasync() the file
// and returns at once with the outcome of the last sync that finished. On the companion computer
// an fdatasync takes milliseconds (up to 6.5 ms seen on the bench), which inside a 10 ms frame
// would overrun the log_flush task and delay every task after it. What a power cut can lose grows
// by at most one sync: the records appended since the last sync that completed.
//
// A failed sync is sticky (durability can no longer be promised after the kernel dropped dirty
// pages): every later flush() reports kError, and the caller records it.
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>

#include "core/exec/io.hpp"
#include "drivers/linux/file_storage.hpp"

namespace gatsbi::linux_io {

struct BackgroundSyncCounters {
  std::uint64_t requests = 0;   // flush() calls
  std::uint64_t syncs = 0;      // fdatasync calls that succeeded
  std::uint64_t coalesced = 0;  // requests that found a sync already pending
  std::uint64_t failures = 0;
  std::int64_t max_sync_us = 0; // slowest sync seen
  int last_errno = 0;
};

class BackgroundSync final : public exec::Storage {
 public:
  explicit BackgroundSync(FileStorage& file);
  ~BackgroundSync() override;  // syncs once more, then stops the thread
  BackgroundSync(const BackgroundSync&) = delete;
  BackgroundSync& operator=(const BackgroundSync&) = delete;

  exec::IoResult append(std::span<const std::uint8_t> bytes) override { return file_.append(bytes); }
  exec::IoStatus flush() override;
  // Blocks until everything appended so far is synced (shutdown).
  exec::IoStatus syncNow();

  BackgroundSyncCounters counters() const;

 private:
  void loop();

  FileStorage& file_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  std::uint64_t requested_ = 0;  // generation asked for
  std::uint64_t completed_ = 0;  // generation synced
  bool failed_ = false;
  bool stop_ = false;
  BackgroundSyncCounters counters_;
  std::thread thread_;
};

}  // namespace gatsbi::linux_io
