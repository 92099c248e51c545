#pragma once
// Thin scheduler shells around the drivers: the MAVLink link (mavlink_link, setpoint_stream),
// the flight-log side of its events, and the lidar scan sink. They move data in and out and
// keep no logic of their own (that lives in drivers/mavlink and drivers/vlp16).
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/exec/clock.hpp"
#include "core/exec/scheduler.hpp"
#include "core/log/writer.hpp"
#include "drivers/mavlink/link.hpp"
#include "drivers/vlp16/receiver.hpp"
#include "drivers/vlp16/scan.hpp"

namespace gatsbi::firmware {

// A platform transport that needs a call every frame (a serial port reopening after it was
// unplugged) and can describe its counters for the log. Implemented by main() around
// linux_io::SerialPort; SITL and tests pass none.
class TransportUpkeep {
 public:
  virtual void maintain(exec::TimeUs now_us) = 0;
  // Writes "key=value …" counters into out (NUL-terminated); returns the length.
  virtual std::size_t describe(std::span<char> out) const = 0;

 protected:
  ~TransportUpkeep() = default;
};

// Anything that adds counters to the once-a-second telemetry burst.
class TelemetrySource {
 public:
  virtual void writeTelemetry(exec::TimeUs now_us, log::FlightLogWriter& log) = 0;

 protected:
  ~TelemetrySource() = default;
};

// mavlink_link (fixed, 100 Hz): keeps the transport up, then one link poll.
class MavlinkLinkTask final : public exec::Task, public TelemetrySource {
 public:
  MavlinkLinkTask(const exec::Clock& clock, mavlink::AutopilotLink& link, TransportUpkeep* upkeep)
      : clock_(clock), link_(link), upkeep_(upkeep) {}
  void run(exec::Budget&) override;
  void writeTelemetry(exec::TimeUs now_us, log::FlightLogWriter& log) override;
  // "mavlink: state=… hb_tx=… …" for the log and the end-of-run print.
  std::size_t describe(std::span<char> out) const;

 private:
  const exec::Clock& clock_;
  mavlink::AutopilotLink& link_;
  TransportUpkeep* upkeep_;
};

// setpoint_stream (fixed, mavlink.setpoint_rate_hz): one setpoint per run while streaming is on.
class SetpointStreamTask final : public exec::Task {
 public:
  SetpointStreamTask(const exec::Clock& clock, mavlink::AutopilotLink& link) : clock_(clock), link_(link) {}
  void run(exec::Budget&) override { link_.streamSetpoint(clock_.nowUs()); }

 private:
  const exec::Clock& clock_;
  mavlink::AutopilotLink& link_;
};

// Link events into the flight log (and onto stdout when echo is on): state changes, mode
// changes, arming, command results, landed state, the autopilot's STATUSTEXT.
class LinkEventLogger final : public mavlink::LinkObserver {
 public:
  LinkEventLogger(log::FlightLogWriter& log, bool echo) : log_(log), echo_(echo) {}
  void onLinkEvent(const mavlink::LinkEvent& event) override;

 private:
  log::FlightLogWriter& log_;
  bool echo_;
};

// The scan sink until the map arrives: counts revolutions and points.
class ScanCounterSink final : public vlp16::ScanSink {
 public:
  void onScan(const vlp16::Scan& scan) override;
  std::uint64_t scans = 0;
  std::uint64_t complete_scans = 0;
  std::uint64_t points = 0;
  std::uint64_t dropped_points = 0;
  std::size_t max_points_per_scan = 0;
};

// lidar_rx telemetry: receiver and scan counters once a second.
class LidarTelemetry final : public TelemetrySource {
 public:
  LidarTelemetry(const vlp16::Vlp16Receiver& receiver, const ScanCounterSink& sink) : receiver_(receiver), sink_(sink) {}
  void writeTelemetry(exec::TimeUs now_us, log::FlightLogWriter& log) override;
  std::size_t describe(std::span<char> out) const;

 private:
  const vlp16::Vlp16Receiver& receiver_;
  const ScanCounterSink& sink_;
};

// Stand-ins when the platform hands no transport (--check-config, tests): nothing arrives,
// everything written is taken and forgotten.
class NullByteStream final : public exec::ByteStream {
 public:
  exec::IoResult read(std::span<std::uint8_t>) override { return {exec::IoStatus::kWouldBlock, 0}; }
  exec::IoResult write(std::span<const std::uint8_t> in) override { return {exec::IoStatus::kOk, in.size()}; }
};
class NullDatagram final : public exec::Datagram {
 public:
  exec::IoResult receive(std::span<std::uint8_t>) override { return {exec::IoStatus::kWouldBlock, 0}; }
  exec::IoResult send(std::span<const std::uint8_t> in) override { return {exec::IoStatus::kOk, in.size()}; }
};

}  // namespace gatsbi::firmware
