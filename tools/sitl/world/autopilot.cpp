#include "tools/sitl/world/autopilot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "drivers/mavlink/messages.hpp"

namespace gatsbi::sitl {
namespace {
using namespace gatsbi::mavlink;
constexpr double kPi = std::numbers::pi;
constexpr double kGravity_m_s2 = 9.80665;
constexpr float kNanF = std::numeric_limits<float>::quiet_NaN();

// MAVLink enumeration values (common.xml).
constexpr std::uint8_t kMavTypeQuadrotor = 2;
constexpr std::uint8_t kMavAutopilotPx4 = 12;
constexpr std::uint8_t kMavStateStandby = 3;
constexpr std::uint8_t kMavStateActive = 4;
constexpr std::uint8_t kModeFlagCustom = 1;
constexpr std::uint8_t kModeFlagAuto = 4;
constexpr std::uint8_t kModeFlagGuided = 8;
constexpr std::uint8_t kModeFlagStabilize = 16;
constexpr std::uint8_t kModeFlagManual = 64;
constexpr std::uint8_t kModeFlagArmed = 128;
constexpr std::uint8_t kLandedOnGround = 1, kLandedInAir = 2, kLandedTakeoff = 3, kLandedLanding = 4;
constexpr std::uint8_t kResultAccepted = 0, kResultTemporarilyRejected = 1, kResultDenied = 2, kResultUnsupported = 3;
constexpr std::uint16_t kCmdRtl = 20, kCmdLand = 21, kCmdTakeoff = 22, kCmdSetMode = 176, kCmdDigicam = 203,
                        kCmdArm = 400, kCmdSetInterval = 511, kCmdRequestMessage = 512, kCmdImageStart = 2000,
                        kCmdImageStop = 2001, kCmdGimbalManagerPitchyaw = 1000;
// Gimbal devices this manager answers for (param7): 0 all, 1 the first non-MAVLink gimbal,
// 154 MAV_COMP_ID_GIMBAL. MAVLink's range for the pitch angle is −180..180°.
constexpr float kGimbalDeviceAll = 0.0f, kGimbalDeviceFirst = 1.0f, kGimbalDeviceCompId = 154.0f;
constexpr float kGimbalMaxAbsPitch_deg = 180.0f;
constexpr float kForceDisarmMagic = 21196.0f;
constexpr std::uint8_t kFrameLocalNed = 1, kFrameBodyFrd = 12;
constexpr std::uint8_t kSeverityWarning = 4, kSeverityInfo = 6;
// POSITION_TARGET_TYPEMASK bits (set = ignore).
constexpr std::uint16_t kIgnoreX = 1, kIgnoreY = 2, kIgnoreZ = 4, kIgnoreVx = 8, kIgnoreVy = 16, kIgnoreVz = 32,
                        kIgnoreYaw = 1024, kIgnoreYawRate = 2048;
constexpr std::uint8_t kPx4Main[] = {1, 2, 3, 4, 4, 4, 4, 6};   // by Px4Mode
constexpr std::uint8_t kPx4Sub[] = {0, 0, 0, 3, 2, 6, 5, 0};
constexpr double kOnGroundTolerance_m = 0.05;
constexpr double kCellFull_v = 4.2, kCellEmpty_v = 3.5;

Vec3 nedFromEnu(const Vec3& v) { return Vec3(v.y(), v.x(), -v.z()); }
Vec3 enuFromNed(const Vec3& v) { return Vec3(v.y(), v.x(), -v.z()); }
double wrapPi(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

// The share of the way a first-order lag of time constant tau moves toward its command in dt.
double lagFactor(double dt, double tau) { return tau > 0 ? 1.0 - std::exp(-dt / tau) : 1.0; }

}  // namespace

const char* toString(Px4Mode m) {
  switch (m) {
    case Px4Mode::kManual: return "MANUAL";
    case Px4Mode::kAltctl: return "ALTCTL";
    case Px4Mode::kPosctl: return "POSCTL";
    case Px4Mode::kHold: return "AUTO.LOITER";
    case Px4Mode::kTakeoff: return "AUTO.TAKEOFF";
    case Px4Mode::kLand: return "AUTO.LAND";
    case Px4Mode::kRtl: return "AUTO.RTL";
    case Px4Mode::kOffboard: return "OFFBOARD";
  }
  return "?";
}

std::uint32_t px4CustomMode(Px4Mode m) {
  const auto i = static_cast<std::size_t>(m);
  return static_cast<std::uint32_t>(kPx4Main[i]) << 16 | static_cast<std::uint32_t>(kPx4Sub[i]) << 24;
}

class AutopilotEmulator::Sink final : public FrameSink {
 public:
  explicit Sink(AutopilotEmulator& ap) : ap_(ap) {}
  void onFrame(const Frame& f) override { ap_.onFrame(f); }

