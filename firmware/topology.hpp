#pragma once
// The topology: which instances exist and how they are wired. This is the only place that knows
// every subsystem; main() (flight) and the SITL runner hand it their platform pieces (clock,
// storage, later the sensor and autopilot transports) and get a scheduler to run.
//
// Every task named in the schedule table must be a task of this build, and every task of this
// build must be in the table: a mismatch is a configuration problem, reported by name.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/config/config.hpp"
#include "core/config/schedule.hpp"
#include "core/exec/clock.hpp"
#include "core/exec/io.hpp"
#include "core/exec/scheduler.hpp"
#include "core/log/writer.hpp"

namespace gatsbi::firmware {

// What the platform hands the topology.
struct PlatformIo {
  exec::Clock& clock;
  exec::Storage& log_storage;
};

// Writes the flight log buffer to storage at the table's rate.
class LogFlushTask final : public exec::Task {
 public:
  explicit LogFlushTask(log::FlightLogWriter& writer) : writer_(writer) {}
  void run(exec::Budget& budget) override;

 private:
  log::FlightLogWriter& writer_;
};

// Copies the scheduler's task counters, the error registry and the arena's use into the log.
class TelemetryTask final : public exec::Task {
 public:
  TelemetryTask(const exec::Clock& clock, const exec::Scheduler& scheduler, log::FlightLogWriter& writer)
      : clock_(clock), scheduler_(scheduler), writer_(writer) {}
  void run(exec::Budget& budget) override;
  // Writes everything now (also used at shutdown).
  void writeAll();

 private:
  const exec::Clock& clock_;
  const exec::Scheduler& scheduler_;
  log::FlightLogWriter& writer_;
};

class Topology {
 public:
  Topology(const config::Params& params, PlatformIo io, std::string_view build_id);
  Topology(const Topology&) = delete;
  Topology& operator=(const Topology&) = delete;

  // Wires the tasks of the table into the scheduler and checks the table. Problems name the row.
  std::vector<config::Problem> build(std::span<const config::TaskEntry> table);

  exec::Scheduler& scheduler() { return scheduler_; }
  log::FlightLogWriter& flightLog() { return writer_; }
  TelemetryTask& telemetry() { return telemetry_; }

  // Writes the final counters and flushes the log.
  exec::IoStatus shutdown();

 private:
  const config::Params& params_;
  PlatformIo io_;
  std::vector<std::uint8_t> log_buffer_;  // sized once, at construction
  log::FlightLogWriter writer_;
  exec::Scheduler scheduler_;
  LogFlushTask log_flush_;
  TelemetryTask telemetry_;
};

}  // namespace gatsbi::firmware
