#pragma once
// The mission executive: arming, take-off, the flight itself and the way down. It flies either
//  - a fixed route (mission.waypoints, the bench's test mission): the ENU waypoints relative to
//    where the vehicle armed, in order, holding briefly at each, then RTL or land; or
//  - legs from a mission::LegSource (the inspection planner, or a precomputed SITL route): each
//    leg's collision-free polyline is time-parameterised (core/motion/trajectory.hpp, the vehicle's
//    speed and acceleration limits) and streamed as setpoints with the stop's heading; the gimbal
//    is pointed at the start of the leg; at the stop, once within mission.capture_tolerance_m and
//    the heading tolerance, the vehicle holds for mission.capture_settle_s, the camera is
//    triggered and the capture (the pose it was taken from) goes back to the source. When the
//    source has nothing left it has usually brought the vehicle home: then LAND, else RTL.
//    A leg the source reports blocked while it is flown (LegSource::legBlocked: structure mapped
//    across the rest of it) is stopped: the setpoint becomes where the vehicle is, and the source
//    is told (onLegAborted) and asked for another.
// Everything goes through the AutopilotLink; this class only decides what to ask for next, so it
// runs the same on the bench, in SITL and in tests.
//
// Failsafe: a lost link during the flight enters link_lost (nothing can be commanded; the
// autopilot's own offboard-loss failsafe holds or returns). If the link comes back, the executive
// holds where the vehicle is for mission.link_loss_hold_s and then returns home (RTL); it does
// not resume the inspection on its own. A link that stays lost for 60 s ends the mission (aborted).
// Disarmed from take-off to the way home (the autopilot's landing detector or failsafe, the
// operator): the mission ends aborted at once. On the ground for 1.5 s in the middle of the flight
// (the autopilot's EXTENDED_SYS_STATE after it had said in_air): a touchdown (`touchdowns`); the
// leg is aborted, LAND is asked for where it is, and once disarmed the mission ends aborted, not
// done: flying on would take off again from wherever it came down.
//
// PX4:       arm → NAV_TAKEOFF → climb (setpoints already streaming, holding the take-off point)
//            → OFFBOARD once the link says the stream has run ≥ 1 s → waypoints → RTL / LAND.
// ArduPilot: GUIDED → arm → NAV_TAKEOFF → climb → setpoints → waypoints → RTL / LAND.
// The setpoint moves toward the current waypoint at vehicle.max_speed_m_s (a carrot), so the
// autopilot is never handed a jump of the whole leg. A lost link aborts the mission: the
// autopilot's own failsafe is in charge then, and the mission does not resume on its own.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/exec/clock.hpp"
#include "core/exec/scheduler.hpp"
#include "core/log/writer.hpp"
#include "core/mission/leg_source.hpp"
#include "core/motion/trajectory.hpp"
#include "drivers/mavlink/link.hpp"

namespace gatsbi::firmware {

inline constexpr std::size_t kMaxMissionWaypoints = 256;  // config::kMaxWaypoints

struct MissionConfig {
  double takeoff_altitude_m = 3.0;
  double tolerance_m = 0.5;
  exec::TimeUs hold_us = 1'000'000;
  bool home_return = true;
  double max_speed_m_s = 2.0;
  std::array<mavlink::Vec3, kMaxMissionWaypoints> waypoints_enu_m{};  // from home
  std::size_t waypoint_count = 0;
  // Leg mode (waypoint_count == 0 and a source): where the legs come from.
  mission::LegSource* legs = nullptr;
  double max_accel_m_s2 = 1.0;
  double capture_tolerance_m = 0.15;
  double capture_yaw_tolerance_rad = 0.035;
  exec::TimeUs capture_settle_us = 300'000;
  double transit_yaw_rate_rad_s = 0.0;  // turn while flying a leg (motion::transitYawOffsetRad)
  exec::TimeUs link_loss_hold_us = 5'000'000;
  bool gimbal = false;           // point the gimbal at each stop's pitch (else the camera's pitch is fixed)
  double camera_pitch_rad = 0.0;  // fixed mounts: the optical axis' pitch
};

enum class MissionPhase : std::uint8_t {
  kIdle,         // no waypoints: nothing to fly
  kWaitLink,     // waiting for the autopilot and a position
  kGuided,       // ArduPilot: asking for GUIDED before arming
  kArm,
  kTakeoff,
  kClimb,
  kOffboard,     // PX4: asking for OFFBOARD once the stream has run long enough
  kFly,
  kHold,
  kSettle,       // at a stop: holding before the picture
  kLinkLost,     // the autopilot link is down: the autopilot's failsafe is in charge
  kLinkHold,     // the link came back: holding before returning home
  kReturn,       // RTL or LAND requested
  kLanding,
  kDone,
  kAborted,
};
std::string_view toString(MissionPhase phase);

struct MissionCounters {
  std::uint64_t runs = 0;
  std::uint64_t waypoints_reached = 0;
  std::uint64_t command_failures = 0;
  std::uint64_t offboard_waits = 0;  // runs in which the link refused OFFBOARD for want of stream
  std::uint64_t legs = 0;            // legs started
  std::uint64_t legs_completed = 0;
  std::uint64_t leg_timeouts = 0;    // legs given up (the vehicle did not reach the stop in time)
  std::uint64_t legs_blocked = 0;    // legs stopped short: the source found structure mapped across them
  std::uint64_t captures = 0;        // camera triggers
  std::uint64_t plan_waits = 0;      // steps spent holding for the planner
  std::uint64_t link_losses = 0;
  std::uint64_t touchdowns = 0;      // on the ground in the middle of the flight (then it lands there)
};

class WaypointMission {
 public:
  // log may be null. echo: also print each message on stdout (the flight program does).
  WaypointMission(const MissionConfig& config, mavlink::AutopilotLink& link, log::FlightLogWriter* log, bool echo);

