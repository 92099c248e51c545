#pragma once
// FileStorage: exec::Storage over a POSIX file descriptor, for the flight log and the mission
// checkpoint. Appends go to the end of the file (O_APPEND); flush() is fdatasync().
//
// append() is all-or-error: the write loop retries on EINTR and continues after partial writes;
// if the write fails part way, the file is truncated back to where the append started, so the
// caller can simply retry the whole append later. One writer per file is assumed (the rollback
// would cut off another writer's bytes).
// After a failed fdatasync the kernel may have dropped the dirty pages, so durability can no
// longer be promised: every later flush() also reports kError (appends still go through).
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/exec/io.hpp"

namespace gatsbi::linux_io {

struct FileStorageCounters {
  std::uint64_t appends = 0;          // successful append() calls
  std::uint64_t bytes_appended = 0;
  std::uint64_t flushes = 0;          // successful flush() calls
  std::uint64_t errors = 0;           // failed open, append or flush calls
  std::uint64_t eintr_retries = 0;    // write or fdatasync interrupted by a signal, retried
  std::uint64_t partial_writes = 0;   // write() moved fewer bytes than asked, loop continued
  std::uint64_t rollbacks = 0;        // failed appends truncated back to their start
  std::uint64_t rollback_failures = 0;
  int last_errno = 0;                 // errno of the last failure, 0 if none
};

class FileStorage final : public exec::Storage {
 public:
  FileStorage() = default;
  ~FileStorage() override;
  FileStorage(const FileStorage&) = delete;
  FileStorage& operator=(const FileStorage&) = delete;

  // Opens (creating with mode 0644 if needed) path for appending. A newly created file also has
  // its directory entry synced, so that the file itself survives a power cut. Closes any file
  // already open first. kError (see counters().last_errno) when it cannot be opened.
  exec::IoStatus open(const char* path);
  void close();
  bool isOpen() const { return fd_ >= 0; }

  exec::IoResult append(std::span<const std::uint8_t> bytes) override;
  exec::IoStatus flush() override;

  // Size of the file: its size at open() plus what was appended since.
  std::uint64_t sizeBytes() const { return size_bytes_; }
  // The descriptor (-1 when closed), for BackgroundSync's fdatasync from its own thread.
  int fd() const { return fd_; }
  const FileStorageCounters& counters() const { return counters_; }

 private:
  exec::IoStatus fail(int err);

  int fd_ = -1;
  std::uint64_t size_bytes_ = 0;
  bool sync_failed_ = false;
  FileStorageCounters counters_;
};

}  // namespace gatsbi::linux_io
