// gatsbi: the flight executive.
//   gatsbi --config FILE [--duration-s S]   fly (until SIGINT/SIGTERM, or S seconds)
//   gatsbi --check-config FILE              validate; exit 0, or 2 with one line per problem
//   gatsbi --version | --self-test | --help
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "core/exec/alloc_hooks.hpp"
#include "core/exec/arena.hpp"
#include "core/log/records.hpp"
#include "drivers/linux/background_sync.hpp"
#include "drivers/linux/file_storage.hpp"
#include "drivers/linux/memory.hpp"
#include "drivers/linux/monotonic_clock.hpp"
#include "drivers/linux/realtime.hpp"
#include "drivers/linux/serial_port.hpp"
#include "drivers/linux/udp_socket.hpp"
#include "firmware/setup.hpp"
#include "firmware/self_test.hpp"
#include "firmware/topology.hpp"
#include "firmware/version.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

// The autopilot's serial port as the topology sees it: kept open by maintain() (an unplugged
// adapter costs one failed open() per reopen interval, never a block), counters for the log.
class SerialUpkeep final : public gatsbi::firmware::TransportUpkeep {
 public:
  explicit SerialUpkeep(gatsbi::linux_io::SerialPort& port) : port_(port) {}
  void maintain(gatsbi::exec::TimeUs now_us) override { port_.maintain(now_us); }
  std::size_t describe(std::span<char> out) const override {
    const auto& c = port_.counters();
    using ull = unsigned long long;
    const int n = std::snprintf(out.data(), out.size(),
                                "open=%d bytes_in=%llu bytes_out=%llu disconnects=%llu reconnects=%llu "
                                "open_failures=%llu write_would_block=%llu partial_writes=%llu errors=%llu last_errno=%d",
                                port_.isOpen() ? 1 : 0, (ull)c.bytes_in, (ull)c.bytes_out, (ull)c.disconnects,
                                (ull)c.reconnects, (ull)c.open_failures, (ull)c.write_would_block,
                                (ull)c.partial_writes, (ull)c.errors, c.last_errno);
    if (n < 0) return 0;
    return static_cast<std::size_t>(n) < out.size() ? static_cast<std::size_t>(n) : out.size() - 1;
  }

 private:
  gatsbi::linux_io::SerialPort& port_;
};

