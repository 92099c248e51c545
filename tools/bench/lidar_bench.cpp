// gatsbi-bench lidar: the flight receive path (UdpSocket → Vlp16Receiver → ScanAssembler, run by
// the real Scheduler as the 100 Hz lidar_rx task) fed over loopback UDP by a sender thread that
// replays a real VLP-16 capture at the dual-return packet rate and at 3× that rate.
//
// Every data packet is sequence-tagged through its timestamp field (µs past the hour := seq ×
// kTagStep_us; the decoder and the assembler accept any timestamp, so the packet stays valid), so
// loss is counted per packet, not inferred from totals. The receiver's CPU share is its thread's
// CPU time (CLOCK_THREAD_CPUTIME_ID) over the wall time of the run, sleeping included: the share of
// one core the lidar_rx task costs. Traffic stays on 127.0.0.1.
#include <dirent.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "core/exec/scheduler.hpp"
#include "drivers/linux/monotonic_clock.hpp"
#include "drivers/linux/udp_socket.hpp"
#include "drivers/vlp16/bytes.hpp"
#include "drivers/vlp16/capture.hpp"
#include "drivers/vlp16/receiver.hpp"
#include "tools/bench/bench.hpp"

namespace gatsbi::bench {
namespace {

constexpr double kDualReturnPacketsPerS = 1508.0;  // VLP-16 manual: 754 single, ~1508 dual
constexpr std::uint32_t kTagStep_us = 663;         // ≈ 1 / 1508 s, so the tagged times look real
constexpr std::uint32_t kLidarRxRateHz = 100;      // config/schedule.toml
constexpr std::uint32_t kLidarRxBudgetUs = 2000;
constexpr std::uint32_t kSchedulerMarginPct = 10;
constexpr std::int64_t kSenderLeadInNs = 50'000'000;   // the receiver runs a few frames first
constexpr std::int64_t kGraceNs = 300'000'000;         // after the last send, for stragglers
constexpr std::uint16_t kLoopbackSenderPort = 0;       // ephemeral
constexpr std::uint32_t kLoopback = 0x7F000001;        // 127.0.0.1

std::int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
std::int64_t threadCpuNs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
void sleepUntilNs(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// The default capture: shared/data/lidar/nebula_vlp16_*.pcap (the dual-return recording), looked
// for beside the source tree (the bench runs from the repository root or from the build tree).
std::string findDefaultCapture() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("GATSBI_SHARED_DIR")) dirs.push_back(std::string(env) + "/data/lidar");
  dirs.push_back("../shared/data/lidar");
  char exe[4096] = {};
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    std::string p(exe, static_cast<std::size_t>(n));
    for (int up = 0; up < 6; ++up) {
      const auto slash = p.rfind('/');
      if (slash == std::string::npos || slash == 0) break;
      p.resize(slash);
      dirs.push_back(p + "/../shared/data/lidar");
    }
  }
  for (const std::string& d : dirs) {
    DIR* dir = ::opendir(d.c_str());
    if (dir == nullptr) continue;
    std::string found;
    while (const dirent* e = ::readdir(dir)) {
      const std::string name = e->d_name;
      if (name.rfind("nebula_vlp16_", 0) == 0 && name.size() > 5 &&
          name.compare(name.size() - 5, 5, ".pcap") == 0) {
        found = d + "/" + name;
        break;
      }
    }
    ::closedir(dir);
    if (!found.empty()) return found;
  }
  return {};
}

struct Capture {
  std::vector<std::uint8_t> file;
  std::vector<std::span<const std::uint8_t>> data;      // 1206-byte payloads
  std::vector<std::span<const std::uint8_t>> position;  // 512-byte payloads
};