 private:
  AutopilotEmulator& ap_;
};

AutopilotEmulator::AutopilotEmulator(exec::ByteStream& link, const AutopilotConfig& config)
    : link_(link), config_(config), encoder_(config.system_id, config.component_id) {
  pos_ = config_.home_enu_m;
  hold_pos_ = pos_;
  yaw_ = hold_yaw_ = config_.home_yaw_enu_rad;
  gimbal_pitch_ = gimbal_target_ = clampGimbal(0.0);
  tx_.reserve(config_.tx_capacity_bytes);
  const StreamRates& r = config_.rates;
  const std::array<std::pair<std::uint32_t, double>, 8> table = {{{Heartbeat::kMsgId, r.heartbeat_hz},
                                                                  {LocalPositionNed::kMsgId, r.local_position_ned_hz},
                                                                  {Odometry::kMsgId, r.odometry_hz},
                                                                  {Attitude::kMsgId, r.attitude_hz},
                                                                  {ExtendedSysState::kMsgId, r.extended_sys_state_hz},
                                                                  {SysStatus::kMsgId, r.sys_status_hz},
                                                                  {BatteryStatus::kMsgId, r.battery_status_hz},
                                                                  {HomePosition::kMsgId, r.home_position_hz}}};
  for (std::size_t i = 0; i < table.size(); ++i) streams_[i] = {table[i].first, table[i].second, table[i].second, 0};
}

Eigen::Quaterniond AutopilotEmulator::enuFromBody() const {
  // Tilt from the commanded acceleration: forward acceleration pitches the nose down.
  const Vec3 fwd(std::cos(yaw_), std::sin(yaw_), 0), left(-std::sin(yaw_), std::cos(yaw_), 0);
  const double g = kGravity_m_s2 + accel_.z();
  const double pitch_flu = std::atan2(accel_.dot(fwd), std::max(1.0, g));   // nose down for +forward
  const double roll_flu = -std::atan2(accel_.dot(left), std::max(1.0, g));  // right wing down for +right
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch_flu, Vec3::UnitY()) *
                            Eigen::AngleAxisd(roll_flu, Vec3::UnitX()));
}

bool AutopilotEmulator::onGround() const { return pos_.z() <= groundZ() + kOnGroundTolerance_m && vel_.z() <= 0.05; }

std::uint8_t AutopilotEmulator::landedState() const {
  if (!armed_) return kLandedOnGround;
  if (mode_ == Px4Mode::kTakeoff) return kLandedTakeoff;
  if (onGround()) return kLandedOnGround;
  if (mode_ == Px4Mode::kLand || (mode_ == Px4Mode::kRtl && rtl_phase_ == 3)) return kLandedLanding;
  return kLandedInAir;
}

double AutopilotEmulator::batteryRemaining() const {
  return std::clamp(1.0 - consumed_mah_ / config_.battery_capacity_mah, 0.0, 1.0);
}

void AutopilotEmulator::stepTo(exec::TimeUs now_us) {
  // Input first: messages act at the time they are read.
  std::array<std::uint8_t, 512> buf{};
  Sink sink(*this);
  for (int guard = 0; guard < 1024; ++guard) {
    const exec::IoResult r = link_.read(buf);
    if (r.status != exec::IoStatus::kOk || r.bytes == 0) break;
    parser_.feed(std::span<const std::uint8_t>(buf.data(), r.bytes), sink);
  }
  while (now_us_ < now_us) {
    const exec::TimeUs max_step = std::max<exec::TimeUs>(1, static_cast<exec::TimeUs>(config_.max_step_s * 1e6));
    const exec::TimeUs dt = std::min(max_step, now_us - now_us_);
    now_us_ += dt;
    integrate(static_cast<double>(dt) * 1e-6);
    slewGimbal(static_cast<double>(dt) * 1e-6);
    if (capture_remaining_ != 0 && capture_interval_us_ > 0 && now_us_ >= next_capture_us_) {
      trigger();
      next_capture_us_ += capture_interval_us_;
      if (capture_remaining_ > 0) --capture_remaining_;
    }
  }
  sendStreams();
  flush();
}

