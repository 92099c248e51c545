#pragma once
// PX4-like autopilot emulator for SITL: a point-mass multirotor with speed and acceleration limits
// and a position controller, behind real MAVLink 2 bytes on an exec::ByteStream (drivers/mavlink's
// parser, encoder and typed messages), so the flight link code under test is the code that flies.
//
// Semantics copied from PX4 (see README.md): custom_mode main mode in bits 16–23, sub mode in
// 24–31; OFFBOARD is refused unless SET_POSITION_TARGET_LOCAL_NED has streamed without a gap
// > 0.5 s for ≥ 1 s; in OFFBOARD a gap > 0.5 s is a failsafe to hold (AUTO.LOITER); takeoff, land
// and return-to-launch are AUTO sub modes; after landing it disarms itself after 2 s.
// A one-axis (pitch) camera gimbal answers MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW (see README.md).
// Deterministic: time only moves through step()/stepTo(), the SITL's stepped clock.
#include <array>
#include <cstdint>
#include <functional>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include "core/exec/clock.hpp"
#include "core/exec/io.hpp"
#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/parser.hpp"
#include "tools/sitl/world/world.hpp"

namespace gatsbi::sitl {

struct MultirotorLimits {
  double max_speed_xy_m_s = 5.0;
  double max_speed_up_m_s = 3.0;
  double max_speed_down_m_s = 1.5;
  double max_accel_m_s2 = 4.0;
  double max_yaw_rate_rad_s = 1.6;
  double position_gain_1_s = 1.2;  // velocity command per metre of error
  double velocity_gain_1_s = 4.0;  // acceleration per m/s of error
  double yaw_gain_1_s = 2.5;
  // Attitude response: the acceleration (the thrust's tilt) and the yaw rate follow their commands
  // with a first-order lag of these time constants, as a real airframe's attitude loop does (0:
  // at once). Without it the tilt stepped by up to 3 degrees at every 20 Hz setpoint, faster than
  // any attitude stream can tell, and the LiDAR scans placed with the streamed attitude smeared
  // surfaces by 0.1-0.5 m at range.
  double tilt_time_constant_s = 0.1;
  double yaw_rate_time_constant_s = 0.1;
};

// Stream rates in Hz (0: off); SET_MESSAGE_INTERVAL changes them at run time.
struct StreamRates {
  double heartbeat_hz = 1.0;
  double local_position_ned_hz = 30.0;
  double odometry_hz = 30.0;
  double attitude_hz = 30.0;
  double extended_sys_state_hz = 5.0;
  double sys_status_hz = 1.0;
  double battery_status_hz = 1.0;
  double home_position_hz = 0.5;
};

struct AutopilotConfig {
  std::uint8_t system_id = 1;
  std::uint8_t component_id = 1;
  Vec3 home_enu_m = Vec3::Zero();    // start position on the ground (world frame)
  double home_yaw_enu_rad = 0.0;
  // LOCAL_POSITION_NED etc. are NED of (world ENU − local_origin): with the default origin the
  // link's ENU equals the world frame.
  Vec3 local_origin_enu_m = Vec3::Zero();
  double home_lat_deg = 47.397742, home_lon_deg = 8.545594, home_alt_msl_m = 488.0;
  double takeoff_alt_rel_m = 2.5;  // NAV_TAKEOFF without an altitude (PX4 MIS_TAKEOFF_ALT)
  double takeoff_speed_m_s = 1.5;
  double land_speed_m_s = 0.7;
  double rtl_alt_rel_m = 30.0;     // RTL climbs to at least this above home
  double offboard_timeout_s = 0.5;
  double offboard_min_stream_s = 1.0;
  double auto_disarm_s = 2.0;
  double max_step_s = 0.005;       // integration sub-step
  MultirotorLimits limits;
  StreamRates rates;
  double battery_capacity_mah = 5000.0;
  double hover_current_a = 18.0;
  int battery_cells = 4;
  std::size_t tx_capacity_bytes = 64 * 1024;  // queued output beyond this is dropped and counted
  // Pitch gimbal: camera elevation relative to the body, positive up (MAVLink's sense). Requests
  // are clamped to [min, max] and slewed to at rate (≤ 0: instantly). Starts level (0, clamped).
  double gimbal_pitch_min_rad = -std::numbers::pi / 2;
  double gimbal_pitch_max_rad = std::numbers::pi / 2;
  double gimbal_rate_rad_s = 1.5;
};

enum class Px4Mode : std::uint8_t { kManual, kAltctl, kPosctl, kHold, kTakeoff, kLand, kRtl, kOffboard };
const char* toString(Px4Mode m);
std::uint32_t px4CustomMode(Px4Mode m);

struct CameraTriggerEvent {
  std::uint32_t seq = 0;
  exec::TimeUs time_us = 0;  // sim clock
  Vec3 position_enu_m = Vec3::Zero();
  Eigen::Quaterniond enu_from_body = Eigen::Quaterniond::Identity();  // body FLU
  double yaw_enu_rad = 0;
  // The gimbal's pitch at the trigger instant: relative to the body, positive up (camera.hpp's
  // cameraPoseFromBody() takes it positive down: pass −gimbal_pitch_rad).
  double gimbal_pitch_rad = 0;
};

struct AutopilotCounters {
  std::uint64_t frames_in = 0;
  std::uint64_t setpoints = 0;
  std::uint64_t setpoints_ignored = 0;  // wrong frame or target
  std::uint64_t commands = 0;
  std::uint64_t commands_accepted = 0;
  std::uint64_t commands_rejected = 0;   // denied / temporarily rejected / unsupported
  std::uint64_t offboard_refused = 0;
  std::uint64_t offboard_failsafes = 0;
  std::uint64_t camera_triggers = 0;
  std::uint64_t gimbal_commands = 0;     // DO_GIMBAL_MANAGER_PITCHYAW accepted
  std::uint64_t frames_out = 0;
  std::uint64_t bytes_dropped = 0;       // tx queue overflow
};

class AutopilotEmulator {
 public:
  AutopilotEmulator(exec::ByteStream& link, const AutopilotConfig& config = {});