bool loadCapture(const std::string& path, Capture& out, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot open " + path;
    return false;
  }
  out.file.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  vlp16::CaptureReader reader;
  if (reader.open(out.file) != vlp16::CaptureError::kNone) {
    char text[256];
    reader.describeError(text, sizeof text);
    error = path + ": " + text;
    return false;
  }
  vlp16::CapturePayload p;
  while (reader.next(p) == vlp16::CaptureError::kNone) {
    if (p.bytes.size() == vlp16::kDataPacketBytes) out.data.push_back(p.bytes);
    if (p.bytes.size() == vlp16::kPositionPacketBytes) out.position.push_back(p.bytes);
  }
  if (out.data.empty()) {
    error = path + ": no 1206-byte data packets";
    return false;
  }
  return true;
}

// Sits between the socket and the receiver and reads the sequence tag of every data packet.
class SequenceProbe final : public exec::Datagram {
 public:
  SequenceProbe(exec::Datagram& inner, std::size_t expected) : inner_(inner), seen_(expected, 0) {}
  exec::IoResult receive(std::span<std::uint8_t> out) override {
    const exec::IoResult r = inner_.receive(out);
    if (r.status == exec::IoStatus::kOk && r.bytes == vlp16::kDataPacketBytes) {
      const std::uint64_t seq = vlp16::bytes::le32(out.data() + vlp16::kTimestampOffset) / kTagStep_us;
      if (seq >= seen_.size()) {
        ++out_of_range_;
      } else if (seen_[seq] != 0) {
        ++duplicates_;
      } else {
        seen_[seq] = 1;
        ++unique_;
        if (seq < next_) ++reordered_;
        next_ = std::max(next_, seq + 1);
      }
    }
    return r;
  }
  exec::IoResult send(std::span<const std::uint8_t> in) override { return inner_.send(in); }
  std::uint64_t unique() const { return unique_; }
  std::uint64_t duplicates() const { return duplicates_; }
  std::uint64_t reordered() const { return reordered_; }
  std::uint64_t outOfRange() const { return out_of_range_; }

 private:
  exec::Datagram& inner_;
  std::vector<std::uint8_t> seen_;  // claimed before the run
  std::uint64_t unique_ = 0, duplicates_ = 0, reordered_ = 0, out_of_range_ = 0;
  std::uint64_t next_ = 0;
};

class CountingScans final : public vlp16::ScanSink {
 public:
  void onScan(const vlp16::Scan& scan) override {
    ++scans;
    complete += scan.complete ? 1 : 0;
    points += scan.points.size();
  }
  std::uint64_t scans = 0, complete = 0, points = 0;
};

struct SenderResult {
  std::uint64_t sent = 0;
  std::uint64_t position_sent = 0;
  std::uint64_t would_block = 0;
  std::uint64_t errors = 0;
  std::uint64_t max_burst = 0;  // packets sent in one wake-up (catch-up after a late wake)
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  std::int64_t cpu_ns = 0;
};