void AutopilotEmulator::onFrame(const Frame& f) {
  ++counters_.frames_in;
  if (f.msgid == CommandLong::kMsgId) handleCommand(f);
  else if (f.msgid == SetPositionTargetLocalNed::kMsgId) handleSetpoint(f);
  // HEARTBEATs from the companion and everything else: nothing to do.
}

void AutopilotEmulator::handleSetpoint(const Frame& f) {
  SetPositionTargetLocalNed m;
  decode(f, m);
  const bool for_us = (m.target_system == 0 || m.target_system == config_.system_id) &&
                      (m.target_component == 0 || m.target_component == config_.component_id);
  if (!for_us || m.coordinate_frame != kFrameLocalNed) {
    ++counters_.setpoints_ignored;
    return;
  }
  ++counters_.setpoints;
  Setpoint sp;
  const Vec3 p_ned(m.x_m, m.y_m, m.z_m), v_ned(m.vx_m_s, m.vy_m_s, m.vz_m_s);
  // NED axis n → ENU axis: x_ned = north = y_enu, y_ned = east = x_enu, z_ned = −z_enu.
  sp.has_pos[1] = !(m.type_mask & kIgnoreX) && std::isfinite(m.x_m);
  sp.has_pos[0] = !(m.type_mask & kIgnoreY) && std::isfinite(m.y_m);
  sp.has_pos[2] = !(m.type_mask & kIgnoreZ) && std::isfinite(m.z_m);
  sp.has_vel[1] = !(m.type_mask & kIgnoreVx) && std::isfinite(m.vx_m_s);
  sp.has_vel[0] = !(m.type_mask & kIgnoreVy) && std::isfinite(m.vy_m_s);
  sp.has_vel[2] = !(m.type_mask & kIgnoreVz) && std::isfinite(m.vz_m_s);
  sp.pos_enu = enuFromNed(p_ned) + config_.local_origin_enu_m;
  sp.vel_enu = enuFromNed(v_ned);
  sp.has_yaw = !(m.type_mask & kIgnoreYaw) && std::isfinite(m.yaw_rad);
  sp.has_yaw_rate = !(m.type_mask & kIgnoreYawRate) && std::isfinite(m.yaw_rate_rad_s);
  sp.yaw_enu = wrapPi(kPi / 2 - m.yaw_rad);
  sp.yaw_rate = -m.yaw_rate_rad_s;
  setpoint_ = sp;
  const double gap_s = last_setpoint_us_ < 0 ? 1e9 : (now_us_ - last_setpoint_us_) * 1e-6;
  if (gap_s > config_.offboard_timeout_s) stream_start_us_ = now_us_;
  last_setpoint_us_ = now_us_;
}

bool AutopilotEmulator::offboardStreamHealthy() const {
  if (last_setpoint_us_ < 0) return false;
  if ((now_us_ - last_setpoint_us_) * 1e-6 > config_.offboard_timeout_s) return false;
  return (now_us_ - stream_start_us_) * 1e-6 >= config_.offboard_min_stream_s;
}

bool AutopilotEmulator::setMode(Px4Mode m) {
  if (m == Px4Mode::kOffboard && !offboardStreamHealthy()) {
    ++counters_.offboard_refused;
    statusText(kSeverityWarning, "Switching to Offboard rejected: no setpoint stream");
    return false;
  }
  if ((m == Px4Mode::kTakeoff || m == Px4Mode::kRtl) && !armed_) return false;
  if (m == mode_) return true;
  mode_ = m;
  switch (m) {
    case Px4Mode::kTakeoff:
      hold_pos_ = pos_;
      takeoff_z_ = std::max(pos_.z(), groundZ() + config_.takeoff_alt_rel_m);
      break;
    case Px4Mode::kRtl: rtl_phase_ = 0; break;
    default:
      hold_pos_ = pos_;
      hold_yaw_ = yaw_;
      break;
  }
  return true;
}

void AutopilotEmulator::ack(const Frame& f, std::uint16_t command, std::uint8_t result) {
  CommandAck a;
  a.command = command;
  a.result = result;
  a.target_system = f.sysid;
  a.target_component = f.compid;
  send(a);
  if (result == kResultAccepted) ++counters_.commands_accepted;
  else ++counters_.commands_rejected;
}

