#pragma once
// The topology: which instances exist and how they are wired. This is the only place that knows
// every subsystem; main() (flight) and the SITL runner hand it their platform pieces (clock,
// storage, later the sensor and autopilot transports) and get a scheduler to run.
//
// Every task named in the schedule table must be a task of this build, and every task of this
// build must be in the table: a mismatch is a configuration problem, reported by name.
#include <array>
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
#include "drivers/mavlink/link.hpp"
#include "drivers/vlp16/receiver.hpp"
#include "core/map/semantic_map.hpp"
#include "core/mission/leg_source.hpp"
#include "core/mission/planner.hpp"
#include "firmware/flight_tasks.hpp"
#include "core/vision/detector_task.hpp"
#include "core/vision/image_source.hpp"
#include "firmware/detector_setup.hpp"
#include "firmware/detector_wiring.hpp"
#include "firmware/inspection_tasks.hpp"
#include "firmware/map_integrate.hpp"
#include "firmware/waypoint_mission.hpp"

namespace gatsbi::firmware {

// What the platform hands the topology.
struct PlatformIo {
  exec::Clock& clock;
  exec::Storage& log_storage;
  // The autopilot's MAVLink byte stream (a serial port in flight, a memory pipe in SITL); none: a
  // stream on which nothing arrives (--check-config).
  exec::ByteStream* autopilot = nullptr;
  TransportUpkeep* autopilot_upkeep = nullptr;  // called by mavlink_link every frame
  // The VLP-16's data and position endpoints; none: nothing arrives.
  exec::Datagram* lidar_data = nullptr;
  exec::Datagram* lidar_position = nullptr;
  const mavlink::SigningKey* signing_key = nullptr;  // required when mavlink.signing is on
  std::uint64_t unix_time_at_clock_zero_us = 0;      // for signing timestamps
  bool echo_events = false;                          // link and mission events also on stdout
  // Per-point classes beside the lidar packets (SITL's label side channel); none in flight.
  PointLabels* point_labels = nullptr;
  // A precomputed route to fly instead of inspecting with the onboard planner (SITL baselines).
  mission::LegSource* route = nullptr;
  // A wall clock for the planner's computation figures (reports only; never logged). None: 0 s.
  const exec::Clock* wall_clock = nullptr;
  // The pictures the camera takes (the SITL camera emulator; no camera driver in flight yet), the
  // detector's model file (LoadedSetup::detector_model_path) and where its defects go besides the
  // flight log (the SITL run folder's detections.json).
  vision::ImageSource* images = nullptr;
  std::string_view detector_model_path;
  vision::DefectSink* defects = nullptr;
};

// Work units the planner counts per millisecond of its configured budgets (planner.*_budget_ms);
// the SITL runner's lockstep scheduler grants anytime tasks the same 10 units per microsecond.
inline constexpr std::uint64_t kPlannerWorkUnitsPerMs = 10'000;
// The GTSP solvers count an edge-cost evaluation as a unit: 3.1 ns each on the reference x86-64
// core (a SITL run's solve stage: 120 M units in 0.373 s), against the 100 ns of a planner unit
// above, so 32 of them make one. Without it a "300 ms" solve was 3 M evaluations (~10 ms) in
// flight, and the SITL charged it 0.7 s of simulated time, while the vehicle flew a stale tour.
inline constexpr std::uint64_t kGtspUnitsPerWorkUnit = 32;

// The map's settings from the parameters (exec.map_share_mib, map.*).
map::MapConfig mapConfigFrom(const config::Params& p);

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
  // Adds a source of counters to each burst; at most kMaxSources (extra ones are ignored).
  static constexpr std::size_t kMaxSources = 8;
  void addSource(TelemetrySource& source);

 private:
  const exec::Clock& clock_;
  const exec::Scheduler& scheduler_;
  log::FlightLogWriter& writer_;
  std::array<TelemetrySource*, kMaxSources> sources_{};
  std::size_t source_count_ = 0;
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
  mavlink::AutopilotLink& link() { return link_; }
  const MavlinkLinkTask& linkTask() const { return link_task_; }
  const WaypointMission& mission() const { return mission_; }
  const LidarTelemetry& lidarTelemetry() const { return lidar_telemetry_; }
  const map::SemanticMap& semanticMap() const { return map_; }
  const PoseHistory& poseHistory() const { return poses_; }
  const MapIntegrateTask& mapTask() const { return map_task_; }
  // The onboard inspection planner (null when flying fixed waypoints or a given route).
  const mission::InspectionPlanner* planner() const { return planner_.get(); }
  // The crack detector (null when it is off or its model was refused).
  const vision::DetectorTask* detector() const { return detector_ ? &detector_->task : nullptr; }
  // Why the detector is off when its model was refused (empty when it is on or disabled).
  const std::string& detectorOffReason() const { return detector_off_reason_; }
  map::SemanticMap& semanticMapForUpdate() { return map_; }

  // Writes the final counters and flushes the log.
  exec::IoStatus shutdown();

 private:
  const config::Params& params_;
  PlatformIo io_;
  // Made in the constructor's body once the map exists (inspection mode only).
  std::unique_ptr<mission::InspectionPlanner> planner_;
  std::vector<std::uint8_t> log_buffer_;  // sized once, at construction
  log::FlightLogWriter writer_;
  exec::Scheduler scheduler_;
  LogFlushTask log_flush_;
  TelemetryTask telemetry_;
  NullByteStream null_stream_;
  NullDatagram null_datagram_;
  LinkEventLogger link_logger_;
  mavlink::AutopilotLink link_;
  MavlinkLinkTask link_task_;
  SetpointStreamTask setpoint_task_;
  WaypointMission mission_;
  MissionTask mission_task_;
  PlannerTask planner_task_;
  ScanCounterSink scan_sink_;
  PoseHistory poses_;
  MapScanSink map_sink_;
  vlp16::Vlp16Receiver lidar_;
  LidarRxShell lidar_task_;
  LidarTelemetry lidar_telemetry_;
  map::SemanticMap map_;
  MapIntegrateTask map_task_;
  GatedTask map_gate_;
  PlannerTelemetry planner_telemetry_;
  std::unique_ptr<DetectorParts> detector_;
  std::string detector_off_reason_;
  MapRayCaster ray_caster_;
  vision::DefectLogger defect_logger_;
  DetectorShell detector_task_;
  void setUpDetector();
};

}  // namespace gatsbi::firmware
