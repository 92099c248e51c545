#include "core/exec/scheduler.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "drivers/sim/stepped_clock.hpp"

namespace gatsbi::exec {
namespace {

// A task that records when it ran and pretends to take cost_us of simulated time.
class RecordingTask : public Task {
 public:
  RecordingTask(sim::SteppedClock& clock, std::string name, std::vector<std::string>* trace, TimeUs cost_us = 0)
      : cost_us_(cost_us), clock_(clock), name_(std::move(name)), trace_(trace) {}
  void run(Budget& budget) override {
    starts_us.push_back(clock_.nowUs());
    last_budget_left_us = budget.timeLeftUs();
    last_work_limit = budget.workLimit();
    if (trace_ != nullptr) trace_->push_back(name_);
    clock_.advanceUs(cost_us_);
  }
  std::vector<TimeUs> starts_us;
  TimeUs last_budget_left_us = 0;
  std::uint64_t last_work_limit = 0;
  TimeUs cost_us_;

 private:
  sim::SteppedClock& clock_;
  std::string name_;
  std::vector<std::string>* trace_;
};

// An anytime task that works in 100 us steps until its budget says stop, and remembers progress.
class AnytimeTask : public Task {
 public:
  explicit AnytimeTask(sim::SteppedClock& clock) : clock_(clock) {}
  void run(Budget& budget) override {
    ++calls;
    while (!budget.exhausted()) {
      clock_.advanceUs(100);
      budget.charge();
      ++steps;
    }
  }
  int calls = 0;
  int steps = 0;

