#include "drivers/linux/file_storage.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <string>
#include <string_view>

namespace gatsbi::linux_io {
namespace {

// A signal storm must not turn a write into an endless loop.
constexpr int kMaxEintrRetries = 1000;
constexpr mode_t kFileMode = 0644;

int openRetrying(const char* path, int flags, FileStorageCounters& counters) {
  for (int i = 0;; ++i) {
    const int fd = ::open(path, flags, kFileMode);
    if (fd >= 0 || errno != EINTR || i >= kMaxEintrRetries) return fd;
    ++counters.eintr_retries;
  }
}

// Makes a new directory entry durable: fsync of the directory that holds path.
int syncParentDirectory(const char* path) {
  const std::string_view p(path);
  const std::size_t slash = p.find_last_of('/');
  const std::string dir(slash == std::string_view::npos ? std::string_view(".") : p.substr(0, slash == 0 ? 1 : slash));
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return errno;
  int err = 0;
  if (::fsync(dfd) != 0) err = errno;
  ::close(dfd);
  return err;
}

}  // namespace

FileStorage::~FileStorage() { close(); }

void FileStorage::close() {
  if (fd_ >= 0) {
    ::close(fd_);  // not retried on EINTR: on Linux the descriptor is released either way
    fd_ = -1;
  }
}

exec::IoStatus FileStorage::fail(int err) {
  ++counters_.errors;
  counters_.last_errno = err;
  return err == EBADF ? exec::IoStatus::kClosed : exec::IoStatus::kError;
}

exec::IoStatus FileStorage::open(const char* path) {
  close();
  sync_failed_ = false;
  size_bytes_ = 0;
  constexpr int kFlags = O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC;
  bool created = true;
  int fd = openRetrying(path, kFlags | O_EXCL, counters_);
  if (fd < 0 && errno == EEXIST) {
    created = false;
    fd = openRetrying(path, kFlags, counters_);
  }
  if (fd < 0) return fail(errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return fail(err);
  }
  fd_ = fd;
  size_bytes_ = static_cast<std::uint64_t>(st.st_size);
  if (created) {
    // The file is usable even if this fails; the failure is counted so that it is seen.
    if (const int err = syncParentDirectory(path); err != 0) fail(err);
  }
  return exec::IoStatus::kOk;
}

exec::IoResult FileStorage::append(std::span<const std::uint8_t> bytes) {
  if (fd_ < 0) return {exec::IoStatus::kClosed, 0};
  const std::uint8_t* p = bytes.data();
  const std::size_t n = bytes.size();
  std::size_t done = 0;
  int eintr = 0;
  while (done < n) {
    const ssize_t w = ::write(fd_, p + done, n - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      if (done < n) ++counters_.partial_writes;
      eintr = 0;
      continue;
    }
    if (w < 0 && errno == EINTR && eintr < kMaxEintrRetries) {
      ++eintr;
      ++counters_.eintr_retries;
      continue;
    }
    // write() returning 0 for a non-empty request means no progress is possible: do not spin.
    const int err = w == 0 ? EIO : errno;
    if (done > 0) {
      int r = -1;
      for (int i = 0; i <= kMaxEintrRetries; ++i) {
        r = ::ftruncate(fd_, static_cast<off_t>(size_bytes_));
        if (r == 0 || errno != EINTR) break;
      }
      if (r == 0) {
        ++counters_.rollbacks;
      } else {
        ++counters_.rollback_failures;
        size_bytes_ += done;  // the partial bytes stay in the file
      }
    }
    return {fail(err), 0};
  }
  size_bytes_ += n;
  ++counters_.appends;
  counters_.bytes_appended += n;
  return {exec::IoStatus::kOk, n};
}

exec::IoStatus FileStorage::flush() {
  if (fd_ < 0) return exec::IoStatus::kClosed;
  if (sync_failed_) return fail(counters_.last_errno != 0 ? counters_.last_errno : EIO);
  for (int i = 0;; ++i) {
    if (::fdatasync(fd_) == 0) break;
    if (errno == EINTR && i < kMaxEintrRetries) {
      ++counters_.eintr_retries;
      continue;
    }
    const int err = errno;
    if (err != EBADF) sync_failed_ = true;
    return fail(err);
  }
  ++counters_.flushes;
  return exec::IoStatus::kOk;
}

}  // namespace gatsbi::linux_io
