#include "firmware/flight_tasks.hpp"

#include <cstdio>
#include <string_view>

#include "core/exec/errors.hpp"
#include "core/log/records.hpp"

namespace gatsbi::firmware {
namespace {

using ull = unsigned long long;

constexpr std::size_t kDescribeBytes = 768;

int sv(std::string_view s) { return static_cast<int>(s.size()); }

const char* landedName(std::uint8_t s) {
  switch (s) {
    case 0: return "undefined";
    case 1: return "on_ground";
    case 2: return "in_air";
    case 3: return "takeoff";
    case 4: return "landing";
    default: return "?";
  }
}

}  // namespace

void MavlinkLinkTask::run(exec::Budget&) {
  const exec::TimeUs now_us = clock_.nowUs();
  if (upkeep_ != nullptr) upkeep_->maintain(now_us);
  link_.poll(now_us);
}

std::size_t MavlinkLinkTask::describe(std::span<char> out) const {
  const auto& c = link_.counters();
  const auto& p = link_.parserStats();
  const auto& s = link_.signingStats();
  const int n = std::snprintf(
      out.data(), out.size(),
      "state=%.*s hb_tx=%llu hb_rx=%llu ups=%llu losses=%llu regains=%llu rx_frames=%llu accepted=%llu tx_frames=%llu "
      "tx_dropped=%llu tx_discarded_bytes=%llu closed=%llu cmd_queued=%llu cmd_sent=%llu cmd_retries=%llu "
      "cmd_accepted=%llu cmd_rejected=%llu cmd_timed_out=%llu cmd_received=%llu setpoints=%llu stream_restarts=%llu "
      "offboard_refused=%llu pos_rx=%llu odom_rx=%llu sig_rejected=%llu unsigned_rejected=%llu "
      "unsigned_command_long_rejected=%llu bad_signature=%llu replay=%llu crc_fail=%llu resync_bytes=%llu",
      sv(mavlink::toString(link_.state())), mavlink::toString(link_.state()).data(),
      (ull)c.heartbeats_sent, (ull)c.heartbeats_received, (ull)c.link_ups, (ull)c.link_losses, (ull)c.link_regains,
      (ull)c.frames_received, (ull)c.frames_accepted, (ull)c.frames_sent, (ull)c.tx_dropped_frames,
      (ull)c.tx_discarded_bytes, (ull)c.transport_closed, (ull)c.commands_queued, (ull)c.commands_sent,
      (ull)c.command_retries, (ull)c.commands_accepted, (ull)c.commands_rejected, (ull)c.commands_timed_out,
      (ull)c.commands_received, (ull)c.setpoints_sent, (ull)c.setpoint_stream_restarts,
      (ull)c.offboard_refused_not_streaming, (ull)c.local_position_received, (ull)c.odometry_received,
      (ull)c.signature_rejected, (ull)c.unsigned_rejected, (ull)c.unsigned_command_long_rejected,
      (ull)s.bad_signature, (ull)s.replay, (ull)p.crc_fail, (ull)p.resync_bytes);
  if (n < 0) return 0;
  return static_cast<std::size_t>(n) < out.size() ? static_cast<std::size_t>(n) : out.size() - 1;
}

void MavlinkLinkTask::writeTelemetry(exec::TimeUs now_us, log::FlightLogWriter& log) {
  char text[kDescribeBytes];
  const std::size_t n = describe(text);
  log.write(now_us, log::KvRecord{"mavlink", std::string_view(text, n)});
  if (upkeep_ != nullptr) {
    const std::size_t m = upkeep_->describe(text);
    log.write(now_us, log::KvRecord{"mavlink_transport", std::string_view(text, m)});
  }
}

void LinkEventLogger::onLinkEvent(const mavlink::LinkEvent& e) {
  char text[192];
  log::Severity sev = log::Severity::kInfo;
  switch (e.type) {
    case mavlink::LinkEventType::kLinkUp:
      std::snprintf(text, sizeof text, "link: up");
      break;
    case mavlink::LinkEventType::kLinkLost:
      sev = log::Severity::kWarning;
      std::snprintf(text, sizeof text, "link: lost after %.3f s without autopilot heartbeat", static_cast<double>(e.silent_us) / 1e6);
      exec::errors().record(exec::ErrorCode::kLinkLost, GATSBI_HERE, e.time_us);
      break;
    case mavlink::LinkEventType::kLinkRegained:
      std::snprintf(text, sizeof text, "link: regained after %.3f s silent", static_cast<double>(e.silent_us) / 1e6);
      break;
    case mavlink::LinkEventType::kModeChanged:
      std::snprintf(text, sizeof text, "mode: %.*s -> %.*s (custom_mode 0x%08x)", sv(mavlink::toString(e.previous_mode)),
                    mavlink::toString(e.previous_mode).data(), sv(mavlink::toString(e.mode)),
                    mavlink::toString(e.mode).data(), static_cast<unsigned>(e.custom_mode));
      break;
    case mavlink::LinkEventType::kArmedChanged:
      std::snprintf(text, sizeof text, "vehicle: %s", e.armed ? "armed" : "disarmed");
      break;
    case mavlink::LinkEventType::kLandedStateChanged:
      std::snprintf(text, sizeof text, "vehicle: landed state %s", landedName(e.landed_state));
      break;
    case mavlink::LinkEventType::kCommandFinished: {
      const auto& c = e.command;
      if (c.result != mavlink::CommandResult::kAccepted) sev = log::Severity::kWarning;
      std::snprintf(text, sizeof text, "command: %.*s (%u) %.*s, MAV_RESULT %u, %u attempt%s",
                    sv(mavlink::commandName(c.command)), mavlink::commandName(c.command).data(), c.command,
                    sv(mavlink::toString(c.result)), mavlink::toString(c.result).data(), c.mav_result, c.attempts,
                    c.attempts == 1 ? "" : "s");
      break;
    }
    case mavlink::LinkEventType::kStatusText:
      std::snprintf(text, sizeof text, "autopilot: %.*s", sv(e.text), e.text.data());
      break;
  }
  log_.writeText(e.time_us, sev, text);
  if (echo_) {
    std::printf("gatsbi: t=%.3f %s\n", static_cast<double>(e.time_us) / 1e6, text);
    std::fflush(stdout);
  }
}

void ScanCounterSink::onScan(const vlp16::Scan& scan) {
  ++scans;
  if (scan.complete) ++complete_scans;
  points += scan.points.size();
  dropped_points += scan.dropped_points;
  if (scan.points.size() > max_points_per_scan) max_points_per_scan = scan.points.size();
}

std::size_t LidarTelemetry::describe(std::span<char> out) const {
  const auto& c = receiver_.counters();
  const int n = std::snprintf(out.data(), out.size(),
                              "datagrams=%llu data=%llu position=%llu dropped=%llu points=%llu scans=%llu complete=%llu "
                              "max_points=%zu io_errors=%llu io_closed=%llu backlog_polls=%llu",
                              (ull)c.datagrams, (ull)c.data_packets, (ull)c.position_packets, (ull)c.droppedTotal(),
                              (ull)c.points, (ull)sink_.scans, (ull)sink_.complete_scans, sink_.max_points_per_scan,
                              (ull)c.io_errors, (ull)c.io_closed, (ull)c.bound_reached);
  if (n < 0) return 0;
  return static_cast<std::size_t>(n) < out.size() ? static_cast<std::size_t>(n) : out.size() - 1;
}

void LidarTelemetry::writeTelemetry(exec::TimeUs now_us, log::FlightLogWriter& log) {
  char text[kDescribeBytes];
  const std::size_t n = describe(text);
  log.write(now_us, log::KvRecord{"lidar", std::string_view(text, n)});
}

}  // namespace gatsbi::firmware
