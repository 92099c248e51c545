#pragma once
// A clock that only moves when told to: SITL's lockstep clock and the tests' clock.
// waitUntilUs() jumps straight to the requested time, so the scheduler never sleeps in SITL.
#include "core/exec/clock.hpp"

namespace gatsbi::sim {

class SteppedClock final : public exec::Clock {
 public:
  explicit SteppedClock(exec::TimeUs start_us = 0) : now_us_(start_us) {}
  exec::TimeUs nowUs() const override { return now_us_; }
  void waitUntilUs(exec::TimeUs t_us) override {
    if (t_us > now_us_) now_us_ = t_us;
  }
  // Simulated work: a task under test "takes" dt_us.
  void advanceUs(exec::TimeUs dt_us) { now_us_ += dt_us > 0 ? dt_us : 0; }
  void setUs(exec::TimeUs t_us) {
    if (t_us > now_us_) now_us_ = t_us;
  }

 private:
  exec::TimeUs now_us_;
};

}  // namespace gatsbi::sim