void AutopilotEmulator::handleCommand(const Frame& f) {
  CommandLong c;
  decode(f, c);
  if (!((c.target_system == 0 || c.target_system == config_.system_id) &&
        (c.target_component == 0 || c.target_component == config_.component_id)))
    return;
  ++counters_.commands;
  const auto& p = c.params;
  switch (c.command) {
    case kCmdArm: {
      if (p[0] >= 0.5f) {
        if (!armed_) {
          armed_ = true;
          landed_since_us_ = -1;
          statusText(kSeverityInfo, "Armed");
        }
        ack(f, c.command, kResultAccepted);
      } else {
        const bool forced = p[1] == kForceDisarmMagic;
        if (armed_ && !onGround() && !forced) {
          ack(f, c.command, kResultDenied);
          return;
        }
        if (armed_ && !onGround()) falling_ = true;
        armed_ = false;
        ack(f, c.command, kResultAccepted);
      }
      return;
    }
    case kCmdTakeoff: {
      if (!armed_) {
        ack(f, c.command, kResultDenied);
        return;
      }
      mode_ = Px4Mode::kTakeoff;
      hold_pos_ = pos_;
      takeoff_z_ = groundZ() + config_.takeoff_alt_rel_m;
      if (std::isfinite(p[6])) takeoff_z_ = groundZ() + (p[6] - config_.home_alt_msl_m);
      takeoff_z_ = std::max(takeoff_z_, pos_.z());
      if (std::isfinite(p[3])) hold_yaw_ = wrapPi(kPi / 2 - p[3] * kPi / 180.0);
      else hold_yaw_ = yaw_;
      ack(f, c.command, kResultAccepted);
      return;
    }
    case kCmdSetMode: {
      const auto main = static_cast<std::uint8_t>(p[1]);
      const auto sub = static_cast<std::uint8_t>(p[2]);
      Px4Mode m;
      bool known = true;
      switch (main) {
        case 1: m = Px4Mode::kManual; break;
        case 2: m = Px4Mode::kAltctl; break;
        case 3: m = Px4Mode::kPosctl; break;
        case 6: m = Px4Mode::kOffboard; break;
        case 4:
          switch (sub) {
            case 2: m = Px4Mode::kTakeoff; break;
            case 3: m = Px4Mode::kHold; break;
            case 5: m = Px4Mode::kRtl; break;
            case 6: m = Px4Mode::kLand; break;
            default: known = false; m = Px4Mode::kHold; break;  // mission etc.: not emulated
          }
          break;
        default: known = false; m = Px4Mode::kHold; break;
      }
      if (!known) {
        ack(f, c.command, kResultUnsupported);
        return;
      }
      ack(f, c.command, setMode(m) ? kResultAccepted : kResultTemporarilyRejected);
      return;
    }
    case kCmdLand:
      if (!armed_) {
        ack(f, c.command, onGround() ? kResultAccepted : kResultDenied);
        return;
      }
      setMode(Px4Mode::kLand);
      ack(f, c.command, kResultAccepted);
      return;
    case kCmdRtl:
      ack(f, c.command, setMode(Px4Mode::kRtl) ? kResultAccepted : kResultDenied);
      return;
    case kCmdSetInterval: {
      const auto msgid = static_cast<std::uint32_t>(p[0]);
      for (Stream& s : streams_) {
        if (s.msgid != msgid) continue;
        if (p[1] < 0) s.rate_hz = 0;
        else if (p[1] == 0) s.rate_hz = s.default_hz;
        else s.rate_hz = 1e6 / p[1];
        s.next_us = now_us_;
        ack(f, c.command, kResultAccepted);
        return;
      }
      ack(f, c.command, kResultUnsupported);
      return;
    }
    case kCmdRequestMessage: {
      const auto msgid = static_cast<std::uint32_t>(p[0]);
      for (const Stream& s : streams_) {
        if (s.msgid == msgid) {
          ack(f, c.command, kResultAccepted);
          sendMessage(msgid);
          return;
        }
      }
      ack(f, c.command, kResultUnsupported);
      return;
    }
    case kCmdImageStart: {
      const double interval_s = p[1];
      const int total = static_cast<int>(p[2]);
      ack(f, c.command, kResultAccepted);
      trigger();
      if (interval_s > 0 && total != 1) {
        capture_interval_us_ = static_cast<exec::TimeUs>(interval_s * 1e6);
        capture_remaining_ = total > 1 ? total - 1 : -1;
        next_capture_us_ = now_us_ + capture_interval_us_;
      }
      return;
    }
    case kCmdImageStop:
      capture_remaining_ = 0;
      ack(f, c.command, kResultAccepted);
      return;
    case kCmdDigicam:
      ack(f, c.command, kResultAccepted);
      if (p[4] >= 0.5f) trigger();
      return;
    case kCmdGimbalManagerPitchyaw: {
      // param1 pitch (deg, up), param2 yaw (deg, right; a pitch-only gimbal ignores it), param3/4
      // rates (NaN: the gimbal's own), param5 flags (lock bits ignored: always body-relative),
      // param7 gimbal device.
      const bool ours = p[6] == kGimbalDeviceAll || p[6] == kGimbalDeviceFirst || p[6] == kGimbalDeviceCompId;
      if (!ours || !std::isfinite(p[0]) || std::abs(p[0]) > kGimbalMaxAbsPitch_deg) {
        ack(f, c.command, kResultDenied);
        return;
      }
      gimbal_target_ = clampGimbal(static_cast<double>(p[0]) * kPi / 180.0);
      ++counters_.gimbal_commands;
      ack(f, c.command, kResultAccepted);
      return;
    }
    default: ack(f, c.command, kResultUnsupported); return;
  }
}

