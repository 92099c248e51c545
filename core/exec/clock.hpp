#pragma once
// Time is injected: nothing in core/ reads a clock, it asks the Clock it was handed.
// Flight uses drivers/linux MonotonicClock; SITL and tests use drivers/sim SteppedClock.
#include <cstdint>

namespace gatsbi::exec {

using TimeUs = std::int64_t;  // microseconds on the clock's own epoch

class Clock {
 public:
  virtual ~Clock() = default;
  virtual TimeUs nowUs() const = 0;
  // Returns once nowUs() >= t_us. A stepped clock jumps there (lockstep); a real clock sleeps.
  virtual void waitUntilUs(TimeUs t_us) = 0;
};

}  // namespace gatsbi::exec