// Opens one VLP-16 endpoint; on failure says why (flight goes on without it) and returns null.
gatsbi::exec::Datagram* openLidarSocket(gatsbi::linux_io::UdpSocket& socket, const gatsbi::config::Params& p,
                                        std::uint16_t port, const char* key, std::string& problem) {
  gatsbi::linux_io::UdpConfig c;
  c.bind_address = p.lidar.bind_address;
  c.port = port;
  c.sensor_address = p.lidar.sensor_address;
  const gatsbi::linux_io::UdpOpenResult r = socket.open(c);
  if (r.ok()) return &socket;
  problem = std::string("lidar socket ") + key + " " + p.lidar.bind_address + ":" + std::to_string(port) + ": " +
            gatsbi::linux_io::toString(r.error) + " (" + std::strerror(r.os_errno) + "); running without it";
  return nullptr;
}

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

  // The autopilot link: a failed first open is not fatal, maintain() keeps trying.
  linux_io::SerialPort serial;
  const linux_io::SerialOpenResult serial_open = serial.open({p.mavlink.device, p.mavlink.baud});
  SerialUpkeep serial_upkeep(serial);
  std::string serial_problem;
  if (!serial_open.ok()) {
    serial_problem = "mavlink.device " + p.mavlink.device + ": " + linux_io::toString(serial_open.error) + " (" +
                     std::strerror(serial_open.os_errno) + "); retrying every 0.5 s";
  }
  linux_io::UdpSocket lidar_data_socket, lidar_position_socket;
  std::string lidar_data_problem, lidar_position_problem;
  exec::Datagram* lidar_data = openLidarSocket(lidar_data_socket, p, p.lidar.udp_port, "lidar.udp_port", lidar_data_problem);
  exec::Datagram* lidar_position =
      openLidarSocket(lidar_position_socket, p, p.lidar.position_port, "lidar.position_port", lidar_position_problem);

  const auto unix_now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                               std::chrono::system_clock::now().time_since_epoch()).count();
  // fdatasync takes milliseconds: it runs on a thread of its own, never inside a frame.
  linux_io::BackgroundSync log_sync(log_file);
  firmware::PlatformIo io{clock, log_sync};
  io.autopilot = &serial;
  io.autopilot_upkeep = &serial_upkeep;
  io.lidar_data = lidar_data;
  io.lidar_position = lidar_position;
  io.signing_key = setup.signing_key ? &*setup.signing_key : nullptr;
  io.unix_time_at_clock_zero_us = static_cast<std::uint64_t>(unix_now_us - clock.nowUs());
  io.echo_events = true;
  io.detector_model_path = setup.detector_model_path;
  firmware::Topology topo(p, io, firmware::versionInfo().version);
  const auto problems = topo.build(setup.schedule);
  if (!problems.empty()) {
    std::fputs(config::formatProblems(setup.schedule_path, problems).c_str(), stderr);
    return 2;
  }
  topo.flightLog().writeConfig(clock.nowUs(), setup.config_text);
  topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, firmware::versionLine());
  topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, st.detail);
  // Real-time scheduling last, once everything that allocates or opens files at start-up is done.
  std::string realtime_problem;
  if (p.exec.realtime_priority > 0) {
    realtime_problem = linux_io::enableRealtime(static_cast<int>(p.exec.realtime_priority), true);
    if (!realtime_problem.empty()) realtime_problem = "exec.realtime_priority: " + realtime_problem + "; running without it";
  }
  for (const std::string* w : {&serial_problem, &lidar_data_problem, &lidar_position_problem, &realtime_problem}) {
    if (w->empty()) continue;
    topo.flightLog().writeText(clock.nowUs(), log::Severity::kWarning, *w);
    std::fprintf(stderr, "gatsbi: warning: %s\n", w->c_str());
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::printf("gatsbi: flying with %s, log %s, %zu tasks at %u Hz\n", config_path.c_str(), log_path.path.c_str(),
              topo.scheduler().taskCount(), p.exec.base_rate_hz);
  std::fflush(stdout);
  const auto check = topo.scheduler().start();
  if (!check.ok()) return 2;  // build() already checked; defensive
  const exec::TimeUs end_us = duration_s > 0 ? clock.nowUs() + static_cast<exec::TimeUs>(duration_s * 1e6) : -1;
  while (g_stop == 0 && (end_us < 0 || clock.nowUs() < end_us)) topo.scheduler().runFrame();

  exec::IoStatus flushed = topo.shutdown();
  if (flushed == exec::IoStatus::kOk) flushed = log_sync.syncNow();  // durable before we exit
  const linux_io::BackgroundSyncCounters sync_counters = log_sync.counters();
  std::printf("log sync: %llu syncs, %llu coalesced, %llu failed, slowest %lld us\n",
              static_cast<unsigned long long>(sync_counters.syncs), static_cast<unsigned long long>(sync_counters.coalesced),
              static_cast<unsigned long long>(sync_counters.failures), static_cast<long long>(sync_counters.max_sync_us));
  printCounters(topo.scheduler());
  {
    char text[1024];
    std::size_t n = topo.linkTask().describe(text);
    std::printf("mavlink: %.*s\n", static_cast<int>(n), text);
    n = serial_upkeep.describe(text);
    std::printf("mavlink_transport: %.*s\n", static_cast<int>(n), text);
    n = topo.lidarTelemetry().describe(text);
    std::printf("lidar: %.*s\n", static_cast<int>(n), text);
    const auto& m = topo.mission();
    const auto& mc = m.counters();
    std::printf("mission: phase %.*s, waypoints reached %llu, legs %llu (completed %llu, timed out %llu, blocked %llu), "
                "captures %llu, touchdowns %llu\n",
                static_cast<int>(firmware::toString(m.phase()).size()), firmware::toString(m.phase()).data(),
                static_cast<unsigned long long>(mc.waypoints_reached), static_cast<unsigned long long>(mc.legs),
                static_cast<unsigned long long>(mc.legs_completed), static_cast<unsigned long long>(mc.leg_timeouts),
                static_cast<unsigned long long>(mc.legs_blocked), static_cast<unsigned long long>(mc.captures),
                static_cast<unsigned long long>(mc.touchdowns));
  }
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
