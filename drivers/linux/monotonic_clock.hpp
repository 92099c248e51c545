#pragma once
// The flight clock: CLOCK_MONOTONIC in microseconds since the clock object was made, and an
// absolute sleep (clock_nanosleep TIMER_ABSTIME) so that frame starts do not drift.
#include "core/exec/clock.hpp"

namespace gatsbi::linux_io {

class MonotonicClock final : public exec::Clock {
 public:
  MonotonicClock();
  exec::TimeUs nowUs() const override;
  void waitUntilUs(exec::TimeUs t_us) override;
  // Spin for the last spin_us before a deadline (trades CPU for wake-up jitter); 0 disables.
  void setSpinUs(exec::TimeUs spin_us) { spin_us_ = spin_us; }

 private:
  static exec::TimeUs rawUs();
  exec::TimeUs epoch_us_;
  exec::TimeUs spin_us_ = 0;
};

}  // namespace gatsbi::linux_io