 private:
  sim::SteppedClock& clock_;
};

TEST(Scheduler, RunsEachTaskAtItsRateInTableOrder) {
  sim::SteppedClock clock;
  Scheduler s(clock, 100, 20);
  std::vector<std::string> trace;
  RecordingTask fast(clock, "fast", &trace), slow(clock, "slow", &trace), mid(clock, "mid", &trace);
  ASSERT_EQ(s.add({"slow", 10, 100, TaskKind::kFixed, 1}, slow), ScheduleError::kOk);
  ASSERT_EQ(s.add({"fast", 100, 100, TaskKind::kFixed, 0}, fast), ScheduleError::kOk);
  ASSERT_EQ(s.add({"mid", 50, 100, TaskKind::kFixed, 2}, mid), ScheduleError::kOk);
  ASSERT_TRUE(s.start().ok());
  for (int i = 0; i < 100; ++i) s.runFrame();
  EXPECT_EQ(fast.starts_us.size(), 100u);
  EXPECT_EQ(mid.starts_us.size(), 50u);
  EXPECT_EQ(slow.starts_us.size(), 10u);
  // Frame 0 runs all three in 'order' order, not insertion order.
  ASSERT_GE(trace.size(), 3u);
  EXPECT_EQ(trace[0], "fast");
  EXPECT_EQ(trace[1], "slow");
  EXPECT_EQ(trace[2], "mid");
  // Frames start exactly on the 10 ms grid with a stepped clock.
  for (std::size_t i = 0; i < fast.starts_us.size(); ++i) EXPECT_EQ(fast.starts_us[i], static_cast<TimeUs>(i) * 10'000);
  for (std::size_t i = 0; i < slow.starts_us.size(); ++i) EXPECT_EQ(slow.starts_us[i], static_cast<TimeUs>(i) * 100'000);
  EXPECT_EQ(s.frameStats().frames, 100u);
  EXPECT_EQ(s.frameStats().skipped_frames, 0u);
}

TEST(Scheduler, RejectsRatesThatDoNotDivideTheBaseRate) {
  sim::SteppedClock clock;
  RecordingTask t(clock, "t", nullptr);
  {
    Scheduler s(clock, 100, 20);
    s.add({"t", 30, 100, TaskKind::kFixed, 0}, t);
    const auto c = s.check();
    EXPECT_EQ(c.error, ScheduleError::kRateNotDivisor);
    EXPECT_EQ(c.task, "t");
    EXPECT_FALSE(s.start().ok());
  }
  {
    Scheduler s(clock, 100, 20);
    s.add({"t", 200, 100, TaskKind::kFixed, 0}, t);
    EXPECT_EQ(s.check().error, ScheduleError::kRateAboveBase);
  }
  {
    Scheduler s(clock, 100, 20);
    s.add({"t", 0, 100, TaskKind::kFixed, 0}, t);
    EXPECT_EQ(s.check().error, ScheduleError::kZeroRate);
  }
  {
    Scheduler s(clock, 100, 20);
    s.add({"t", 10, 0, TaskKind::kFixed, 0}, t);
    EXPECT_EQ(s.check().error, ScheduleError::kZeroBudget);
  }
  {
    Scheduler s(clock, 0, 20);
    EXPECT_EQ(s.check().error, ScheduleError::kBadBaseRate);
  }
  {
    Scheduler s(clock, 100, 95);
    EXPECT_EQ(s.check().error, ScheduleError::kBadMargin);
  }
}

TEST(Scheduler, RejectsDuplicateNamesAndAFullTable) {
  sim::SteppedClock clock;
  RecordingTask t(clock, "t", nullptr);
  Scheduler s(clock, 100, 20);
  EXPECT_EQ(s.add({"a", 10, 10, TaskKind::kFixed, 0}, t), ScheduleError::kOk);
  EXPECT_EQ(s.add({"a", 10, 10, TaskKind::kFixed, 0}, t), ScheduleError::kDuplicateName);
  static std::vector<std::string> names;
  names.clear();
  for (std::size_t i = 0; i < Scheduler::kMaxTasks; ++i) names.push_back("n" + std::to_string(i));
  std::size_t added = 1;
  for (std::size_t i = 0; i < Scheduler::kMaxTasks; ++i) {
    if (s.add({names[i], 10, 10, TaskKind::kFixed, 0}, t) == ScheduleError::kOk) ++added;
    else EXPECT_EQ(s.add({names[i], 10, 10, TaskKind::kFixed, 0}, t), ScheduleError::kTableFull);
  }
  EXPECT_EQ(added, Scheduler::kMaxTasks);
}

TEST(Scheduler, ChecksThatFixedBudgetsFitTheWorstFrameWithMargin) {
  sim::SteppedClock clock;
  RecordingTask a(clock, "a", nullptr), b(clock, "b", nullptr);
  Scheduler s(clock, 100, 20);  // 10 ms frame, 8 ms bookable
  s.add({"a", 100, 5000, TaskKind::kFixed, 0}, a);
  s.add({"b", 10, 3000, TaskKind::kFixed, 1}, b);  // frame 0: 8000 us: fits exactly
  auto c = s.check();
  EXPECT_TRUE(c.ok());
  EXPECT_EQ(c.worst_frame_us, 8000u);
  EXPECT_EQ(c.frame_limit_us, 8000u);
  RecordingTask d(clock, "d", nullptr);
  s.add({"d", 5, 1, TaskKind::kFixed, 2}, d);  // 8001 us in frame 0
  c = s.check();
  EXPECT_EQ(c.error, ScheduleError::kFrameOverbooked);
  EXPECT_EQ(c.worst_frame_us, 8001u);
}

TEST(Scheduler, CountsExecutionTimeAndOverruns) {
  sim::SteppedClock clock;
  Scheduler s(clock, 100, 20);
  RecordingTask t(clock, "t", nullptr, 300);
  s.add({"t", 100, 500, TaskKind::kFixed, 0}, t);
  ASSERT_TRUE(s.start().ok());
  for (int i = 0; i < 5; ++i) s.runFrame();
  t.cost_us_ = 700;  // over its 500 us budget
  for (int i = 0; i < 3; ++i) s.runFrame();
  const auto& k = s.counters(0);
  EXPECT_EQ(k.runs, 8u);
  EXPECT_EQ(k.min_us, 300u);
  EXPECT_EQ(k.max_us, 700u);
  EXPECT_EQ(k.meanUs(), (5u * 300 + 3u * 700) / 8);
  EXPECT_EQ(k.overruns, 3u);
  EXPECT_EQ(k.slips, 0u);
  // The fixed task sees its own budget as the time limit.
  EXPECT_EQ(t.last_budget_left_us, 500);
}

TEST(Scheduler, CountsSlipsWhenAFrameIsMissed) {
  sim::SteppedClock clock;
  Scheduler s(clock, 100, 20);
  RecordingTask fast(clock, "fast", nullptr), slow(clock, "slow", nullptr);
  s.add({"fast", 100, 500, TaskKind::kFixed, 0}, fast);
  s.add({"slow", 50, 500, TaskKind::kFixed, 1}, slow);
  ASSERT_TRUE(s.start().ok());
  s.runFrame();  // frame 0 at t=0
  // Something stalls the executive until t = 35 ms: frames 1 and 2 are lost, frame 3 runs 5 ms late.
  clock.advanceUs(35'000);
  const auto f = s.runFrame();
  EXPECT_EQ(f, 3u);
  EXPECT_EQ(s.frameStats().skipped_frames, 2u);
  EXPECT_EQ(s.counters(0).slips, 2u);   // fast was due in frames 1 and 2
  EXPECT_EQ(s.counters(1).slips, 1u);   // slow was due in frame 2
  EXPECT_EQ(s.frameStats().last_start_jitter_us, 5'000);
  EXPECT_EQ(s.counters(0).runs, 2u);
}

TEST(Scheduler, CountsASlipWhenAFixedTaskStartsAfterItsFrameEnded) {
  sim::SteppedClock clock;
  Scheduler s(clock, 100, 0);
  RecordingTask hog(clock, "hog", nullptr, 12'000), victim(clock, "victim", nullptr);
  s.add({"hog", 100, 5000, TaskKind::kFixed, 0}, hog);
  s.add({"victim", 100, 1000, TaskKind::kFixed, 1}, victim);
  ASSERT_TRUE(s.start().ok());
  s.runFrame();
  EXPECT_EQ(s.counters(0).overruns, 1u);
  EXPECT_EQ(s.counters(1).slips, 1u);
  EXPECT_EQ(victim.starts_us.size(), 1u);  // a late fixed task still runs
}

TEST(Scheduler, HandsTheRestOfTheFrameToAnytimeTasksAndTheyResume) {
  sim::SteppedClock clock;
  Scheduler s(clock, 100, 20);
  RecordingTask fixed(clock, "fixed", nullptr, 2000);
  AnytimeTask any(clock);
  s.add({"fixed", 100, 3000, TaskKind::kFixed, 0}, fixed);
  s.add({"any", 0, 100'000, TaskKind::kAnytime, 1}, any);
  ASSERT_TRUE(s.start().ok());
  s.runFrame();
  // Frame is 10 ms, margin 2 ms, fixed took 2 ms: 6 ms for the anytime task in 100 us steps.
  EXPECT_EQ(any.calls, 1);
  EXPECT_EQ(any.steps, 60);
  s.runFrame();
  EXPECT_EQ(any.calls, 2);
  EXPECT_EQ(any.steps, 120);
  // It never pushed the next frame late.
  EXPECT_EQ(s.frameStats().max_start_jitter_us, 0);
  EXPECT_EQ(s.counters(0).slips, 0u);
}

TEST(Scheduler, SplitsTheRestBetweenAnytimeTasksAndHonoursTheirCap) {
  sim::SteppedClock clock;
  Scheduler s(clock, 100, 0);
  AnytimeTask a(clock), b(clock), capped(clock);
  s.add({"a", 0, 100'000, TaskKind::kAnytime, 0}, a);
  s.add({"b", 0, 100'000, TaskKind::kAnytime, 1}, b);
  ASSERT_TRUE(s.start().ok());
  s.runFrame();
  EXPECT_EQ(a.steps, 50);
  EXPECT_EQ(b.steps, 50);
  Scheduler s2(clock, 100, 0);
  s2.add({"capped", 0, 1'000, TaskKind::kAnytime, 0}, capped);
  ASSERT_TRUE(s2.start().ok());
  s2.runFrame();
  EXPECT_EQ(capped.steps, 10);  // its own budget (1 ms) caps the share
}

TEST(Scheduler, LockstepGivesAnytimeTasksWorkUnitsInsteadOfADeadline) {
  sim::SteppedClock clock;
  Scheduler s(clock, 100, 20);
  RecordingTask any(clock, "any", nullptr);
  s.add({"any", 0, 100'000, TaskKind::kAnytime, 0}, any);
  s.setAnytimeWorkUnitsPerUs(3);
  ASSERT_TRUE(s.start().ok());
  s.runFrame();
  EXPECT_EQ(any.last_work_limit, 8000u * 3);
  EXPECT_EQ(any.last_budget_left_us, Budget::kNoDeadline);
}

TEST(Budget, WorkAndTimeLimits) {
  sim::SteppedClock clock(1000);
  Budget w = Budget::work(3);
  EXPECT_FALSE(w.exhausted());
  w.charge(2);
  EXPECT_FALSE(w.exhausted());
  EXPECT_EQ(w.workLeft(), 1u);
  w.charge();
  EXPECT_TRUE(w.exhausted());
  Budget t = Budget::time(clock, 500);
  EXPECT_FALSE(t.exhausted());
  EXPECT_EQ(t.timeLeftUs(), 500);
  clock.advanceUs(499);
  EXPECT_FALSE(t.exhausted());
  clock.advanceUs(1);
  EXPECT_TRUE(t.exhausted());
  EXPECT_EQ(t.timeLeftUs(), 0);
  Budget both = Budget::both(clock, 1000, 2);
  both.charge(2);
  EXPECT_TRUE(both.exhausted());
  EXPECT_FALSE(Budget::unlimited().exhausted());
  // A slice never outlasts its parent, in work or in time.
  Budget parent = Budget::both(clock, 1000, 100);
  parent.charge(40);
  Budget s1 = parent.slice(500, 5000);
  EXPECT_EQ(s1.workLimit(), 60u);
  EXPECT_EQ(s1.deadlineUs(), parent.deadlineUs());
  Budget s2 = parent.slice(10, 200);
  EXPECT_EQ(s2.workLimit(), 10u);
  EXPECT_EQ(s2.deadlineUs(), clock.nowUs() + 200);
  EXPECT_EQ(s2.clock(), &clock);
  EXPECT_EQ(Budget::work(5).slice(3, 100).clock(), nullptr);
  EXPECT_FALSE(Budget::unlimited().hasDeadline());
}

TEST(Budget, FineSliceScalesTheWorkLeftAndChargesBackRoundedUp) {
  sim::SteppedClock clock(1000);
  Budget parent = Budget::both(clock, 1000, 100);
  parent.charge(40);
  Budget fine = parent.sliceFine(1'000'000, 32);  // 60 units left = 1920 fine units
  EXPECT_EQ(fine.workLimit(), 1920u);
  EXPECT_EQ(fine.deadlineUs(), parent.deadlineUs());
  EXPECT_EQ(parent.sliceFine(100, 32).workLimit(), 100u);  // its own cap when smaller
  fine.charge(65);
  parent.chargeFine(fine.workUsed(), 32);  // 65 fine units: 2.03 units, charged 3
  EXPECT_EQ(parent.workUsed(), 43u);
  parent.chargeFine(0, 32);
  EXPECT_EQ(parent.workUsed(), 43u);
  // No work limit stays none, however fine; nor does a huge one overflow.
  EXPECT_EQ(Budget::unlimited().sliceFine(Budget::kNoWorkLimit, 32).workLimit(), Budget::kNoWorkLimit);
  EXPECT_EQ(Budget::work(Budget::kNoWorkLimit / 2).sliceFine(Budget::kNoWorkLimit, 32).workLimit(), Budget::kNoWorkLimit);
  EXPECT_EQ(Budget::work(5).sliceFine(1000, 0).workLimit(), 5u);  // 0 is taken as 1
  EXPECT_EQ(Budget::work(5).sliceFine(1000, 4).clock(), nullptr);
}

}  // namespace
}  // namespace gatsbi::exec