  void step(exec::TimeUs now_us);

  MissionPhase phase() const { return phase_; }
  bool legMode() const { return config_.waypoint_count == 0 && config_.legs != nullptr; }
  // Leg mode: where the legs come from (before the mission starts; ignored with waypoints).
  void setLegSource(mission::LegSource* source) {
    config_.legs = source;
    if (phase_ == MissionPhase::kIdle && legMode()) phase_ = MissionPhase::kWaitLink;
  }
  std::size_t waypointIndex() const { return index_; }
  const mavlink::Vec3& homeEnu() const { return home_enu_m_; }
  const MissionCounters& counters() const { return counters_; }

 private:
  void enter(MissionPhase phase, exec::TimeUs now_us);
  void abort(exec::TimeUs now_us, std::string_view why);
  // Follows a command ticket: true once accepted; false while pending; aborts on failure.
  bool commandDone(exec::TimeUs now_us, std::string_view what, bool& failed);
  void holdAt(const mavlink::Vec3& pos_enu_m);
  void moveCarrot(const mavlink::Vec3& target_enu_m, double dt_s);
  mavlink::Vec3 target(std::size_t i) const;
  mission::VehicleView view(exec::TimeUs now_us) const;
  void flyLeg(exec::TimeUs now_us);
  void startLeg(exec::TimeUs now_us);
  void capture(exec::TimeUs now_us);
  void note(exec::TimeUs now_us, log::Severity severity, const char* text);

  MissionConfig config_;
  mavlink::AutopilotLink& link_;
  log::FlightLogWriter* log_;
  bool echo_;
  MissionPhase phase_;
  exec::TimeUs phase_since_us_ = 0;
  exec::TimeUs last_step_us_ = 0;
  bool have_last_step_ = false;
  mavlink::CommandTicket ticket_ = mavlink::kNoTicket;
  mavlink::Vec3 home_enu_m_{};
  double yaw_enu_rad_ = 0.0;
  mavlink::Vec3 carrot_enu_m_{};
  std::size_t index_ = 0;
  exec::TimeUs hold_until_us_ = 0;
  exec::TimeUs wait_home_since_us_ = -1;
  bool seen_takeoff_mode_ = false;
  int offboard_rejections_ = 0;
  exec::TimeUs retry_at_us_ = 0;
  // Leg mode.
  mission::Leg leg_;
  motion::Trajectory trajectory_{mission::kMaxLegPoints};
  bool leg_active_ = false;
  exec::TimeUs leg_start_us_ = 0;
  double transit_turn_sign_ = -1.0;  // the transit turn's way: flipped at every leg (the first turns left)
  MissionPhase lost_in_ = MissionPhase::kIdle;
  std::int32_t capture_index_ = 0;
  bool land_here_ = false;
  bool seen_in_air_ = false;   // the autopilot has said in_air (EXTENDED_SYS_STATE) since the take-off
  bool touched_down_ = false;  // on the ground mid-flight: landing there, then aborted
  exec::TimeUs on_ground_since_us_ = -1;  // on_ground in a flight phase since (-1: not)
  MissionCounters counters_{};
};

// The scheduler's mission task.
class MissionTask final : public exec::Task {
 public:
  MissionTask(const exec::Clock& clock, WaypointMission& mission) : clock_(clock), mission_(mission) {}
  void run(exec::Budget&) override { mission_.step(clock_.nowUs()); }

 private:
  const exec::Clock& clock_;
  WaypointMission& mission_;
};

}  // namespace gatsbi::firmware
