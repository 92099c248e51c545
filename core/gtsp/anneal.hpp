#pragma once
// What Solver and CoverSolver share about their budget: how far one solve() call is through it
// (work or time, whichever is further along), the acceptance temperature that falls geometrically
// with it, and the work accounting (SolveMeter). Header-only, no allocation.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/exec/budget.hpp"

namespace gatsbi::gtsp {

class BudgetProgress {
 public:
  // At the start of a solve() call.
  void start(const exec::Budget& budget) {
    start_work_ = budget.workUsed();
    span_work_ = budget.workLimit() == exec::Budget::kNoWorkLimit ? 0 : budget.workLeft();
    span_us_ = 0;
    if (budget.hasDeadline()) {
      start_us_ = budget.clock()->nowUs();
      span_us_ = std::max<exec::TimeUs>(budget.deadlineUs() - start_us_, 1);
    }
    progress_ = 0.0;
  }
  // At each budget poll; stays 0 for an unlimited budget.
  void update(const exec::Budget& budget) {
    double f = 0.0;
    if (span_work_ > 0) f = static_cast<double>(budget.workUsed() - start_work_) / static_cast<double>(span_work_);
    if (span_us_ > 0) {
      const double ft = static_cast<double>(budget.clock()->nowUs() - start_us_) / static_cast<double>(span_us_);
      f = std::max(f, ft);
    }
    progress_ = std::clamp(f, 0.0, 1.0);
  }
  // The start temperature t0 while the budget is fresh, falling geometrically to end_fraction of
  // it as the budget runs out (long budgets explore, the end exploits). A budget without a work
  // limit or a deadline has no fraction: it stays at the midpoint. end_fraction outside (0, 1): t0.
  double temperature(double t0, double end_fraction) const {
    if (end_fraction <= 0.0 || end_fraction >= 1.0) return t0;
    const double f = span_work_ == 0 && span_us_ == 0 ? 0.5 : progress_;
    return t0 * std::pow(end_fraction, f);
  }

 private:
  std::uint64_t start_work_ = 0;
  std::uint64_t span_work_ = 0;
  exec::TimeUs start_us_ = 0;
  exec::TimeUs span_us_ = 0;
  double progress_ = 0.0;
};

// One solver's work accounting: units counted as the search does them (add), charged to the
// budget of the running solve() call every kPollWorkUnits (shouldStop polls), so the same seed and
// work budget give the same tour; and that call's progress for the annealing schedule.
class SolveMeter {
 public:
  static constexpr std::uint64_t kPollWorkUnits = 2048;

  // At the start of a solve() call, which charges `budget` until end().
  void begin(exec::Budget& budget) {
    budget_ = &budget;
    stop_ = false;
    progress_.start(budget);
    begin_work_ = work_;
    charged_ = work_;
  }
  void add(std::uint64_t units) { work_ += units; }
  // Charges what is not charged yet and reads whether the budget is exhausted.
  void poll() {
    if (budget_ == nullptr) return;
    budget_->charge(work_ - charged_);
    charged_ = work_;
    stop_ = budget_->exhausted();
    progress_.update(*budget_);
  }
  bool shouldStop() {
    if (work_ - charged_ >= kPollWorkUnits) poll();
    return stop_;
  }
  // At the end of the call (after a last poll()): the work it did.
  std::uint64_t end() {
    budget_ = nullptr;
    return work_ - begin_work_;
  }
  double temperature(double t0, double end_fraction) const { return progress_.temperature(t0, end_fraction); }

 private:
  exec::Budget* budget_ = nullptr;
  std::uint64_t work_ = 0;
  std::uint64_t charged_ = 0;
  std::uint64_t begin_work_ = 0;
  bool stop_ = false;
  BudgetProgress progress_;
};

}  // namespace gatsbi::gtsp
