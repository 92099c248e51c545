#pragma once
// Anytime work is bounded by a Budget: a deadline on a Clock, a number of work units, or both.
// SITL counts work units so that runs are reproducible byte for byte; flight adds a deadline.
#include <cstdint>
#include <limits>

#include "core/exec/clock.hpp"

namespace gatsbi::exec {

class Budget {
 public:
  static constexpr std::uint64_t kNoWorkLimit = std::numeric_limits<std::uint64_t>::max();
  static constexpr TimeUs kNoDeadline = std::numeric_limits<TimeUs>::max();

  static Budget unlimited() { return Budget(nullptr, kNoDeadline, kNoWorkLimit); }
  static Budget work(std::uint64_t units) { return Budget(nullptr, kNoDeadline, units); }
  static Budget time(const Clock& clock, TimeUs duration_us) {
    return Budget(&clock, clock.nowUs() + duration_us, kNoWorkLimit);
  }
  static Budget until(const Clock& clock, TimeUs deadline_us) {
    return Budget(&clock, deadline_us, kNoWorkLimit);
  }
  static Budget both(const Clock& clock, TimeUs duration_us, std::uint64_t units) {
    return Budget(&clock, clock.nowUs() + duration_us, units);
  }

  Budget(const Clock* clock, TimeUs deadline_us, std::uint64_t work_limit)
      : clock_(clock), deadline_us_(deadline_us), work_limit_(work_limit) {}

  // Records units of work done; cheap (no clock read).
  void charge(std::uint64_t units = 1) { work_used_ += units; }

  // True once the work limit is reached or the deadline has passed.
  bool exhausted() const {
    if (work_used_ >= work_limit_) return true;
    return clock_ != nullptr && deadline_us_ != kNoDeadline && clock_->nowUs() >= deadline_us_;
  }

  std::uint64_t workUsed() const { return work_used_; }
  std::uint64_t workLimit() const { return work_limit_; }
  std::uint64_t workLeft() const { return work_used_ >= work_limit_ ? 0 : work_limit_ - work_used_; }
  TimeUs deadlineUs() const { return deadline_us_; }
  bool hasDeadline() const { return clock_ != nullptr && deadline_us_ != kNoDeadline; }
  // The clock the deadline is on (nullptr for a work-only budget), so a caller can cut a slice.
  const Clock* clock() const { return clock_; }
  // A budget for part of this one: at most `units` of the work left and `duration_us` of the
  // time left. Charge the parent with slice.workUsed() afterwards.
  Budget slice(std::uint64_t units, TimeUs duration_us) const {
    const std::uint64_t w = units < workLeft() ? units : workLeft();
    if (!hasDeadline()) return Budget(nullptr, kNoDeadline, w);
    const TimeUs end_us = clock_->nowUs() + duration_us;
    return Budget(clock_, end_us < deadline_us_ ? end_us : deadline_us_, w);
  }
  // A slice for work counted in finer units, `per` of them to one of this budget's (a solver that
  // counts edge evaluations, a few ns each, under a scheduler unit of ~100 ns): at most `units`
  // fine units and what is left here times `per`; the same deadline. Charge this budget back
  // with chargeFine(slice.workUsed(), per).
  Budget sliceFine(std::uint64_t units, std::uint64_t per) const {
    if (per == 0) per = 1;
    const std::uint64_t left = workLeft();
    const std::uint64_t fine_left = work_limit_ == kNoWorkLimit || left > kNoWorkLimit / per ? kNoWorkLimit : left * per;
    return Budget(hasDeadline() ? clock_ : nullptr, hasDeadline() ? deadline_us_ : kNoDeadline, units < fine_left ? units : fine_left);
  }
  // Records fine units of work as this budget's units, rounded up (any work costs at least one).
  void chargeFine(std::uint64_t fine_units, std::uint64_t per) {
    if (per == 0) per = 1;
    charge(fine_units / per + (fine_units % per != 0 ? 1 : 0));
  }
  // Time left before the deadline (kNoDeadline when there is none); never negative.
  TimeUs timeLeftUs() const {
    if (!hasDeadline()) return kNoDeadline;
    const TimeUs left = deadline_us_ - clock_->nowUs();
    return left > 0 ? left : 0;
  }

 private:
  const Clock* clock_;
  TimeUs deadline_us_;
  std::uint64_t work_limit_;
  std::uint64_t work_used_ = 0;
};

}  // namespace gatsbi::exec