// Replays the capture at rate_pps: packet k is due at start + k / rate; each wake-up sends what is
// due, then sleeps (absolute) until the next packet's time. Position packets, if the capture has
// any, go to the position port at their own share of the rate.
void sendPaced(const Capture& capture, std::uint16_t data_port, std::uint16_t position_port,
               double rate_pps, std::uint64_t total, std::int64_t start_ns, SenderResult& result) {
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);  // pace to the µs, not the default 50 µs slack
  linux_io::UdpSocket tx;
  linux_io::UdpConfig config;
  config.bind_address = "127.0.0.1";
  config.port = kLoopbackSenderPort;
  config.queue_slots = 1;
  config.batch = 1;
  config.receive_buffer_bytes = 0;
  if (!tx.open(config).ok()) {
    result.errors = total;
    return;
  }
  std::array<std::uint8_t, vlp16::kDataPacketBytes> packet{};
  const double period_ns = 1e9 / rate_pps;
  // Position packets at the capture's own data:position ratio.
  const std::uint64_t position_every =
      capture.position.empty() ? 0 : std::max<std::uint64_t>(1, capture.data.size() / capture.position.size());
  const std::int64_t cpu0 = threadCpuNs();
  sleepUntilNs(start_ns);
  result.start_ns = monotonicNs();
  std::uint64_t seq = 0;
  while (seq < total) {
    const std::int64_t now = monotonicNs();
    const auto due = std::min<std::uint64_t>(
        total, static_cast<std::uint64_t>(static_cast<double>(now - start_ns) / period_ns) + 1);
    std::uint64_t burst = 0;
    while (seq < due) {
      const auto& src = capture.data[seq % capture.data.size()];
      std::memcpy(packet.data(), src.data(), packet.size());
      const std::uint32_t tag = static_cast<std::uint32_t>((seq * kTagStep_us) % vlp16::kMicrosecondsPerHour);
      packet[vlp16::kTimestampOffset + 0] = static_cast<std::uint8_t>(tag);
      packet[vlp16::kTimestampOffset + 1] = static_cast<std::uint8_t>(tag >> 8);
      packet[vlp16::kTimestampOffset + 2] = static_cast<std::uint8_t>(tag >> 16);
      packet[vlp16::kTimestampOffset + 3] = static_cast<std::uint8_t>(tag >> 24);
      const exec::IoResult r = tx.sendTo(kLoopback, data_port, packet);
      if (r.status == exec::IoStatus::kWouldBlock) {
        ++result.would_block;
        break;  // retried on the next wake-up
      }
      if (r.status != exec::IoStatus::kOk) ++result.errors;  // counted as lost by the receiver
      if (position_every != 0 && seq % position_every == 0) {
        const auto& pos = capture.position[(seq / position_every) % capture.position.size()];
        if (tx.sendTo(kLoopback, position_port, pos).status == exec::IoStatus::kOk) ++result.position_sent;
      }
      ++seq;
      ++burst;
    }
    result.max_burst = std::max(result.max_burst, burst);
    if (seq < total) sleepUntilNs(start_ns + static_cast<std::int64_t>(static_cast<double>(seq) * period_ns));
  }
  result.end_ns = monotonicNs();
  result.sent = seq;
  result.cpu_ns = threadCpuNs() - cpu0;
}

struct RunResult {
  double multiplier = 1;
  double target_pps = 0;
  double seconds = 0;
  SenderResult sender;
  std::uint64_t received = 0;  // unique data packets seen by the receiver
  std::uint64_t duplicates = 0, reordered = 0, out_of_range = 0;
  double packets_per_s = 0;
  double loss_pct = 0;
  double cpu_pct = 0;
  double sender_cpu_pct = 0;
  double cpu_us_per_packet = 0;
  linux_io::UdpCounters udp{};
  linux_io::UdpOpenResult udp_open{};
  vlp16::ReceiverCounters rx{};
  std::uint64_t decode_rejected = 0;
  std::uint64_t scans = 0, complete_scans = 0, points = 0;
  exec::TaskCounters task{};
  std::uint64_t frames = 0, skipped_frames = 0;
  std::int64_t max_jitter_us = 0;
  std::string error;
};

