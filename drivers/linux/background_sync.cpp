#include "drivers/linux/background_sync.hpp"

#include <unistd.h>

#include <cerrno>
#include <chrono>

namespace gatsbi::linux_io {

BackgroundSync::BackgroundSync(FileStorage& file) : file_(file), thread_([this] { loop(); }) {}

BackgroundSync::~BackgroundSync() {
  syncNow();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

exec::IoStatus BackgroundSync::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counters_.requests;
  if (requested_ > completed_) ++counters_.coalesced;
  else ++requested_;
  wake_.notify_one();
  if (file_.fd() < 0) return exec::IoStatus::kClosed;
  return failed_ ? exec::IoStatus::kError : exec::IoStatus::kOk;
}

exec::IoStatus BackgroundSync::syncNow() {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::uint64_t target = ++requested_;
  wake_.notify_one();
  done_.wait(lock, [&] { return completed_ >= target || stop_; });
  if (file_.fd() < 0) return exec::IoStatus::kClosed;
  return failed_ ? exec::IoStatus::kError : exec::IoStatus::kOk;
}

BackgroundSyncCounters BackgroundSync::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

void BackgroundSync::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || requested_ > completed_; });
    if (stop_ && requested_ <= completed_) return;
    const std::uint64_t target = requested_;
    const int fd = file_.fd();
    lock.unlock();
    // fdatasync on the shared descriptor is safe beside the scheduler thread's write()s; this
    // thread touches none of FileStorage's own state.
    const auto t0 = std::chrono::steady_clock::now();
    int err = 0;
    if (fd >= 0) {
      while (::fdatasync(fd) != 0) {
        if (errno == EINTR) continue;
        err = errno;
        break;
      }
    }
    const auto dt_us = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count();
    lock.lock();
    if (fd >= 0 && err == 0) {
      ++counters_.syncs;
    } else if (fd >= 0) {
      ++counters_.failures;
      counters_.last_errno = err;
      failed_ = true;
    }
    if (dt_us > counters_.max_sync_us) counters_.max_sync_us = dt_us;
    completed_ = target;
    done_.notify_all();
  }
}

}  // namespace gatsbi::linux_io