  void setCameraCallback(std::function<void(const CameraTriggerEvent&)> cb) { camera_cb_ = std::move(cb); }
  // Reads the link, handles messages, integrates the vehicle to now, sends due streams.
  void stepTo(exec::TimeUs now_us);
  void step(exec::TimeUs dt_us) { stepTo(now_us_ + dt_us); }
  exec::TimeUs nowUs() const { return now_us_; }

  // Ground truth (world frame).
  const Vec3& positionEnu() const { return pos_; }
  const Vec3& velocityEnu() const { return vel_; }
  double yawEnu() const { return yaw_; }
  Eigen::Quaterniond enuFromBody() const;  // body FLU
  bool armed() const { return armed_; }
  double gimbalPitchRad() const { return gimbal_pitch_; }         // now, body-relative, positive up
  double gimbalTargetPitchRad() const { return gimbal_target_; }  // the clamped request
  Px4Mode mode() const { return mode_; }
  std::uint8_t landedState() const;
  double batteryRemaining() const;  // 0..1
  const AutopilotCounters& counters() const { return counters_; }
  const mavlink::ParserStats& parserStats() const { return parser_.stats(); }

 private:
  class Sink;
  struct Stream {
    std::uint32_t msgid = 0;
    double rate_hz = 0;
    double default_hz = 0;
    exec::TimeUs next_us = 0;
  };
  struct Setpoint {
    bool has_pos[3] = {false, false, false};
    bool has_vel[3] = {false, false, false};
    Vec3 pos_enu = Vec3::Zero();
    Vec3 vel_enu = Vec3::Zero();
    bool has_yaw = false, has_yaw_rate = false;
    double yaw_enu = 0, yaw_rate = 0;
  };

  void onFrame(const mavlink::Frame& f);
  void handleCommand(const mavlink::Frame& f);
  void handleSetpoint(const mavlink::Frame& f);
  void ack(const mavlink::Frame& f, std::uint16_t command, std::uint8_t result);
  bool setMode(Px4Mode m);
  bool offboardStreamHealthy() const;
  void integrate(double dt_s);
  void sendStreams();
  void sendMessage(std::uint32_t msgid);
  template <class M>
  void send(const M& msg);
  void statusText(std::uint8_t severity, const char* text);
  void trigger();
  void slewGimbal(double dt_s);
  double clampGimbal(double pitch_rad) const;
  void flush();
  double groundZ() const { return config_.home_enu_m.z(); }
  bool onGround() const;
  std::uint32_t bootMs() const { return static_cast<std::uint32_t>(now_us_ / 1000); }

  exec::ByteStream& link_;
  AutopilotConfig config_;
  mavlink::Parser parser_;
  mavlink::FrameEncoder encoder_;
  std::vector<std::uint8_t> tx_;
  std::function<void(const CameraTriggerEvent&)> camera_cb_;
  exec::TimeUs now_us_ = 0;

  Vec3 pos_, vel_ = Vec3::Zero(), accel_ = Vec3::Zero();
  double yaw_ = 0, yaw_rate_ = 0;
  bool armed_ = false;
  Px4Mode mode_ = Px4Mode::kHold;
  Vec3 hold_pos_;
  double hold_yaw_ = 0;
  double takeoff_z_ = 0;
  int rtl_phase_ = 0;  // 0 start, 1 climb, 2 cruise home, 3 descend
  exec::TimeUs landed_since_us_ = -1;
  bool falling_ = false;

  Setpoint setpoint_;
  exec::TimeUs last_setpoint_us_ = -1;
  exec::TimeUs stream_start_us_ = -1;

  std::uint32_t trigger_seq_ = 0;
  int capture_remaining_ = 0;      // interval capture: images left (−1: until stopped)
  exec::TimeUs capture_interval_us_ = 0;
  exec::TimeUs next_capture_us_ = 0;

  double gimbal_pitch_ = 0, gimbal_target_ = 0;

  double consumed_mah_ = 0;
  std::array<Stream, 8> streams_{};
  AutopilotCounters counters_;
};

}  // namespace gatsbi::sitl