double AutopilotEmulator::clampGimbal(double pitch_rad) const {
  const double lo = std::min(config_.gimbal_pitch_min_rad, config_.gimbal_pitch_max_rad);
  const double hi = std::max(config_.gimbal_pitch_min_rad, config_.gimbal_pitch_max_rad);
  return std::clamp(pitch_rad, lo, hi);
}

void AutopilotEmulator::slewGimbal(double dt_s) {
  const double error = gimbal_target_ - gimbal_pitch_;
  const double max_step = config_.gimbal_rate_rad_s * dt_s;
  if (config_.gimbal_rate_rad_s <= 0 || std::abs(error) <= max_step) {
    gimbal_pitch_ = gimbal_target_;
  } else {
    gimbal_pitch_ += error > 0 ? max_step : -max_step;
  }
}

void AutopilotEmulator::trigger() {
  CameraTriggerEvent e;
  e.seq = trigger_seq_++;
  e.time_us = now_us_;
  e.position_enu_m = pos_;
  e.enu_from_body = enuFromBody();
  e.yaw_enu_rad = yaw_;
  e.gimbal_pitch_rad = gimbal_pitch_;
  ++counters_.camera_triggers;
  CameraTrigger m;
  m.time_us = static_cast<std::uint64_t>(now_us_);
  m.seq = e.seq;
  send(m);
  if (camera_cb_) camera_cb_(e);
}

