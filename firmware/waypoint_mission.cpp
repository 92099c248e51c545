#include "firmware/waypoint_mission.hpp"

#include <cmath>
#include <cstdio>

namespace gatsbi::firmware {
namespace {

using mavlink::AutopilotKind;
using mavlink::CommandResult;
using mavlink::FlightMode;
using mavlink::Vec3;

// A take-off that has not reached its altitude in this long has failed.
constexpr exec::TimeUs kClimbTimeoutUs = 60'000'000;
// PX4 takes off to AMSL altitude, so the mission waits this long for HOME_POSITION before arming;
// without it PX4 climbs to its own default height and OFFBOARD finishes the climb.
constexpr exec::TimeUs kHomeWaitUs = 5'000'000;
// OFFBOARD refused by the autopilot (the stream looked too young from its side): asked again this
// many times, kOffboardRetryUs apart, before the mission gives up.
constexpr int kOffboardAttempts = 5;
constexpr exec::TimeUs kOffboardRetryUs = 500'000;

double distance(const Vec3& a, const Vec3& b) {
  const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

bool active(MissionPhase p) { return p >= MissionPhase::kGuided && p <= MissionPhase::kSettle; }

// A lost link that has not come back in this long ends the mission.
constexpr exec::TimeUs kLinkLostGiveUpUs = 60'000'000;
// A leg that takes this much longer than its trajectory is given up.
constexpr exec::TimeUs kLegSlackUs = 20'000'000;
// On the ground this long in a flight phase (EXTENDED_SYS_STATE) is a touchdown: longer than the
// heartbeat period, so that a disarm in the air (on_ground at once) shows as the disarm it is.
constexpr exec::TimeUs kTouchdownConfirmUs = 1'500'000;

double wrapAngle(double a) {
  while (a > 3.14159265358979323846) a -= 2 * 3.14159265358979323846;
  while (a < -3.14159265358979323846) a += 2 * 3.14159265358979323846;
  return a;
}

}  // namespace

std::string_view toString(MissionPhase phase) {
  switch (phase) {
    case MissionPhase::kIdle: return "idle";
    case MissionPhase::kWaitLink: return "wait_link";
    case MissionPhase::kGuided: return "guided";
    case MissionPhase::kArm: return "arm";
    case MissionPhase::kTakeoff: return "takeoff";
    case MissionPhase::kClimb: return "climb";
    case MissionPhase::kOffboard: return "offboard";
    case MissionPhase::kFly: return "fly";
    case MissionPhase::kHold: return "hold";
    case MissionPhase::kSettle: return "settle";
    case MissionPhase::kLinkLost: return "link_lost";
    case MissionPhase::kLinkHold: return "link_hold";
    case MissionPhase::kReturn: return "return";
    case MissionPhase::kLanding: return "landing";
    case MissionPhase::kDone: return "done";
    case MissionPhase::kAborted: return "aborted";
  }
  return "?";
}

WaypointMission::WaypointMission(const MissionConfig& config, mavlink::AutopilotLink& link, log::FlightLogWriter* log,
                                 bool echo)
    : config_(config),
      link_(link),
      log_(log),
      echo_(echo),
      phase_(config.waypoint_count == 0 && config.legs == nullptr ? MissionPhase::kIdle : MissionPhase::kWaitLink) {
  if (config_.waypoint_count > kMaxMissionWaypoints) config_.waypoint_count = kMaxMissionWaypoints;
}

void WaypointMission::note(exec::TimeUs now_us, log::Severity severity, const char* text) {
  if (log_ != nullptr) log_->writeText(now_us, severity, text);
  if (echo_) {
    std::printf("gatsbi: t=%.3f %s\n", static_cast<double>(now_us) / 1e6, text);
    std::fflush(stdout);
  }
}

void WaypointMission::enter(MissionPhase phase, exec::TimeUs now_us) {
  phase_ = phase;
  phase_since_us_ = now_us;
  ticket_ = mavlink::kNoTicket;
  char text[96];
  std::snprintf(text, sizeof text, "mission: phase %.*s", static_cast<int>(toString(phase).size()), toString(phase).data());
  note(now_us, log::Severity::kInfo, text);
}

void WaypointMission::abort(exec::TimeUs now_us, std::string_view why) {
  link_.setStreaming(false);
  char text[160];
  std::snprintf(text, sizeof text, "mission: aborted in phase %.*s: %.*s", static_cast<int>(toString(phase_).size()),
                toString(phase_).data(), static_cast<int>(why.size()), why.data());
  phase_ = MissionPhase::kAborted;
  phase_since_us_ = now_us;
  note(now_us, log::Severity::kError, text);
}

bool WaypointMission::commandDone(exec::TimeUs now_us, std::string_view what, bool& failed) {
  failed = false;
  const mavlink::CommandOutcome o = link_.outcome(ticket_);
  if (o.result == CommandResult::kAccepted) return true;
  if (o.result == CommandResult::kPending) return false;
  failed = true;
  ++counters_.command_failures;
  char text[128];
  std::snprintf(text, sizeof text, "%.*s %.*s (MAV_RESULT %u after %u attempts)", static_cast<int>(what.size()),
                what.data(), static_cast<int>(toString(o.result).size()), toString(o.result).data(), o.mav_result,
                o.attempts);
  abort(now_us, text);
  return false;
}

Vec3 WaypointMission::target(std::size_t i) const {
  const Vec3& w = config_.waypoints_enu_m[i];
  return {home_enu_m_.x + w.x, home_enu_m_.y + w.y, home_enu_m_.z + w.z};
}

void WaypointMission::holdAt(const Vec3& pos_enu_m) {
  carrot_enu_m_ = pos_enu_m;
  link_.setSetpoint({pos_enu_m, {}, yaw_enu_rad_});
}

void WaypointMission::moveCarrot(const Vec3& target_enu_m, double dt_s) {
  const Vec3 d{target_enu_m.x - carrot_enu_m_.x, target_enu_m.y - carrot_enu_m_.y, target_enu_m.z - carrot_enu_m_.z};
  const double len = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  const double step = config_.max_speed_m_s * dt_s;
  Vec3 vel{};
  if (len <= step || len < 1e-9) {
    carrot_enu_m_ = target_enu_m;
  } else {
    const Vec3 u{d.x / len, d.y / len, d.z / len};
    carrot_enu_m_ = {carrot_enu_m_.x + u.x * step, carrot_enu_m_.y + u.y * step, carrot_enu_m_.z + u.z * step};
    vel = {u.x * config_.max_speed_m_s, u.y * config_.max_speed_m_s, u.z * config_.max_speed_m_s};
  }
  link_.setSetpoint({carrot_enu_m_, vel, yaw_enu_rad_});
}

void WaypointMission::step(exec::TimeUs now_us) {
  ++counters_.runs;
  const double dt_s = have_last_step_ ? static_cast<double>(now_us - last_step_us_) / 1e6 : 0.0;
  last_step_us_ = now_us;
  have_last_step_ = true;
  if (active(phase_) && !link_.up()) {
    if (!legMode() || phase_ < MissionPhase::kFly) {
      abort(now_us, "autopilot link lost; its failsafe is in charge");
      return;
    }
    ++counters_.link_losses;
    lost_in_ = phase_;
    enter(MissionPhase::kLinkLost, now_us);
    note(now_us, log::Severity::kWarning, "mission: link lost in flight; the autopilot's failsafe is in charge until it returns");
    return;
  }
  const mavlink::VehicleState& v = link_.vehicle();
  const bool px4 = link_.config().autopilot == AutopilotKind::kPx4;
  const Vec3 takeoff_point{home_enu_m_.x, home_enu_m_.y, home_enu_m_.z + config_.takeoff_altitude_m};
  bool failed = false;
  // The leg source sees the climb too (the space the vehicle flies through is free).
  if (legMode() && phase_ >= MissionPhase::kTakeoff && phase_ <= MissionPhase::kOffboard) config_.legs->observe(view(now_us));
  // Disarmed while the mission flies (a landing the autopilot detected, its failsafe, the
  // operator): nothing asked for from here will fly, so the mission ends, and says so.
  if (!v.armed && phase_ >= MissionPhase::kTakeoff && phase_ <= MissionPhase::kLinkHold && phase_ != MissionPhase::kLinkLost) {
    abort(now_us, "the vehicle disarmed in flight (the autopilot, its failsafe or the operator)");
    return;
  }
  // On the ground in the middle of the flight (a leg or a setpoint that led down, a fall): an
  // unplanned touchdown. Flying on would take off again from wherever it is; it lands there and
  // the mission ends aborted once disarmed. It must last kTouchdownConfirmUs: a disarmed
  // autopilot says on_ground at once, and its heartbeat (the armed flag) may come up to a second
  // later; that case is the disarm above.
  if (v.landed_state == mavlink::mav::kLandedStateInAir) seen_in_air_ = true;
  const bool flying = phase_ == MissionPhase::kFly || phase_ == MissionPhase::kHold || phase_ == MissionPhase::kSettle;
  if (!flying || !seen_in_air_ || v.landed_state != mavlink::mav::kLandedStateOnGround) {
    on_ground_since_us_ = -1;
  } else if (on_ground_since_us_ < 0) {
    on_ground_since_us_ = now_us;
  }
  if (on_ground_since_us_ >= 0 && now_us - on_ground_since_us_ >= kTouchdownConfirmUs) {
    on_ground_since_us_ = -1;
    ++counters_.touchdowns;
    touched_down_ = true;
    char text[160];
    std::snprintf(text, sizeof text, "mission: the vehicle touched down at (%.2f, %.2f, %.2f) ENU in phase %.*s: landing there",
                  v.pos_enu_m.x, v.pos_enu_m.y, v.pos_enu_m.z, static_cast<int>(toString(phase_).size()), toString(phase_).data());
    note(now_us, log::Severity::kError, text);
    if (legMode() && leg_active_) config_.legs->onLegAborted(view(now_us));
    leg_active_ = false;
    holdAt(v.pos_enu_m);
    land_here_ = true;
    enter(MissionPhase::kReturn, now_us);
    return;
  }
  switch (phase_) {
    case MissionPhase::kIdle:
    case MissionPhase::kDone:
    case MissionPhase::kAborted:
      return;
    case MissionPhase::kWaitLink:
      if (!link_.up() || !v.position_valid) return;
      if (px4 && !v.home_valid) {
        if (wait_home_since_us_ < 0) wait_home_since_us_ = now_us;
        if (now_us - wait_home_since_us_ < kHomeWaitUs) return;
      }
      home_enu_m_ = v.pos_enu_m;
      yaw_enu_rad_ = v.yaw_valid ? v.yaw_enu_rad : 0.0;
      {
        char text[128];
        if (legMode()) {
          std::snprintf(text, sizeof text, "mission: home at (%.2f, %.2f, %.2f) ENU, inspection", home_enu_m_.x, home_enu_m_.y,
                        home_enu_m_.z);
        } else {
          std::snprintf(text, sizeof text, "mission: home at (%.2f, %.2f, %.2f) ENU, %zu waypoints", home_enu_m_.x,
                        home_enu_m_.y, home_enu_m_.z, config_.waypoint_count);
        }
        note(now_us, log::Severity::kInfo, text);
      }
      enter(px4 ? MissionPhase::kArm : MissionPhase::kGuided, now_us);
      return;
    case MissionPhase::kGuided:
      if (ticket_ == mavlink::kNoTicket) ticket_ = link_.requestMode(FlightMode::kGuided);
      if (ticket_ != mavlink::kNoTicket && commandDone(now_us, "GUIDED", failed)) enter(MissionPhase::kArm, now_us);
      return;
    case MissionPhase::kArm:
      if (ticket_ == mavlink::kNoTicket) ticket_ = link_.arm(true);
      if (ticket_ != mavlink::kNoTicket && commandDone(now_us, "arm", failed) && v.armed) {
        enter(MissionPhase::kTakeoff, now_us);
      }
      return;
    case MissionPhase::kTakeoff:
      if (ticket_ == mavlink::kNoTicket) {
        ticket_ = link_.takeoff(config_.takeoff_altitude_m);
        if (px4) {
          // PX4 will not enter OFFBOARD before setpoints flow: start them now, holding the
          // take-off point, so the stream has run long enough by the time the climb is done.
          holdAt(takeoff_point);
          link_.setStreaming(true);
        }
      }
      if (ticket_ != mavlink::kNoTicket && commandDone(now_us, "takeoff", failed)) enter(MissionPhase::kClimb, now_us);
      return;
    case MissionPhase::kClimb:
      if (v.mode == FlightMode::kTakeoff) seen_takeoff_mode_ = true;
      // On PX4 the take-off is also done when PX4 says so (back to hold at its own height, e.g.
      // its default when the AMSL target was unknown): OFFBOARD then climbs the rest.
      if (v.pos_enu_m.z >= takeoff_point.z - config_.tolerance_m ||
          (px4 && seen_takeoff_mode_ && v.mode == FlightMode::kHold)) {
        if (px4) {
          enter(MissionPhase::kOffboard, now_us);
        } else {
          holdAt(takeoff_point);
          link_.setStreaming(true);
          index_ = 0;
          enter(MissionPhase::kFly, now_us);
        }
      } else if (now_us - phase_since_us_ > kClimbTimeoutUs) {
        abort(now_us, "take-off did not reach its altitude");
      }
      return;
    case MissionPhase::kOffboard:
      if (ticket_ == mavlink::kNoTicket) {
        if (now_us < retry_at_us_) return;
        ticket_ = link_.requestMode(FlightMode::kGuided);
        if (ticket_ == mavlink::kNoTicket) {
          ++counters_.offboard_waits;  // the stream has not run for long enough yet
          return;
        }
      }
      {
        const mavlink::CommandOutcome o = link_.outcome(ticket_);
        if (o.result == CommandResult::kRejected && ++offboard_rejections_ < kOffboardAttempts) {
          ticket_ = mavlink::kNoTicket;  // ask again shortly
          retry_at_us_ = now_us + kOffboardRetryUs;
          return;
        }
      }
      if (commandDone(now_us, "OFFBOARD", failed)) {
        index_ = 0;
        enter(MissionPhase::kFly, now_us);
      }
      return;
    case MissionPhase::kFly: {
      if (legMode()) {
        flyLeg(now_us);
        return;
      }
      const Vec3 t = target(index_);
      moveCarrot(t, dt_s);
      if (distance(v.pos_enu_m, t) <= config_.tolerance_m) {
        ++counters_.waypoints_reached;
        char text[160];
        std::snprintf(text, sizeof text, "mission: waypoint %zu of %zu reached at (%.2f, %.2f, %.2f) ENU", index_ + 1,
                      config_.waypoint_count, v.pos_enu_m.x, v.pos_enu_m.y, v.pos_enu_m.z);
        note(now_us, log::Severity::kInfo, text);
        hold_until_us_ = now_us + config_.hold_us;
        holdAt(t);
        enter(MissionPhase::kHold, now_us);
      }
      return;
    }
    case MissionPhase::kHold:
      if (now_us < hold_until_us_) return;
      if (++index_ < config_.waypoint_count) {
        enter(MissionPhase::kFly, now_us);
        return;
      }
      enter(MissionPhase::kReturn, now_us);
      return;
    case MissionPhase::kSettle:
      if (config_.legs != nullptr) config_.legs->observe(view(now_us));
      if (now_us >= hold_until_us_) capture(now_us);
      return;
    case MissionPhase::kLinkLost:
      if (link_.up()) {
        note(now_us, log::Severity::kWarning, "mission: link regained; holding, then returning home");
        holdAt(v.pos_enu_m);
        link_.setStreaming(true);
        hold_until_us_ = now_us + config_.link_loss_hold_us;
        enter(MissionPhase::kLinkHold, now_us);
      } else if (now_us - phase_since_us_ > kLinkLostGiveUpUs) {
        abort(now_us, "autopilot link lost for 60 s; its failsafe is in charge");
      }
      return;
    case MissionPhase::kLinkHold:
      if (!link_.up()) {
        enter(MissionPhase::kLinkLost, now_us);
        return;
      }
      if (now_us >= hold_until_us_) {
        land_here_ = false;
        enter(MissionPhase::kReturn, now_us);
      }
      return;
    case MissionPhase::kReturn: {
      // After a leg source that brought the vehicle back to the take-off point: land there.
      const bool rtl = config_.home_return && !land_here_;
      if (ticket_ == mavlink::kNoTicket) ticket_ = rtl ? link_.returnToLaunch() : link_.land();
      if (ticket_ != mavlink::kNoTicket && commandDone(now_us, rtl ? "RTL" : "land", failed)) {
        enter(MissionPhase::kLanding, now_us);
      }
      return;
    }
    case MissionPhase::kLanding:
      if (v.mode == FlightMode::kRtl || v.mode == FlightMode::kLand) link_.setStreaming(false);
      if (!v.armed && touched_down_) {
        abort(now_us, "landed and disarmed after an unplanned touchdown");
        return;
      }
      if (!v.armed) {
        link_.setStreaming(false);
        note(now_us, log::Severity::kInfo, "mission: complete, landed and disarmed");
        enter(MissionPhase::kDone, now_us);
      }
      return;
  }
}

mission::VehicleView WaypointMission::view(exec::TimeUs now_us) const {
  const mavlink::VehicleState& v = link_.vehicle();
  mission::VehicleView out;
  out.t_s = static_cast<double>(now_us) * 1e-6;
  out.position_enu_m = Eigen::Vector3d(v.pos_enu_m.x, v.pos_enu_m.y, v.pos_enu_m.z);
  out.yaw_enu_rad = v.yaw_valid ? v.yaw_enu_rad : yaw_enu_rad_;
  out.home_enu_m = Eigen::Vector3d(home_enu_m_.x, home_enu_m_.y, home_enu_m_.z);
  out.takeoff_enu_m = out.home_enu_m + Eigen::Vector3d(0, 0, config_.takeoff_altitude_m);
  return out;
}

void WaypointMission::startLeg(exec::TimeUs now_us) {
  motion::Vec3 pts[mission::kMaxLegPoints];
  const std::int32_t n = leg_.point_count;
  for (std::int32_t i = 0; i < n; ++i) pts[i] = {leg_.points_enu_m[i].x(), leg_.points_enu_m[i].y(), leg_.points_enu_m[i].z()};
  motion::KinematicLimits limits;
  limits.max_speed_m_s = config_.max_speed_m_s;
  limits.max_accel_m_s2 = config_.max_accel_m_s2;
  const motion::TrajectoryStatus st = trajectory_.build({pts, static_cast<std::size_t>(n)}, limits);
  if (st != motion::TrajectoryStatus::kOk) {
    char text[128];
    std::snprintf(text, sizeof text, "mission: leg refused (%s, %d points); asking again", motion::toString(st), n);
    note(now_us, log::Severity::kWarning, text);
    config_.legs->onLegAborted(view(now_us));
    return;
  }
  leg_active_ = true;
  leg_start_us_ = now_us;
  yaw_enu_rad_ = leg_.stop.yaw_enu_rad;
  transit_turn_sign_ = -transit_turn_sign_;
  ++counters_.legs;
  if (config_.gimbal && leg_.stop.capture) (void)link_.pointGimbal(leg_.stop.gimbal_pitch_rad);
}

void WaypointMission::flyLeg(exec::TimeUs now_us) {
  const mavlink::VehicleState& v = link_.vehicle();
  mission::LegSource& source = *config_.legs;
  const mission::VehicleView here = view(now_us);
  source.observe(here);
  if (!leg_active_) {
    switch (source.nextLeg(here, leg_)) {
      case mission::LegRequest::kLeg: startLeg(now_us); break;
      case mission::LegRequest::kWait:
        ++counters_.plan_waits;
        link_.setSetpoint({carrot_enu_m_, {}, yaw_enu_rad_});
        return;
      case mission::LegRequest::kFinished:
        land_here_ = source.homeReached();
        note(now_us, log::Severity::kInfo,
             land_here_ ? "mission: inspection finished, back at the take-off point: landing"
                        : "mission: inspection finished: returning home");
        enter(MissionPhase::kReturn, now_us);
        return;
    }
    if (!leg_active_) return;
  } else if (source.legBlocked()) {
    // Structure mapped across the rest of the leg: stop where the vehicle is and ask again.
    ++counters_.legs_blocked;
    leg_active_ = false;
    carrot_enu_m_ = v.pos_enu_m;
    link_.setSetpoint({carrot_enu_m_, {}, yaw_enu_rad_});
    note(now_us, log::Severity::kWarning, "mission: structure mapped across the leg; stopping to replan");
    source.onLegAborted(here);
    return;
  }
  const double t_s = static_cast<double>(now_us - leg_start_us_) * 1e-6;
  const motion::TrajectorySample s = trajectory_.sample(t_s);
  carrot_enu_m_ = {s.p_m.x, s.p_m.y, s.p_m.z};
  const double yaw_sp = wrapAngle(
      yaw_enu_rad_ + transit_turn_sign_ * motion::transitYawOffsetRad(t_s, trajectory_.durationS(), config_.transit_yaw_rate_rad_s));
  link_.setSetpoint({carrot_enu_m_, {s.v_m_s.x, s.v_m_s.y, s.v_m_s.z}, yaw_sp});
  if (!s.finished) return;
  const Vec3 stop{leg_.stop.position_enu_m.x(), leg_.stop.position_enu_m.y(), leg_.stop.position_enu_m.z()};
  const double yaw_error = v.yaw_valid ? std::fabs(wrapAngle(v.yaw_enu_rad - yaw_enu_rad_)) : 0.0;
  const bool there = distance(v.pos_enu_m, stop) <= (leg_.stop.capture ? config_.capture_tolerance_m : config_.tolerance_m);
  const bool wants_heading = leg_.stop.capture || leg_.stop.turn;
  if (there && (!wants_heading || yaw_error <= config_.capture_yaw_tolerance_rad)) {
    if (leg_.stop.capture) {
      hold_until_us_ = now_us + config_.capture_settle_us;
      phase_ = MissionPhase::kSettle;  // quietly (one per picture)
      phase_since_us_ = now_us;
    } else {
      leg_active_ = false;
      ++counters_.legs_completed;
    }
    return;
  }
  if (now_us - leg_start_us_ > static_cast<exec::TimeUs>(trajectory_.durationS() * 1e6) + kLegSlackUs) {
    ++counters_.leg_timeouts;
    leg_active_ = false;
    note(now_us, log::Severity::kWarning, "mission: leg timed out short of its stop; asking for another");
    source.onLegAborted(here);
  }
}

void WaypointMission::capture(exec::TimeUs now_us) {
  const mavlink::VehicleState& v = link_.vehicle();
  (void)link_.triggerCamera();
  ++counters_.captures;
  mission::CaptureReport c;
  c.index = capture_index_++;
  c.t_s = static_cast<double>(now_us) * 1e-6;
  c.position_enu_m = Eigen::Vector3d(v.pos_enu_m.x, v.pos_enu_m.y, v.pos_enu_m.z);
  c.yaw_enu_rad = v.yaw_valid ? v.yaw_enu_rad : yaw_enu_rad_;
  c.gimbal_pitch_rad = config_.gimbal ? leg_.stop.gimbal_pitch_rad : config_.camera_pitch_rad;
  c.axis_enu = Eigen::Vector3d(std::cos(c.gimbal_pitch_rad) * std::cos(c.yaw_enu_rad),
                               std::cos(c.gimbal_pitch_rad) * std::sin(c.yaw_enu_rad), std::sin(c.gimbal_pitch_rad));
  config_.legs->onCapture(c);
  leg_active_ = false;
  ++counters_.legs_completed;
  phase_ = MissionPhase::kFly;  // quietly: one phase change per picture would flood the log
  phase_since_us_ = now_us;
}

}  // namespace gatsbi::firmware
