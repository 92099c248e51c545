// gatsbi-bench sched: the real scheduler on the real monotonic clock at 100 Hz, with synthetic
// fixed tasks that burn their nominal time and an anytime task that fills the rest of every
// frame. Reports frame-start jitter percentiles, slips and overruns.
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/exec/scheduler.hpp"
#include "drivers/linux/monotonic_clock.hpp"
#include "drivers/linux/realtime.hpp"
#include "tools/bench/bench.hpp"

namespace gatsbi::bench {
namespace {

// Burns work_us of CPU (a fixed task's real work stands in here).
class BurnTask : public exec::Task {
 public:
  BurnTask(const exec::Clock& clock, exec::TimeUs work_us) : clock_(clock), work_us_(work_us) {}
  void run(exec::Budget&) override {
    const exec::TimeUs end = clock_.nowUs() + work_us_;
    while (clock_.nowUs() < end) sink_ = sink_ * 1664525u + 1013904223u;
  }

 private:
  const exec::Clock& clock_;
  exec::TimeUs work_us_;
  volatile std::uint32_t sink_ = 1;
};

// Fills whatever the scheduler hands it, polling the budget between small work units.
class FillTask : public exec::Task {
 public:
  void run(exec::Budget& budget) override {
    while (!budget.exhausted()) {
      for (int i = 0; i < 64; ++i) sink_ = sink_ * 1664525u + 1013904223u;
      budget.charge();
    }
  }

 private:
  volatile std::uint32_t sink_ = 1;
};

struct JitterLog {
  std::vector<std::int64_t> samples_us;
  static void hook(void* ctx, std::int64_t jitter_us) {
    auto* self = static_cast<JitterLog*>(ctx);
    if (self->samples_us.size() < self->samples_us.capacity()) self->samples_us.push_back(jitter_us);
  }
};

std::int64_t percentile(std::vector<std::int64_t> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace

int runSched(const Args& args) {
  const double seconds = std::atof(args.option("--seconds", "10").c_str());
  const auto rate_hz = static_cast<std::uint32_t>(std::atoi(args.option("--rate-hz", "100").c_str()));
  const auto spin_us = static_cast<exec::TimeUs>(std::atoi(args.option("--spin-us", "200").c_str()));
  const int rt_priority = std::atoi(args.option("--rt-priority", "0").c_str());
  JsonLines out(args.option("--json"));
  if (!out.ok() || seconds <= 0 || rate_hz == 0) {
    std::fprintf(stderr, "gatsbi-bench sched: bad arguments (need --seconds > 0, --rate-hz > 0, a writable --json)\n");
    return 2;
  }
  if (rt_priority > 0) {
    const std::string e = linux_io::enableRealtime(rt_priority, true);
    if (!e.empty()) {
      std::fprintf(stderr, "gatsbi-bench sched: %s\n", e.c_str());
      return 2;
    }
  }
  linux_io::MonotonicClock clock;
  clock.setSpinUs(spin_us);
  exec::Scheduler sched(clock, rate_hz, 20);
  // A table shaped like the flight one: drivers and link every frame, slower map and telemetry.
  BurnTask lidar(clock, 300), link(clock, 150), setpoint(clock, 100), map(clock, 2000), telemetry(clock, 200), log(clock, 300);
  FillTask planner;
  sched.add({"lidar_rx", rate_hz, 500, exec::TaskKind::kFixed, 0}, lidar);
  sched.add({"mavlink_link", rate_hz, 300, exec::TaskKind::kFixed, 1}, link);
  sched.add({"setpoint_stream", std::min<std::uint32_t>(rate_hz, 20), 300, exec::TaskKind::kFixed, 2}, setpoint);
  sched.add({"map_integrate", std::min<std::uint32_t>(rate_hz, 10), 3000, exec::TaskKind::kFixed, 3}, map);
  sched.add({"log_flush", std::min<std::uint32_t>(rate_hz, 10), 1000, exec::TaskKind::kFixed, 4}, log);
  sched.add({"telemetry", 1, 500, exec::TaskKind::kFixed, 5}, telemetry);
  sched.add({"planner", 0, 1'000'000, exec::TaskKind::kAnytime, 10}, planner);
  const exec::ScheduleCheck check = sched.start();
  if (!check.ok()) {
    std::fprintf(stderr, "gatsbi-bench sched: table rejected: %s (%.*s)\n", std::string(exec::toString(check.error)).c_str(),
                 static_cast<int>(check.task.size()), check.task.data());
    return 2;
  }
  JitterLog jitter;
  const auto frames = static_cast<std::uint64_t>(seconds * rate_hz);
  jitter.samples_us.reserve(frames);
  sched.setJitterHook(&JitterLog::hook, &jitter);
  for (std::uint64_t f = 0; f < frames; ++f) sched.runFrame();

  std::uint64_t slips = 0, overruns = 0;
  char buf[512];
  for (std::size_t i = 0; i < sched.taskCount(); ++i) {
    const auto& s = sched.spec(i);
    const auto& k = sched.counters(i);
    slips += s.kind == exec::TaskKind::kFixed ? k.slips : 0;
    overruns += k.overruns;
    std::snprintf(buf, sizeof buf,
                  "{\"task\": \"%.*s\", \"kind\": \"%s\", \"rate_hz\": %u, \"budget_us\": %u, \"runs\": %" PRIu64
                  ", \"min_us\": %u, \"mean_us\": %u, \"max_us\": %u, \"overruns\": %" PRIu64 ", \"slips\": %" PRIu64 "}",
                  static_cast<int>(s.name.size()), s.name.data(), s.kind == exec::TaskKind::kFixed ? "fixed" : "anytime",
                  s.rate_hz, s.budget_us, k.runs, k.min_us, k.meanUs(), k.max_us, k.overruns, k.slips);
    out.line(buf);
    std::printf("%s\n", buf);
  }
  const auto p50 = percentile(jitter.samples_us, 50), p99 = percentile(jitter.samples_us, 99);
  const auto max = jitter.samples_us.empty() ? 0 : *std::max_element(jitter.samples_us.begin(), jitter.samples_us.end());
  std::snprintf(buf, sizeof buf,
                "{\"suite\": \"sched\", \"rate_hz\": %u, \"seconds\": %.1f, \"frames\": %" PRIu64 ", \"jitter_p50_us\": %" PRId64
                ", \"jitter_p99_us\": %" PRId64 ", \"jitter_max_us\": %" PRId64 ", \"slips\": %" PRIu64 ", \"overruns\": %" PRIu64
                ", \"skipped_frames\": %" PRIu64 ", \"spin_us\": %" PRId64 ", \"rt_priority\": %d}",
                rate_hz, seconds, sched.frameStats().frames, p50, p99, max, slips, overruns, sched.frameStats().skipped_frames,
                static_cast<std::int64_t>(spin_us), rt_priority);
  out.line(buf);
  std::printf("%s\n", buf);
  return 0;
}

}  // namespace gatsbi::bench