void AutopilotEmulator::integrate(double dt) {
  const MultirotorLimits& L = config_.limits;
  // Failsafe first: PX4 leaves OFFBOARD when the stream stops.
  if (mode_ == Px4Mode::kOffboard && (now_us_ - last_setpoint_us_) * 1e-6 > config_.offboard_timeout_s) {
    ++counters_.offboard_failsafes;
    mode_ = Px4Mode::kHold;
    hold_pos_ = pos_;
    hold_yaw_ = yaw_;
    statusText(kSeverityWarning, "Offboard setpoints lost: holding");
  }
  if (!armed_) {
    accel_ = Vec3::Zero();
    if (falling_ && pos_.z() > groundZ()) {
      vel_.z() -= kGravity_m_s2 * dt;
      pos_ += vel_ * dt;
    } else {
      falling_ = false;
      vel_ = Vec3::Zero();
    }
    if (pos_.z() < groundZ()) pos_.z() = groundZ();
    yaw_rate_ = 0;
    return;
  }
  // Targets per mode: position per axis (or none), velocity feed-forward, yaw.
  Vec3 target = hold_pos_, vff = Vec3::Zero();
  bool pos_axis[3] = {true, true, true};
  double yaw_target = hold_yaw_;
  bool yaw_rate_mode = false;
  double yaw_rate_cmd = 0;
  double max_up = L.max_speed_up_m_s, max_down = L.max_speed_down_m_s;
  switch (mode_) {
    case Px4Mode::kOffboard: {
      for (int a = 0; a < 3; ++a) {
        pos_axis[a] = setpoint_.has_pos[a];
        target[a] = setpoint_.has_pos[a] ? setpoint_.pos_enu[a] : pos_[a];
        vff[a] = setpoint_.has_vel[a] ? setpoint_.vel_enu[a] : 0.0;
        if (!setpoint_.has_pos[a] && !setpoint_.has_vel[a]) {
          pos_axis[a] = true;  // neither given: hold this axis where it is
          target[a] = hold_pos_[a];
        }
      }
      if (setpoint_.has_yaw) yaw_target = setpoint_.yaw_enu;
      else if (setpoint_.has_yaw_rate) {
        yaw_rate_mode = true;
        yaw_rate_cmd = setpoint_.yaw_rate;
      } else yaw_target = yaw_;
      hold_pos_ = pos_;  // a later failsafe holds here
      for (int a = 0; a < 3; ++a)
        if (setpoint_.has_pos[a] || !setpoint_.has_vel[a]) hold_pos_[a] = target[a];
      break;
    }
    case Px4Mode::kTakeoff:
      target = Vec3(hold_pos_.x(), hold_pos_.y(), takeoff_z_);
      max_up = std::min(max_up, config_.takeoff_speed_m_s);
      if (std::abs(pos_.z() - takeoff_z_) < 0.1) {
        mode_ = Px4Mode::kHold;
        hold_pos_ = target;
      }
      break;
    case Px4Mode::kLand:
      target = Vec3(hold_pos_.x(), hold_pos_.y(), pos_.z());
      pos_axis[2] = false;
      vff.z() = -config_.land_speed_m_s;
      break;
    case Px4Mode::kRtl: {
      // Climb in place to the return altitude, fly home at it, then descend and land.
      if (rtl_phase_ == 0) {
        hold_pos_ = Vec3(pos_.x(), pos_.y(), std::max(groundZ() + config_.rtl_alt_rel_m, pos_.z()));
        rtl_phase_ = 1;
      }
      const Vec3 home_high(config_.home_enu_m.x(), config_.home_enu_m.y(), hold_pos_.z());
      if (rtl_phase_ == 1 && std::abs(pos_.z() - hold_pos_.z()) < 0.3) rtl_phase_ = 2;
      if (rtl_phase_ == 2 && (pos_.head<2>() - home_high.head<2>()).norm() < 0.3) rtl_phase_ = 3;
      if (rtl_phase_ == 1) target = hold_pos_;
      else if (rtl_phase_ == 2) target = home_high;
      else {
        target = Vec3(home_high.x(), home_high.y(), pos_.z());
        pos_axis[2] = false;
        vff.z() = -config_.land_speed_m_s;
      }
      break;
    }
    default: break;  // hold / position modes without sticks: hold
  }
  // Position loop → velocity command, limited.
  Vec3 v_cmd = vff;
  for (int a = 0; a < 3; ++a)
    if (pos_axis[a]) v_cmd[a] += L.position_gain_1_s * (target[a] - pos_[a]);
  const double vxy = v_cmd.head<2>().norm();
  if (vxy > L.max_speed_xy_m_s) v_cmd.head<2>() *= L.max_speed_xy_m_s / vxy;
  v_cmd.z() = std::clamp(v_cmd.z(), -max_down, max_up);
  // Velocity loop → acceleration, limited.
  Vec3 a = L.velocity_gain_1_s * (v_cmd - vel_);
  const double an = a.norm();
  if (an > L.max_accel_m_s2) a *= L.max_accel_m_s2 / an;
  accel_ += (a - accel_) * lagFactor(dt, L.tilt_time_constant_s);
  vel_ += accel_ * dt;
  pos_ += vel_ * dt;
  if (pos_.z() < groundZ()) {
    pos_.z() = groundZ();
    if (vel_.z() < 0) vel_.z() = 0;
    vel_.head<2>() *= 0.5;  // ground friction
  }
  // Yaw.
  double rate = yaw_rate_mode ? yaw_rate_cmd : L.yaw_gain_1_s * wrapPi(yaw_target - yaw_);
  rate = std::clamp(rate, -L.max_yaw_rate_rad_s, L.max_yaw_rate_rad_s);
  yaw_rate_ += (rate - yaw_rate_) * lagFactor(dt, L.yaw_rate_time_constant_s);
  yaw_ = wrapPi(yaw_ + yaw_rate_ * dt);
  // Battery: hover current while armed, more when climbing fast.
  consumed_mah_ += config_.hover_current_a * (1.0 + 0.2 * std::abs(vel_.z())) * dt * 1000.0 / 3600.0;
  // Landing completes: on the ground in a landing mode, then disarm after a while.
  const bool landing = mode_ == Px4Mode::kLand || (mode_ == Px4Mode::kRtl && rtl_phase_ == 3);
  if (onGround() && (landing || mode_ != Px4Mode::kTakeoff)) {
    if (landed_since_us_ < 0) landed_since_us_ = now_us_;
    if (landing && (now_us_ - landed_since_us_) * 1e-6 >= config_.auto_disarm_s) {
      armed_ = false;
      mode_ = Px4Mode::kHold;
      hold_pos_ = pos_;
      landed_since_us_ = -1;
      statusText(kSeverityInfo, "Landing detected: disarmed");
    }
  } else {
    landed_since_us_ = -1;
  }
}

