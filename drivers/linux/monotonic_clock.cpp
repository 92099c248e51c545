#include "drivers/linux/monotonic_clock.hpp"

#include <cerrno>
#include <ctime>

namespace gatsbi::linux_io {

exec::TimeUs MonotonicClock::rawUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<exec::TimeUs>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

MonotonicClock::MonotonicClock() : epoch_us_(rawUs()) {}

exec::TimeUs MonotonicClock::nowUs() const { return rawUs() - epoch_us_; }

void MonotonicClock::waitUntilUs(exec::TimeUs t_us) {
  const exec::TimeUs sleep_until_us = t_us - spin_us_;
  if (nowUs() < sleep_until_us) {
    const exec::TimeUs abs_us = sleep_until_us + epoch_us_;
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(abs_us / 1'000'000);
    ts.tv_nsec = static_cast<long>((abs_us % 1'000'000) * 1000);
    // A signal (SIGINT for shutdown) interrupts the sleep; resume it: frames are short and the
    // caller checks its stop flag every frame.
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  while (nowUs() < t_us) {
  }
}

}  // namespace gatsbi::linux_io
