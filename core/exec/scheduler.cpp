#include "core/exec/scheduler.hpp"

#include <algorithm>

namespace gatsbi::exec {

std::string_view toString(ScheduleError e) {
  switch (e) {
    case ScheduleError::kOk: return "ok";
    case ScheduleError::kTableFull: return "more tasks than the scheduler's capacity";
    case ScheduleError::kDuplicateName: return "task name appears twice";
    case ScheduleError::kZeroRate: return "fixed task with rate 0 Hz";
    case ScheduleError::kRateAboveBase: return "fixed task rate above the base rate";
    case ScheduleError::kRateNotDivisor: return "task rate does not divide the base rate";
    case ScheduleError::kZeroBudget: return "task budget is 0 us";
    case ScheduleError::kFrameOverbooked: return "fixed budgets due in one frame exceed the frame minus its margin";
    case ScheduleError::kBadBaseRate: return "base rate must be 1..10000 Hz";
    case ScheduleError::kBadMargin: return "frame margin must be 0..90 %";
  }
  return "unknown";
}

Scheduler::Scheduler(Clock& clock, std::uint32_t base_rate_hz, std::uint32_t margin_pct)
    : clock_(clock),
      base_rate_hz_(base_rate_hz),
      margin_pct_(margin_pct),
      frame_us_(base_rate_hz == 0 ? 0 : 1'000'000ULL / base_rate_hz) {}

ScheduleError Scheduler::add(const TaskSpec& spec, Task& task) {
  if (count_ >= kMaxTasks) return ScheduleError::kTableFull;
  for (std::size_t i = 0; i < count_; ++i) {
    if (slots_[i].spec.name == spec.name) return ScheduleError::kDuplicateName;
  }
  Slot& s = slots_[count_];
  s.spec = spec;
  s.task = &task;
  s.divisor = (spec.kind == TaskKind::kFixed && spec.rate_hz > 0) ? std::max<std::uint32_t>(1, base_rate_hz_ / spec.rate_hz) : 1;
  s.counters = TaskCounters{};
  ++count_;
  // Keep table order: stable by 'order', then insertion.
  std::stable_sort(slots_.begin(), slots_.begin() + static_cast<std::ptrdiff_t>(count_),
                   [](const Slot& a, const Slot& b) { return a.spec.order < b.spec.order; });
  return ScheduleError::kOk;
}

ScheduleCheck Scheduler::check() const {
  ScheduleCheck c;
  if (base_rate_hz_ == 0 || base_rate_hz_ > 10'000) {
    c.error = ScheduleError::kBadBaseRate;
    return c;
  }
  if (margin_pct_ > 90) {
    c.error = ScheduleError::kBadMargin;
    return c;
  }
  c.frame_limit_us = frame_us_ * (100 - margin_pct_) / 100;
  for (std::size_t i = 0; i < count_; ++i) {
    const TaskSpec& t = slots_[i].spec;
    if (t.budget_us == 0) return {ScheduleError::kZeroBudget, t.name, 0, c.frame_limit_us};
    if (t.kind != TaskKind::kFixed) continue;
    if (t.rate_hz == 0) return {ScheduleError::kZeroRate, t.name, 0, c.frame_limit_us};
    if (t.rate_hz > base_rate_hz_) return {ScheduleError::kRateAboveBase, t.name, 0, c.frame_limit_us};
    if (base_rate_hz_ % t.rate_hz != 0) return {ScheduleError::kRateNotDivisor, t.name, 0, c.frame_limit_us};
  }
  // The schedule repeats every lcm of the divisors, which divides the base rate: check each frame
  // of one second (at most base_rate_hz frames, each a pass over at most kMaxTasks rows).
  for (std::uint32_t f = 0; f < base_rate_hz_; ++f) {
    std::uint64_t sum = 0;
    for (std::size_t i = 0; i < count_; ++i) {
      if (slots_[i].spec.kind == TaskKind::kFixed && f % slots_[i].divisor == 0) sum += slots_[i].spec.budget_us;
    }
    c.worst_frame_us = std::max(c.worst_frame_us, sum);
  }
  if (c.worst_frame_us > c.frame_limit_us) c.error = ScheduleError::kFrameOverbooked;
  return c;
}

ScheduleCheck Scheduler::start() {
  ScheduleCheck c = check();
  if (!c.ok()) return c;
  t0_us_ = clock_.nowUs();
  next_frame_ = 0;
  started_ = true;
  return c;
}

void Scheduler::account(Slot& slot, TimeUs start_us, TimeUs end_us) {
  TaskCounters& k = slot.counters;
  const auto dt = static_cast<std::uint32_t>(std::max<TimeUs>(0, end_us - start_us));
  if (k.runs == 0 || dt < k.min_us) k.min_us = dt;
  if (dt > k.max_us) k.max_us = dt;
  k.total_us += dt;
  ++k.runs;
  if (dt > slot.spec.budget_us) ++k.overruns;
}

void Scheduler::runTask(Slot& slot, Budget& budget, TimeUs frame_end_us) {
  const TimeUs start_us = clock_.nowUs();
  // A fixed task due in this frame that cannot even start before the frame ends has slipped; it
  // still runs (fixed tasks run in every period they are due), late.
  if (slot.spec.kind == TaskKind::kFixed && start_us >= frame_end_us) ++slot.counters.slips;
  slot.task->run(budget);
  account(slot, start_us, clock_.nowUs());
}

std::uint64_t Scheduler::runFrame() {
  if (!started_) start();
  const TimeUs ideal_us = t0_us_ + static_cast<TimeUs>(next_frame_ * frame_us_);
  clock_.waitUntilUs(ideal_us);
  TimeUs now_us = clock_.nowUs();

  // Fell behind by whole frames: skip them (catching up would only make later frames late too)
  // and charge a slip to every fixed task that was due in a skipped frame.
  if (now_us >= ideal_us + static_cast<TimeUs>(frame_us_)) {
    const auto behind = static_cast<std::uint64_t>(now_us - ideal_us) / frame_us_;
    for (std::uint64_t f = next_frame_; f < next_frame_ + behind; ++f) {
      for (std::size_t i = 0; i < count_; ++i) {
        Slot& s = slots_[i];
        if (s.spec.kind == TaskKind::kFixed && f % s.divisor == 0) ++s.counters.slips;
      }
    }
    frame_stats_.skipped_frames += behind;
    next_frame_ += behind;
  }
  const std::uint64_t frame = next_frame_++;
  const TimeUs frame_start_us = t0_us_ + static_cast<TimeUs>(frame * frame_us_);
  const TimeUs frame_end_us = frame_start_us + static_cast<TimeUs>(frame_us_);
  const std::int64_t jitter_us = now_us - frame_start_us;
  frame_stats_.last_start_jitter_us = jitter_us;
  frame_stats_.max_start_jitter_us = std::max(frame_stats_.max_start_jitter_us, jitter_us);
  ++frame_stats_.frames;
  if (jitter_hook_ != nullptr) jitter_hook_(jitter_ctx_, jitter_us);

  for (std::size_t i = 0; i < count_; ++i) {
    Slot& s = slots_[i];
    if (s.spec.kind != TaskKind::kFixed || frame % s.divisor != 0) continue;
    Budget b = Budget::time(clock_, s.spec.budget_us);
    runTask(s, b, frame_end_us);
  }

  // Anytime tasks share the rest of the frame, less the margin, in table order: each gets an
  // equal part of what is left when its turn comes, capped by its own budget.
  const TimeUs usable_end_us = frame_end_us - static_cast<TimeUs>(frame_us_ * margin_pct_ / 100);
  std::size_t anytime_left = 0;
  for (std::size_t i = 0; i < count_; ++i) anytime_left += slots_[i].spec.kind == TaskKind::kAnytime ? 1 : 0;
  for (std::size_t i = 0; i < count_ && anytime_left > 0; ++i) {
    Slot& s = slots_[i];
    if (s.spec.kind != TaskKind::kAnytime) continue;
    now_us = clock_.nowUs();
    const TimeUs left_us = usable_end_us - now_us;
    --anytime_left;
    if (left_us <= 0) continue;  // no time left this frame: resume next frame (not a slip)
    const TimeUs share_us = std::min<TimeUs>(left_us / static_cast<TimeUs>(anytime_left + 1), s.spec.budget_us);
    Budget b = work_units_per_us_ != 0
                   ? Budget::work(static_cast<std::uint64_t>(share_us) * work_units_per_us_)
                   : Budget::until(clock_, now_us + share_us);
    runTask(s, b, frame_end_us);
  }
  return frame;
}

}  // namespace gatsbi::exec