void AutopilotEmulator::sendStreams() {
  for (Stream& s : streams_) {
    if (s.rate_hz <= 0) continue;
    if (now_us_ < s.next_us) continue;
    sendMessage(s.msgid);
    const auto period = static_cast<exec::TimeUs>(1e6 / s.rate_hz);
    s.next_us += std::max<exec::TimeUs>(1, period);
    if (s.next_us <= now_us_) s.next_us = now_us_ + std::max<exec::TimeUs>(1, period);  // no bursts after a long step
  }
}

void AutopilotEmulator::sendMessage(std::uint32_t msgid) {
  const Vec3 p_ned = nedFromEnu(pos_ - config_.local_origin_enu_m);
  const Vec3 v_ned = nedFromEnu(vel_);
  const Eigen::Quaterniond q_enu_flu = enuFromBody();
  // NED-from-FRD = (NED-from-ENU) · (ENU-from-FLU) · (FLU-from-FRD).
  Eigen::Matrix3d ned_from_enu;
  ned_from_enu << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  const Eigen::Matrix3d flu_from_frd = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Matrix3d r = ned_from_enu * q_enu_flu.toRotationMatrix() * flu_from_frd;
  const Eigen::Quaterniond q(r);
  const Vec3 euler_frd = Vec3(std::atan2(r(2, 1), r(2, 2)), -std::asin(std::clamp(r(2, 0), -1.0, 1.0)),
                              std::atan2(r(1, 0), r(0, 0)));
  switch (msgid) {
    case Heartbeat::kMsgId: {
      Heartbeat h;
      h.type = kMavTypeQuadrotor;
      h.autopilot = kMavAutopilotPx4;
      h.base_mode = kModeFlagCustom | kModeFlagStabilize;
      if (armed_) h.base_mode |= kModeFlagArmed;
      if (mode_ == Px4Mode::kOffboard || mode_ >= Px4Mode::kHold) h.base_mode |= kModeFlagGuided;
      if (mode_ >= Px4Mode::kHold && mode_ <= Px4Mode::kRtl) h.base_mode |= kModeFlagAuto;
      if (mode_ <= Px4Mode::kPosctl) h.base_mode |= kModeFlagManual;
      h.custom_mode = px4CustomMode(mode_);
      h.system_status = armed_ ? kMavStateActive : kMavStateStandby;
      send(h);
      break;
    }
    case LocalPositionNed::kMsgId: {
      LocalPositionNed m;
      m.time_boot_ms = bootMs();
      m.x_m = static_cast<float>(p_ned.x());
      m.y_m = static_cast<float>(p_ned.y());
      m.z_m = static_cast<float>(p_ned.z());
      m.vx_m_s = static_cast<float>(v_ned.x());
      m.vy_m_s = static_cast<float>(v_ned.y());
      m.vz_m_s = static_cast<float>(v_ned.z());
      send(m);
      break;
    }
    case Odometry::kMsgId: {
      Odometry m;
      m.time_us = static_cast<std::uint64_t>(now_us_);
      m.frame_id = kFrameLocalNed;
      m.child_frame_id = kFrameBodyFrd;
      m.x_m = static_cast<float>(p_ned.x());
      m.y_m = static_cast<float>(p_ned.y());
      m.z_m = static_cast<float>(p_ned.z());
      m.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
      const Vec3 v_frd = r.transpose() * v_ned;
      m.vx_m_s = static_cast<float>(v_frd.x());
      m.vy_m_s = static_cast<float>(v_frd.y());
      m.vz_m_s = static_cast<float>(v_frd.z());
      m.yawspeed_rad_s = static_cast<float>(-yaw_rate_);
      m.pose_covariance.fill(0.0f);
      m.pose_covariance[0] = kNanF;  // unknown
      m.velocity_covariance.fill(0.0f);
      m.velocity_covariance[0] = kNanF;
      m.quality_pct = 100;
      send(m);
      break;
    }
    case Attitude::kMsgId: {
      Attitude m;
      m.time_boot_ms = bootMs();
      m.roll_rad = static_cast<float>(euler_frd.x());
      m.pitch_rad = static_cast<float>(euler_frd.y());
      m.yaw_rad = static_cast<float>(euler_frd.z());
      m.yawspeed_rad_s = static_cast<float>(-yaw_rate_);
      send(m);
      break;
    }
    case ExtendedSysState::kMsgId: {
      ExtendedSysState m;
      m.landed_state = landedState();
      send(m);
      break;
    }
    case SysStatus::kMsgId: {
      SysStatus m;
      constexpr std::uint32_t kSensors = 0x1 | 0x2 | 0x4 | 0x8 | 0x20 | 0x8000 | 0x200000;  // gyro acc mag baro gps motors ahrs
      m.onboard_control_sensors_present = m.onboard_control_sensors_enabled = m.onboard_control_sensors_health = kSensors;
      m.load_permille = 250;
      const double cell_v = kCellEmpty_v + (kCellFull_v - kCellEmpty_v) * batteryRemaining();
      m.voltage_battery_mv = static_cast<std::uint16_t>(cell_v * config_.battery_cells * 1000.0);
      m.current_battery_10ma = static_cast<std::int16_t>(armed_ ? config_.hover_current_a * 100.0 : 50.0);
      m.battery_remaining_pct = static_cast<std::int8_t>(std::lround(batteryRemaining() * 100.0));
      send(m);
      break;
    }
    case BatteryStatus::kMsgId: {
      BatteryStatus m;
      m.battery_function = 1;  // all
      m.type = 3;              // LiPo
      m.temperature_cdegc = 2500;
      m.voltages_mv.fill(0xFFFF);
      const double cell_v = kCellEmpty_v + (kCellFull_v - kCellEmpty_v) * batteryRemaining();
      m.voltages_mv[0] = static_cast<std::uint16_t>(cell_v * config_.battery_cells * 1000.0);
      m.current_battery_10ma = static_cast<std::int16_t>(armed_ ? config_.hover_current_a * 100.0 : 50.0);
      m.current_consumed_mah = static_cast<std::int32_t>(consumed_mah_);
      m.energy_consumed_hj = -1;
      m.battery_remaining_pct = static_cast<std::int8_t>(std::lround(batteryRemaining() * 100.0));
      send(m);
      break;
    }
    case HomePosition::kMsgId: {
      HomePosition m;
      m.latitude_dege7 = static_cast<std::int32_t>(std::lround(config_.home_lat_deg * 1e7));
      m.longitude_dege7 = static_cast<std::int32_t>(std::lround(config_.home_lon_deg * 1e7));
      m.altitude_msl_mm = static_cast<std::int32_t>(std::lround(config_.home_alt_msl_m * 1000.0));
      const Vec3 h = nedFromEnu(config_.home_enu_m - config_.local_origin_enu_m);
      m.x_m = static_cast<float>(h.x());
      m.y_m = static_cast<float>(h.y());
      m.z_m = static_cast<float>(h.z());
      m.q = {1.0f, 0.0f, 0.0f, 0.0f};
      m.time_us = static_cast<std::uint64_t>(now_us_);
      send(m);
      break;
    }
    default: break;
  }
}

template <class M>
void AutopilotEmulator::send(const M& msg) {
  std::array<std::uint8_t, kMaxFrameLen> frame{};
  const std::size_t n = encoder_.encode(msg, frame);
  if (n == 0) return;
  if (tx_.size() + n > config_.tx_capacity_bytes) {
    counters_.bytes_dropped += n;
    return;
  }
  tx_.insert(tx_.end(), frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(n));
  ++counters_.frames_out;
}

void AutopilotEmulator::statusText(std::uint8_t severity, const char* text) {
  StatusText m;
  m.severity = severity;
  m.setText(text);
  send(m);
}

void AutopilotEmulator::flush() {
  std::size_t sent = 0;
  while (sent < tx_.size()) {
    const exec::IoResult r = link_.write(std::span<const std::uint8_t>(tx_.data() + sent, tx_.size() - sent));
    if (r.status != exec::IoStatus::kOk || r.bytes == 0) break;
    sent += r.bytes;
  }
  tx_.erase(tx_.begin(), tx_.begin() + static_cast<std::ptrdiff_t>(sent));
}

}  // namespace gatsbi::sitl