RunResult runOnce(const Capture& capture, double multiplier, double seconds) {
  RunResult out;
  out.multiplier = multiplier;
  out.target_pps = kDualReturnPacketsPerS * multiplier;
  out.seconds = seconds;
  const auto total = static_cast<std::uint64_t>(out.target_pps * seconds + 0.5);

  // Receiver side, as firmware/ would wire it: sockets bound to the loopback address, accepting
  // the "sensor" address only (the sender binds 127.0.0.1, so the source filter is exercised).
  linux_io::UdpConfig data_config;
  data_config.bind_address = "127.0.0.1";
  data_config.port = 0;  // ephemeral: 2368 may be taken by a real driver or a parallel run
  data_config.sensor_address = "127.0.0.1";
  linux_io::UdpSocket data_socket;
  out.udp_open = data_socket.open(data_config);
  if (!out.udp_open.ok()) {
    out.error = std::string("data socket: ") + linux_io::toString(out.udp_open.error) + ": " +
                std::strerror(out.udp_open.os_errno);
    return out;
  }
  linux_io::UdpConfig position_config = data_config;
  position_config.queue_slots = 16;
  position_config.batch = 8;
  position_config.receive_buffer_bytes = 256 << 10;
  linux_io::UdpSocket position_socket;
  const linux_io::UdpOpenResult pos_open = position_socket.open(position_config);
  if (!pos_open.ok()) {
    out.error = std::string("position socket: ") + linux_io::toString(pos_open.error);
    return out;
  }

  SequenceProbe probe(data_socket, total + 16);
  CountingScans sink;
  vlp16::Vlp16Receiver receiver({}, probe, &position_socket, sink);
  vlp16::LidarRxTask task(receiver);
  linux_io::MonotonicClock clock;
  exec::Scheduler scheduler(clock, kLidarRxRateHz, kSchedulerMarginPct);
  scheduler.add({"lidar_rx", kLidarRxRateHz, kLidarRxBudgetUs, exec::TaskKind::kFixed, 10}, task);
  const exec::ScheduleCheck check = scheduler.start();
  if (!check.ok()) {
    out.error = std::string("schedule: ") + std::string(exec::toString(check.error));
    return out;
  }

  const std::int64_t wall0 = monotonicNs();
  const std::int64_t cpu0 = threadCpuNs();
  std::thread sender(sendPaced, std::cref(capture), data_socket.localPort(), position_socket.localPort(),
                     out.target_pps, total, wall0 + kSenderLeadInNs, std::ref(out.sender));
  std::atomic_thread_fence(std::memory_order_seq_cst);
  // Stop once the sender is done and either everything arrived or the grace period ran out.
  const std::int64_t nominal_end = wall0 + kSenderLeadInNs + static_cast<std::int64_t>(seconds * 1e9);
  for (;;) {
    scheduler.runFrame();
    const std::int64_t now = monotonicNs();
    if (now < nominal_end) continue;
    if (probe.unique() + probe.outOfRange() >= total && now >= nominal_end) break;
    if (now >= nominal_end + kGraceNs) break;
  }
  const std::int64_t cpu_ns = threadCpuNs() - cpu0;
  const std::int64_t wall_ns = monotonicNs() - wall0;
  sender.join();
  receiver.flush();

  out.received = probe.unique();
  out.duplicates = probe.duplicates();
  out.reordered = probe.reordered();
  out.out_of_range = probe.outOfRange();
  const double send_s = static_cast<double>(out.sender.end_ns - out.sender.start_ns) / 1e9;
  out.packets_per_s = send_s > 0 ? static_cast<double>(out.received) / send_s : 0;
  out.loss_pct = out.sender.sent == 0 ? 100.0
                                      : 100.0 * static_cast<double>(total - std::min(total, out.received)) /
                                            static_cast<double>(total);
  out.cpu_pct = 100.0 * static_cast<double>(cpu_ns) / static_cast<double>(wall_ns);
  out.sender_cpu_pct = send_s > 0 ? 100.0 * static_cast<double>(out.sender.cpu_ns) / (send_s * 1e9) : 0;
  out.cpu_us_per_packet = out.received > 0 ? static_cast<double>(cpu_ns) / 1e3 / static_cast<double>(out.received) : 0;
  out.udp = data_socket.counters();
  out.rx = receiver.counters();
  out.decode_rejected = receiver.decoder().counters().rejectedTotal();
  out.scans = sink.scans;
  out.complete_scans = sink.complete;
  out.points = sink.points;
  out.task = scheduler.counters(0);
  out.frames = scheduler.frameStats().frames;
  out.skipped_frames = scheduler.frameStats().skipped_frames;
  out.max_jitter_us = scheduler.frameStats().max_start_jitter_us;
  return out;
}

std::string rateName(double multiplier) {
  char text[32];
  std::snprintf(text, sizeof text, "%gx", multiplier);
  return text;
}

