// gatsbi: the flight executive.
//   gatsbi --config FILE [--duration-s S]   fly (until SIGINT/SIGTERM, or S seconds)
//   gatsbi --check-config FILE              validate; exit 0, or 2 with one line per problem
//   gatsbi --version | --self-test | --help
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "core/exec/alloc_hooks.hpp"
#include "core/exec/arena.hpp"
#include "core/log/records.hpp"
#include "drivers/linux/file_storage.hpp"
#include "drivers/linux/memory.hpp"
#include "drivers/linux/monotonic_clock.hpp"
#include "firmware/setup.hpp"
#include "firmware/self_test.hpp"
#include "firmware/topology.hpp"
#include "firmware/version.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

int usage(int code) {
  std::fprintf(code == 0 ? stdout : stderr,
               "usage: gatsbi --config FILE [--duration-s S]\n"
               "       gatsbi --check-config FILE\n"
               "       gatsbi --version\n"
               "       gatsbi --self-test\n");
  return code;
}

void printCounters(const gatsbi::exec::Scheduler& s) {
  std::printf("%-18s %-8s %8s %10s %8s %8s %8s %9s %6s\n", "task", "kind", "rate_hz", "runs", "min_us", "mean_us",
              "max_us", "overruns", "slips");
  for (std::size_t i = 0; i < s.taskCount(); ++i) {
    const auto& sp = s.spec(i);
    const auto& k = s.counters(i);
    std::printf("%-18.*s %-8s %8u %10llu %8u %8u %8u %9llu %6llu\n", static_cast<int>(sp.name.size()), sp.name.data(),
                sp.kind == gatsbi::exec::TaskKind::kFixed ? "fixed" : "anytime", sp.rate_hz,
                static_cast<unsigned long long>(k.runs), k.min_us, k.meanUs(), k.max_us,
                static_cast<unsigned long long>(k.overruns), static_cast<unsigned long long>(k.slips));
  }
  const auto& f = s.frameStats();
  std::printf("frames %llu, skipped %llu, max start jitter %lld us\n", static_cast<unsigned long long>(f.frames),
              static_cast<unsigned long long>(f.skipped_frames), static_cast<long long>(f.max_start_jitter_us));
}

int fly(const std::string& config_path, double duration_s) {
  using namespace gatsbi;
  firmware::LoadedSetup setup = firmware::loadSetup(config_path);
  if (!setup.ok()) {
    std::fputs(setup.report().c_str(), stderr);
    std::fprintf(stderr, "gatsbi: refusing to fly with an invalid configuration\n");
    return 2;
  }
  const config::Params& p = setup.params;

  // All heap from here on comes from the arena; the budget is the configuration's.
  const std::size_t arena_bytes = static_cast<std::size_t>(p.exec.memory_budget_mib) << 20;
  linux_io::Reservation mem = linux_io::reserveMemory(arena_bytes, false);
  if (mem.base == nullptr) {
    std::fprintf(stderr, "gatsbi: %s (exec.memory_budget_mib = %u)\n", mem.error.c_str(), p.exec.memory_budget_mib);
    return 1;
  }
  static exec::Arena arena;
  arena.reset(mem.base, mem.bytes);
  exec::installGlobalArena(&arena);

  const firmware::SelfTestResult st = firmware::runGeometrySelfTest();
  if (!st.ok) {
    std::fprintf(stderr, "gatsbi: self-test failed: %s\n", st.detail.c_str());
    return 1;
  }

  linux_io::FileStorage log_file;
  const firmware::LogPath log_path = firmware::openFlightLog(setup, log_file);
  if (!log_path.error.empty()) {
    std::fprintf(stderr, "gatsbi: %s\n", log_path.error.c_str());
    return 1;
  }
  linux_io::MonotonicClock clock;
  clock.setSpinUs(static_cast<exec::TimeUs>(p.exec.wake_spin_us));
  firmware::Topology topo(p, {clock, log_file}, firmware::versionInfo().version);
  const auto problems = topo.build(setup.schedule);
  if (!problems.empty()) {
    std::fputs(config::formatProblems(setup.schedule_path, problems).c_str(), stderr);
    return 2;
  }
  topo.flightLog().writeConfig(clock.nowUs(), setup.config_text);
  topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, firmware::versionLine());
  topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, st.detail);

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::printf("gatsbi: flying with %s, log %s, %zu tasks at %u Hz\n", config_path.c_str(), log_path.path.c_str(),
              topo.scheduler().taskCount(), p.exec.base_rate_hz);
  std::fflush(stdout);
  const auto check = topo.scheduler().start();
  if (!check.ok()) return 2;  // build() already checked; defensive
  const exec::TimeUs end_us = duration_s > 0 ? clock.nowUs() + static_cast<exec::TimeUs>(duration_s * 1e6) : -1;
  while (g_stop == 0 && (end_us < 0 || clock.nowUs() < end_us)) topo.scheduler().runFrame();

  const exec::IoStatus flushed = topo.shutdown();
  printCounters(topo.scheduler());
  const exec::ArenaStats a = exec::globalArenaStats();
  std::printf("arena: peak %.1f MiB of %.1f MiB, %llu refused\n", static_cast<double>(a.peak_bytes) / (1 << 20),
              static_cast<double>(a.capacity_bytes) / (1 << 20), static_cast<unsigned long long>(a.failures));
  std::printf("log: %s (%s)\n", log_path.path.c_str(), flushed == exec::IoStatus::kOk ? "flushed" : "FLUSH FAILED");
  return flushed == exec::IoStatus::kOk ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, check_path;
  double duration_s = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "gatsbi: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--version") {
      std::printf("%s\n", gatsbi::firmware::versionLine().c_str());
      return 0;
    } else if (a == "--self-test") {
      const auto r = gatsbi::firmware::runGeometrySelfTest();
      std::printf("%s\n", r.detail.c_str());
      return r.ok ? 0 : 1;
    } else if (a == "--help" || a == "-h") {
      return usage(0);
    } else if (a == "--config") {
      config_path = value("--config");
    } else if (a == "--check-config") {
      check_path = value("--check-config");
    } else if (a == "--duration-s") {
      char* end = nullptr;
      duration_s = std::strtod(value("--duration-s"), &end);
      if (end == nullptr || *end != '\0' || !(duration_s > 0)) {
        std::fprintf(stderr, "gatsbi: --duration-s needs a positive number of seconds\n");
        return 2;
      }
    } else {
      std::fprintf(stderr, "gatsbi: unknown argument '%s'\n", argv[i]);
      return usage(2);
    }
  }
  if (!check_path.empty()) {
    const auto setup = gatsbi::firmware::loadSetup(check_path);
    if (!setup.ok()) {
      std::fputs(setup.report().c_str(), stderr);
      return 2;
    }
    std::printf("%s: valid (%zu scheduled tasks)\n", check_path.c_str(), setup.schedule.size());
    return 0;
  }
  if (!config_path.empty()) return fly(config_path, duration_s);
  return usage(2);
}
