#include "firmware/topology.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <new>
#include <string>

#include "core/exec/alloc_hooks.hpp"
#include "core/exec/errors.hpp"
#include "core/log/records.hpp"
#include "core/mission/settings.hpp"

namespace gatsbi::firmware {
namespace {
// Peak log rate the buffer is sized for; the telemetry burst (all counters once a second) and
// text records fit far below it. Later subsystems raise it as they log more.
constexpr std::size_t kPeakLogBytesPerS = 256 * 1024;

exec::TaskKind toExec(config::TaskKind k) {
  return k == config::TaskKind::kFixed ? exec::TaskKind::kFixed : exec::TaskKind::kAnytime;
}

static_assert(config::kMaxWaypoints <= kMaxMissionWaypoints, "the mission holds every configured waypoint");

mavlink::LinkConfig linkConfigFrom(const config::Params& p, const PlatformIo& io) {
  mavlink::LinkConfig c;
  c.autopilot = p.mavlink.autopilot == config::Autopilot::kPx4 ? mavlink::AutopilotKind::kPx4
                                                                : mavlink::AutopilotKind::kArdupilot;
  c.system_id = p.mavlink.system_id;
  c.component_id = p.mavlink.component_id;
  c.heartbeat_timeout_us = static_cast<exec::TimeUs>(p.mavlink.heartbeat_timeout_s * 1e6);
  c.camera_trigger = p.mavlink.camera_trigger == config::CameraTrigger::kImageStartCapture
                         ? mavlink::CameraTriggerCommand::kImageStartCapture
                         : mavlink::CameraTriggerCommand::kDigicamControl;
  // Signing without a key happens only in the --check-config probe (no frame is ever sent there);
  // flight refuses to start without the key (setup.cpp).
  c.signing = p.mavlink.signing;
  if (io.signing_key != nullptr) c.signing_key = *io.signing_key;
  c.unix_time_at_clock_zero_us = io.unix_time_at_clock_zero_us;
  return c;
}

MissionConfig missionConfigFrom(const config::Params& p) {
  MissionConfig m;
  m.takeoff_altitude_m = p.vehicle.takeoff_altitude_m;
  m.tolerance_m = p.mission.waypoint_tolerance_m;
  m.hold_us = static_cast<exec::TimeUs>(p.mission.hold_s * 1e6);
  m.home_return = p.mission.home_return;
  m.max_speed_m_s = p.vehicle.max_speed_m_s;
  m.max_accel_m_s2 = p.vehicle.max_accel_m_s2;
  m.capture_tolerance_m = p.mission.capture_tolerance_m;
  m.capture_yaw_tolerance_rad = p.mission.capture_yaw_tolerance_deg * 3.14159265358979323846 / 180.0;
  m.capture_settle_us = static_cast<exec::TimeUs>(p.mission.capture_settle_s * 1e6);
  m.transit_yaw_rate_rad_s = p.mission.transit_yaw_rate_deg_s * 3.14159265358979323846 / 180.0;
  m.link_loss_hold_us = static_cast<exec::TimeUs>(p.mission.link_loss_hold_s * 1e6);
  m.gimbal = p.camera.mount == config::CameraMount::kGimbal;
  switch (p.camera.mount) {
    case config::CameraMount::kUp: m.camera_pitch_rad = 3.14159265358979323846 / 2; break;
    case config::CameraMount::kDown: m.camera_pitch_rad = -3.14159265358979323846 / 2; break;
    default: m.camera_pitch_rad = p.camera.pitch_deg * 3.14159265358979323846 / 180.0; break;
  }
  m.waypoint_count = p.mission.waypoints.size() < kMaxMissionWaypoints ? p.mission.waypoints.size() : kMaxMissionWaypoints;
  for (std::size_t i = 0; i < m.waypoint_count; ++i) {
    const config::Vec3& w = p.mission.waypoints[i];
    m.waypoints_enu_m[i] = {w.x, w.y, w.z};
  }
  return m;
}
}  // namespace

// The map stream drops no-return channels unless lidar.no_return_free_m asks for them.
vlp16::ReceiverConfig receiverConfigFrom(const config::Params& p) {
  vlp16::ReceiverConfig c;
  c.decode.keep_no_return = p.lidar.no_return_free_m > 0;
  // One pose per firing sequence of the 16 lasers instead of per laser: at most 27.6 µs of time
  // error, 0.3 mm at 10 m/s and 0.4 mm at 10 m range turning at 90°/s, far below the sensor's
  // ±3 cm; the per-point lookups (binary search, slerp) were ~30 % of a SITL run's time.
  c.scan.deskew_interval_us = vlp16::kFiringCycle_us;
  return c;
}

map::MapConfig mapConfigFrom(const config::Params& p) {
  map::MapConfig c;
  c.resolution_m = p.map.resolution_m;
  c.max_range_m = p.map.max_range_m;
  c.memory_mib = static_cast<double>(p.exec.map_share_mib);
  c.segmentation.ground_height_m = p.map.ground_height_m;
  c.pin_infrastructure_hits = static_cast<int>(p.map.pin_infrastructure_hits);
  c.pin_obstacle_hits = static_cast<int>(p.map.pin_obstacle_hits);
  c.surface_face_band = p.map.surface_face_band;
  c.tree_reserve_mib = p.map.tree_reserve_mib;
  return c;
}

void LogFlushTask::run(exec::Budget&) {
  if (writer_.flush() != exec::IoStatus::kOk) exec::errors().record(exec::ErrorCode::kLogStorage, GATSBI_HERE);
}

void TelemetryTask::run(exec::Budget&) { writeAll(); }

void TelemetryTask::addSource(TelemetrySource& source) {
  if (source_count_ < sources_.size()) sources_[source_count_++] = &source;
}

void TelemetryTask::writeAll() {
  const exec::TimeUs now_us = clock_.nowUs();
  for (std::size_t i = 0; i < scheduler_.taskCount(); ++i) {
    const auto& k = scheduler_.counters(i);
    log::TaskCountersRecord r;
    r.task = scheduler_.spec(i).name;
    r.runs = k.runs;
    r.min_us = k.min_us;
    r.max_us = k.max_us;
    r.mean_us = k.runs == 0 ? 0.0 : static_cast<double>(k.total_us) / static_cast<double>(k.runs);
    r.overruns = k.overruns;
    r.slips = k.slips;
    writer_.write(now_us, r);
  }
  const auto& reg = exec::errors();
  for (std::uint16_t c = 1; c < static_cast<std::uint16_t>(exec::ErrorCode::kCount); ++c) {
    const auto& e = reg.entry(static_cast<exec::ErrorCode>(c));
    if (e.count == 0) continue;
    log::ErrorRecord r;
    r.code = c;
    r.count = static_cast<std::uint32_t>(e.count);
    r.place = e.last_place;
    writer_.write(now_us, r);
  }
  const exec::ArenaStats a = exec::globalArenaStats();
  char value[160];
  std::snprintf(value, sizeof value, "capacity=%zu used=%zu peak=%zu failures=%llu", a.capacity_bytes, a.used_bytes,
                a.peak_bytes, static_cast<unsigned long long>(a.failures));
  writer_.write(now_us, log::KvRecord{"arena", value});
  for (std::size_t i = 0; i < source_count_; ++i) sources_[i]->writeTelemetry(now_us, writer_);
}

Topology::Topology(const config::Params& params, PlatformIo io, std::string_view build_id)
    : params_(params),
      io_(io),
      log_buffer_(log::FlightLogWriter::bufferBytesFor(kPeakLogBytesPerS, params.log.flush_rate_hz)),
      writer_(io.log_storage, log_buffer_, log::LogHeaderInfo{build_id, io.clock.nowUs(), 0}),
      scheduler_(io.clock, params.exec.base_rate_hz, params.exec.frame_margin_pct),
      log_flush_(writer_),
      telemetry_(io.clock, scheduler_, writer_),
      link_logger_(writer_, io.echo_events),
      link_(linkConfigFrom(params, io), io.autopilot != nullptr ? *io.autopilot : null_stream_, &link_logger_),
      link_task_(io.clock, link_, io.autopilot_upkeep),
      setpoint_task_(io.clock, link_),
      mission_(missionConfigFrom(params), link_, &writer_, io.echo_events),
      mission_task_(io.clock, mission_),
      poses_(lidarMountInBody(params.lidar)),
      map_sink_(io.clock, scan_sink_, poses_, io.point_labels, vlp16::ReceiverConfig{}.scan.capacity_points, params.lidar.no_return_free_m),
      lidar_(receiverConfigFrom(params), io.lidar_data != nullptr ? *io.lidar_data : null_datagram_, io.lidar_position,
             map_sink_, &poses_),
      lidar_task_(io.clock, lidar_, poses_, link_),
      lidar_telemetry_(lidar_, scan_sink_),
      map_(mapConfigFrom(params)),
      map_task_(map_sink_, map_),
      map_gate_(map_task_),
      planner_telemetry_(map_gate_),
      ray_caster_(map_, params.map.max_range_m),
      defect_logger_(writer_, io.defects) {
  setUpDetector();
  telemetry_.addSource(link_task_);
  telemetry_.addSource(lidar_telemetry_);
  telemetry_.addSource(map_task_);
  telemetry_.addSource(planner_telemetry_);
  if (params.mission.waypoints.empty()) {
    if (io.route != nullptr) {
      mission_.setLegSource(io.route);
    } else {
      mission::PlannerSettings ps = mission::plannerSettingsFromParams(params, kPlannerWorkUnitsPerMs, kGtspUnitsPerWorkUnit);
      // The planner's share: half of what the map leaves of the memory budget. Its tables grow
      // with the square of the GTSP capacity (instance and solver costs, ~3 n^2 doubles).
      const double share_b = 0.5 * static_cast<double>(params.exec.memory_budget_mib - params.exec.map_share_mib) * 1024.0 * 1024.0;
      const auto fit = static_cast<std::int32_t>(std::sqrt(std::max(share_b, 0.0) / (3.0 * sizeof(double))));
      if (fit < ps.max_gtsp_vertices) {
        ps.max_gtsp_vertices = std::max<std::int32_t>(fit, 64);
        char text[160];
        std::snprintf(text, sizeof text, "planner: GTSP capacity limited to %d vertices by exec.memory_budget_mib",
                      ps.max_gtsp_vertices);
        writer_.writeText(io.clock.nowUs(), log::Severity::kWarning, text);
      }
      try {
        planner_ = std::make_unique<mission::InspectionPlanner>(ps, map_, io.wall_clock);
      } catch (const std::bad_alloc&) {
        // Degrade, never crash: without its tables there is no inspection; the mission stays idle.
        exec::errors().record(exec::ErrorCode::kArenaExhausted, GATSBI_HERE);
        writer_.writeText(io.clock.nowUs(), log::Severity::kError,
                          "planner: its tables do not fit exec.memory_budget_mib; no inspection (mission idle)");
        if (io.echo_events) std::printf("gatsbi: planner: its tables do not fit exec.memory_budget_mib; no inspection\n");
        return;
      }
      mission_.setLegSource(planner_.get());
      planner_task_.set(planner_.get());
      map_gate_.set(planner_.get());
      planner_telemetry_.set(planner_.get());
    }
  }
}

void Topology::setUpDetector() {
  if (!params_.detector.enabled) return;
  DetectorSetup d = firmware::setUpDetector(std::string(io_.detector_model_path), params_);
  if (!d.ok()) {
    // Fly without it, and say so (never a crash).
    writer_.writeText(io_.clock.nowUs(), log::Severity::kWarning, "detector: off: " + d.reason);
    detector_off_reason_ = d.reason;
    // And to the ground station (MAV_SEVERITY_WARNING). Sent now, before the link is polled: the
    // frame waits in the transmit path like any other.
    (void)link_.sendStatusText(4, d.ground_text);
    if (io_.echo_events) std::printf("gatsbi: detector: off: %s\n", d.reason.c_str());
    return;
  }
  detector_ = std::move(d.parts);
  writer_.writeText(io_.clock.nowUs(), log::Severity::kInfo, "detector: " + d.summary);
  if (io_.images == nullptr) {
    writer_.writeText(io_.clock.nowUs(), log::Severity::kInfo, "detector: no camera feeds it in this build: idle");
    return;
  }
  detector_->task.connect(*io_.images, detector_->camera, ray_caster_, defect_logger_);
  detector_task_.set(&detector_->task);
}

std::vector<config::Problem> Topology::build(std::span<const config::TaskEntry> table) {
  std::vector<config::Problem> problems;
  struct Known {
    std::string_view name;
    exec::Task* task;
    bool scheduled;
  };
  Known known[] = {
      {"log_flush", &log_flush_, false},
      {"telemetry", &telemetry_, false},
      {"mavlink_link", &link_task_, false},
      {"setpoint_stream", &setpoint_task_, false},
      {"mission", &mission_task_, false},
      {"planner", &planner_task_, false},
      {"detector", &detector_task_, false},
      {"lidar_rx", &lidar_task_, false},
      {"map_integrate", &map_gate_, false},
  };
  std::string names;
  for (const auto& k : known) names += (names.empty() ? "" : ", ") + std::string(k.name);
  for (std::size_t i = 0; i < table.size(); ++i) {
    const config::TaskEntry& row = table[i];
    const std::string key = "task[" + std::to_string(i) + "]";
    Known* match = nullptr;
    for (auto& k : known) {
      if (k.name == row.name) match = &k;
    }
    if (match == nullptr) {
      problems.push_back({key + ".name", "'" + row.name + "' is not a task of this build (tasks: " + names + ")"});
      continue;
    }
    match->scheduled = true;
    const exec::ScheduleError e = scheduler_.add(
        {match->name, row.rate_hz, row.budget_us, toExec(row.kind), static_cast<std::int32_t>(row.order)}, *match->task);
    if (e != exec::ScheduleError::kOk) problems.push_back({key, std::string(exec::toString(e))});
  }
  for (const auto& k : known) {
    if (!k.scheduled) problems.push_back({"task", "task '" + std::string(k.name) + "' of this build has no row in the schedule"});
  }
  if (problems.empty()) {
    const exec::ScheduleCheck c = scheduler_.check();
    if (!c.ok()) {
      std::string msg = std::string(exec::toString(c.error));
      if (!c.task.empty()) msg += " (task " + std::string(c.task) + ")";
      if (c.error == exec::ScheduleError::kFrameOverbooked) {
        msg += ": worst frame books " + std::to_string(c.worst_frame_us) + " us of " + std::to_string(c.frame_limit_us) +
               " us (frame at exec.base_rate_hz less exec.frame_margin_pct)";
      }
      problems.push_back({"schedule", msg});
    }
  }
  return problems;
}

exec::IoStatus Topology::shutdown() {
  telemetry_.writeAll();
  writer_.writeText(io_.clock.nowUs(), log::Severity::kInfo, "shutdown");
  return writer_.flush();
}

}  // namespace gatsbi::firmware