std::string lineJson(const RunResult& r) {
  char text[2048];
  std::snprintf(
      text, sizeof text,
      "{\"rate\": \"%s\", \"target_packets_per_s\": %.1f, \"seconds\": %.2f, \"sent\": %" PRIu64
      ", \"received\": %" PRIu64 ", \"packets_per_s\": %.1f, \"loss_pct\": %.4f, \"cpu_pct\": %.3f"
      ", \"cpu_us_per_packet\": %.2f, \"sender_cpu_pct\": %.2f, \"duplicates\": %" PRIu64 ", \"reordered\": %" PRIu64
      ", \"kernel_dropped\": %" PRIu64 ", \"rejected_source\": %" PRIu64 ", \"rejected_truncated\": %" PRIu64
      ", \"recvmmsg_calls\": %" PRIu64 ", \"max_batch\": %" PRIu64 ", \"decode_rejected\": %" PRIu64
      ", \"position_sent\": %" PRIu64 ", \"position_packets\": %" PRIu64
      ", \"scans\": %" PRIu64 ", \"complete_scans\": %" PRIu64 ", \"points\": %" PRIu64
      ", \"task_runs\": %" PRIu64 ", \"task_mean_us\": %u, \"task_max_us\": %u, \"task_overruns\": %" PRIu64
      ", \"task_slips\": %" PRIu64 ", \"bound_reached\": %" PRIu64 ", \"max_frame_jitter_us\": %" PRId64
      ", \"sender_max_burst\": %" PRIu64 ", \"sender_would_block\": %" PRIu64
      ", \"rcvbuf_requested_bytes\": %d, \"rcvbuf_bytes\": %d, \"rcvbuf_clamped\": %s, \"rcvbuf_forced\": %s}",
      rateName(r.multiplier).c_str(), r.target_pps, r.seconds, r.sender.sent, r.received, r.packets_per_s,
      r.loss_pct, r.cpu_pct, r.cpu_us_per_packet, r.sender_cpu_pct, r.duplicates, r.reordered, r.udp.dropped,
      r.udp.rejected[static_cast<std::size_t>(linux_io::UdpReject::kWrongSource)],
      r.udp.rejected[static_cast<std::size_t>(linux_io::UdpReject::kTruncated)], r.udp.syscalls,
      r.udp.max_batch, r.decode_rejected, r.sender.position_sent, r.rx.position_packets, r.scans,
      r.complete_scans, r.points, r.task.runs, r.task.meanUs(), r.task.max_us, r.task.overruns,
      r.task.slips, r.rx.bound_reached, r.max_jitter_us, r.sender.max_burst, r.sender.would_block,
      r.udp_open.receive_buffer_requested_bytes, r.udp_open.receive_buffer_bytes,
      r.udp_open.receive_buffer_clamped ? "true" : "false", r.udp_open.receive_buffer_forced ? "true" : "false");
  return text;
}

}  // namespace

