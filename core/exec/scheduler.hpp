#pragma once
// Fixed-rate cyclic executive driven by one table (config/schedule.toml).
//
// Frame k starts at t0 + k * frame_us. In each frame the fixed tasks due in it run in table
// order; then the anytime tasks share what is left of the frame (minus the margin) through a
// Budget and resume where they stopped in the next frame. The clock is injected: flight waits on
// the monotonic clock, SITL steps it (lockstep).
//
// Accounting, per task: runs, min/max/mean execution time, overruns (a run longer than its budget)
// and slips (a due run that did not start inside the frame it was due in, or a frame skipped
// because the executive fell more than a frame behind). Per frame: start jitter.
#include <array>
#include <cstdint>
#include <string_view>

#include "core/exec/budget.hpp"
#include "core/exec/clock.hpp"

namespace gatsbi::exec {

enum class TaskKind : std::uint8_t { kFixed, kAnytime };

class Task {
 public:
  virtual ~Task() = default;
  // Fixed tasks: the budget is informational (their time limit); do the frame's work and return.
  // Anytime tasks: work until budget.exhausted(), then return; called again next frame.
  virtual void run(Budget& budget) = 0;
};

struct TaskSpec {
  std::string_view name;  // must outlive the scheduler (table strings, literals)
  std::uint32_t rate_hz = 0;   // fixed tasks: must divide the base rate; anytime: ignored (every frame)
  std::uint32_t budget_us = 0;
  TaskKind kind = TaskKind::kFixed;
  std::int32_t order = 0;      // lower runs first
};

struct TaskCounters {
  std::uint64_t runs = 0;
  std::uint64_t total_us = 0;
  std::uint32_t min_us = 0;
  std::uint32_t max_us = 0;
  std::uint64_t overruns = 0;
  std::uint64_t slips = 0;
  std::uint32_t meanUs() const { return runs == 0 ? 0 : static_cast<std::uint32_t>(total_us / runs); }
};

enum class ScheduleError : std::uint8_t {
  kOk = 0,
  kTableFull,           // more than kMaxTasks
  kDuplicateName,
  kZeroRate,
  kRateAboveBase,       // fixed task faster than the base rate
  kRateNotDivisor,      // base rate not a multiple of the task rate
  kZeroBudget,
  kFrameOverbooked,     // fixed budgets due in one frame exceed the frame minus its margin
  kBadBaseRate,
  kBadMargin,
};
std::string_view toString(ScheduleError e);

struct ScheduleCheck {
  ScheduleError error = ScheduleError::kOk;
  std::string_view task;              // the offending task, if any
  std::uint64_t worst_frame_us = 0;   // largest sum of fixed budgets due in one frame
  std::uint64_t frame_limit_us = 0;   // frame length minus margin
  bool ok() const { return error == ScheduleError::kOk; }
};

struct FrameStats {
  std::uint64_t frames = 0;
  std::uint64_t skipped_frames = 0;   // frames the executive fell behind by and did not run
  std::int64_t last_start_jitter_us = 0;
  std::int64_t max_start_jitter_us = 0;
};

class Scheduler {
 public:
  static constexpr std::size_t kMaxTasks = 32;

  // margin_pct of every frame stays unbooked (fixed budgets) and unused (anytime deadline).
  Scheduler(Clock& clock, std::uint32_t base_rate_hz, std::uint32_t margin_pct);

  // Adds a task; the table is checked as a whole by check() (also called by start()).
  ScheduleError add(const TaskSpec& spec, Task& task);
  ScheduleCheck check() const;

  // Anchors frame 0 at the clock's now. Refuses to start an invalid table.
  ScheduleCheck start();
  // Waits for the next frame's start, then runs it. Returns the frame index that ran.
  std::uint64_t runFrame();

  // Lockstep (SITL): when non-zero, anytime tasks get a work-unit budget of share_us × this
  // instead of a deadline, so runs do not depend on how fast the host is.
  void setAnytimeWorkUnitsPerUs(std::uint32_t units) { work_units_per_us_ = units; }

  // Optional observer of each frame's start jitter (actual start − ideal start), e.g. for a benchmark.
  using JitterHook = void (*)(void* ctx, std::int64_t jitter_us);
  void setJitterHook(JitterHook hook, void* ctx) { jitter_hook_ = hook; jitter_ctx_ = ctx; }

  std::size_t taskCount() const { return count_; }
  const TaskSpec& spec(std::size_t i) const { return slots_[i].spec; }
  const TaskCounters& counters(std::size_t i) const { return slots_[i].counters; }
  const FrameStats& frameStats() const { return frame_stats_; }
  std::uint64_t frameUs() const { return frame_us_; }
  std::uint32_t baseRateHz() const { return base_rate_hz_; }

 private:
  struct Slot {
    TaskSpec spec;
    Task* task = nullptr;
    std::uint32_t divisor = 1;  // runs in frames where frame % divisor == 0
    TaskCounters counters;
  };
  void runTask(Slot& slot, Budget& budget, TimeUs frame_end_us);
  void account(Slot& slot, TimeUs start_us, TimeUs end_us);

  Clock& clock_;
  std::uint32_t base_rate_hz_;
  std::uint32_t margin_pct_;
  std::uint64_t frame_us_;
  std::array<Slot, kMaxTasks> slots_{};
  std::size_t count_ = 0;
  bool started_ = false;
  TimeUs t0_us_ = 0;
  std::uint64_t next_frame_ = 0;
  FrameStats frame_stats_{};
  std::uint32_t work_units_per_us_ = 0;
  JitterHook jitter_hook_ = nullptr;
  void* jitter_ctx_ = nullptr;
};

}  // namespace gatsbi::exec