int runLidar(const Args& args) {
  for (std::size_t i = 0; i < args.words.size(); ++i) {
    const std::string& w = args.words[i];
    if (w == "--capture" || w == "--seconds" || w == "--json" || w == "--rates") {
      ++i;
      continue;
    }
    std::fprintf(stderr, "gatsbi-bench lidar: unknown option %s\n"
                         "usage: gatsbi-bench lidar [--capture FILE] [--seconds S] [--rates 1,3] --json FILE\n",
                 w.c_str());
    return 2;
  }
  std::string capture_path = args.option("--capture");
  if (capture_path.empty()) capture_path = findDefaultCapture();
  if (capture_path.empty()) {
    std::fprintf(stderr, "gatsbi-bench lidar: no --capture given and shared/data/lidar/nebula_vlp16_*.pcap not found\n");
    return 2;
  }
  const double seconds = std::atof(args.option("--seconds", "5").c_str());
  if (!(seconds > 0) || seconds > 3600) {
    std::fprintf(stderr, "gatsbi-bench lidar: --seconds must be in (0, 3600]\n");
    return 2;
  }
  std::vector<double> multipliers;
  {
    const std::string list = args.option("--rates", "1,3");
    std::size_t at = 0;
    while (at <= list.size()) {
      const std::size_t comma = std::min(list.find(',', at), list.size());
      const double m = std::atof(list.substr(at, comma - at).c_str());
      if (!(m > 0) || m > 100) {
        std::fprintf(stderr, "gatsbi-bench lidar: --rates takes multipliers of %.0f packets/s in (0, 100]\n",
                     kDualReturnPacketsPerS);
        return 2;
      }
      multipliers.push_back(m);
      at = comma + 1;
    }
  }
  JsonLines json(args.option("--json"));
  if (!json.ok()) {
    std::fprintf(stderr, "gatsbi-bench lidar: cannot write %s\n", args.option("--json").c_str());
    return 2;
  }
  Capture capture;
  std::string error;
  if (!loadCapture(capture_path, capture, error)) {
    std::fprintf(stderr, "gatsbi-bench lidar: %s\n", error.c_str());
    return 2;
  }
  std::printf("lidar: %s, %zu data + %zu position packets, replayed over 127.0.0.1 for %.1f s per rate\n",
              capture_path.c_str(), capture.data.size(), capture.position.size(), seconds);

  std::vector<RunResult> results;
  for (const double m : multipliers) {
    RunResult r = runOnce(capture, m, seconds);
    if (!r.error.empty()) {
      std::fprintf(stderr, "gatsbi-bench lidar: %s\n", r.error.c_str());
      return 1;
    }
    std::printf("  %-4s %7.1f pkt/s target: sent %" PRIu64 ", received %" PRIu64 " (%.1f pkt/s), loss %.3f %%, "
                "receiver CPU %.2f %% of a core (%.2f us/pkt), lidar_rx mean %u us max %u us, overruns %" PRIu64
                ", kernel drops %" PRIu64 ", scans %" PRIu64 "\n",
                rateName(m).c_str(), r.target_pps, r.sender.sent, r.received, r.packets_per_s, r.loss_pct, r.cpu_pct,
                r.cpu_us_per_packet, r.task.meanUs(), r.task.max_us, r.task.overruns, r.udp.dropped, r.scans);
    if (r.udp_open.receive_buffer_clamped) {
      std::printf("  note: SO_RCVBUF clamped to %d bytes (asked %d); raise net.core.rmem_max\n",
                  r.udp_open.receive_buffer_bytes, r.udp_open.receive_buffer_requested_bytes);
    }
    json.line(lineJson(r));
    results.push_back(r);
  }

  // Summary: the fastest rate run (3× by default), with the worst loss and CPU over all rates beside it.
  const RunResult& top = *std::max_element(results.begin(), results.end(),
                                           [](const RunResult& a, const RunResult& b) { return a.multiplier < b.multiplier; });
  double worst_loss = 0, worst_cpu = 0;
  for (const RunResult& r : results) {
    worst_loss = std::max(worst_loss, r.loss_pct);
    worst_cpu = std::max(worst_cpu, r.cpu_pct);
  }
  const bool goal = worst_loss == 0.0 && worst_cpu < 5.0;
  char summary[1024];
  std::snprintf(summary, sizeof summary,
                "{\"suite\": \"lidar\", \"rate\": \"%s\", \"target_packets_per_s\": %.1f, \"packets_per_s\": %.1f, "
                "\"loss_pct\": %.4f, \"cpu_pct\": %.3f, \"max_loss_pct_all_rates\": %.4f, "
                "\"max_cpu_pct_all_rates\": %.3f, \"rates\": %zu, \"seconds\": %.2f, \"goal_met\": %s, "
                "\"goal\": \"zero loss and under 5 %% of one core\"}",
                rateName(top.multiplier).c_str(), top.target_pps, top.packets_per_s, top.loss_pct, top.cpu_pct,
                worst_loss, worst_cpu, results.size(), seconds, goal ? "true" : "false");
  json.line(summary);
  std::printf("summary (%s): %.1f pkt/s, loss %.4f %%, CPU %.3f %% of one core; goal %s\n",
              rateName(top.multiplier).c_str(), top.packets_per_s, top.loss_pct, top.cpu_pct,
              goal ? "met" : "NOT met");
  return 0;
}

}  // namespace gatsbi::bench
