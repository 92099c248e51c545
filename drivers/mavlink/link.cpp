#include "drivers/mavlink/link.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

namespace gatsbi::mavlink {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

VerifierConfig verifierConfig(const LinkConfig& c) {
  VerifierConfig v;
  v.require_signed = c.signing;
  return v;
}

struct ModeRequest {
  bool ok = false;
  float param2 = 0;  // PX4 main mode / ArduPilot custom mode
  float param3 = 0;  // PX4 sub mode
};

ModeRequest modeRequest(AutopilotKind autopilot, FlightMode mode) {
  if (autopilot == AutopilotKind::kPx4) {
    switch (mode) {
      case FlightMode::kManual: return {true, mav::kPx4MainManual, 0};
      case FlightMode::kPosition: return {true, mav::kPx4MainPosctl, 0};
      case FlightMode::kGuided: return {true, mav::kPx4MainOffboard, 0};
      case FlightMode::kHold: return {true, mav::kPx4MainAuto, mav::kPx4AutoLoiter};
      case FlightMode::kTakeoff: return {true, mav::kPx4MainAuto, mav::kPx4AutoTakeoff};
      case FlightMode::kMission: return {true, mav::kPx4MainAuto, mav::kPx4AutoMission};
      case FlightMode::kLand: return {true, mav::kPx4MainAuto, mav::kPx4AutoLand};
      case FlightMode::kRtl: return {true, mav::kPx4MainAuto, mav::kPx4AutoRtl};
      default: return {};
    }
  }
  switch (mode) {
    case FlightMode::kManual: return {true, static_cast<float>(mav::kCopterStabilize), 0};
    case FlightMode::kPosition: return {true, static_cast<float>(mav::kCopterPosHold), 0};
    case FlightMode::kGuided: return {true, static_cast<float>(mav::kCopterGuided), 0};
    case FlightMode::kHold: return {true, static_cast<float>(mav::kCopterLoiter), 0};
    case FlightMode::kMission: return {true, static_cast<float>(mav::kCopterAuto), 0};
    case FlightMode::kLand: return {true, static_cast<float>(mav::kCopterLand), 0};
    case FlightMode::kRtl: return {true, static_cast<float>(mav::kCopterRtl), 0};
    default: return {};  // ArduPilot takes off from GUIDED with NAV_TAKEOFF
  }
}

}  // namespace

// ENU-from-FLU = (ENU-from-NED) · (NED-from-FRD) · (FRD-from-FLU). ENU-from-NED is a half turn
// about (1, 1, 0)/√2, quaternion (0, s, s, 0); FRD-from-FLU a half turn about x, (0, 1, 0, 0);
// s = 1/√2. Multiplied out (and negated, the same rotation): s · (w + z, x + y, x − y, w − z).
QuaternionEnu enuFromFluQuaternion(const QuaternionNed& q) {
  const double s = std::numbers::sqrt2 / 2.0;
  return {s * (q.w + q.z), s * (q.x + q.y), s * (q.x - q.y), s * (q.w - q.z)};
}

QuaternionEnu quaternionFromEuler(const EulerEnu& e) {
  const double cr = std::cos(e.roll_rad / 2), sr = std::sin(e.roll_rad / 2);
  const double cp = std::cos(e.pitch_rad / 2), sp = std::sin(e.pitch_rad / 2);
  const double cy = std::cos(e.yaw_rad / 2), sy = std::sin(e.yaw_rad / 2);
  return {cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
          cr * cp * sy - sr * sp * cy};
}

QuaternionEnu enuFromFluEulerNed(double roll_ned_rad, double pitch_ned_rad, double yaw_ned_rad) {
  // R_ned_frd = Rz(ψ)·Ry(θ)·Rx(φ) becomes R_enu_flu = Rz(π/2 − ψ)·Ry(−θ)·Rx(φ): conjugating by the
  // half turn about x flips the signs of the y and z rotations.
  return quaternionFromEuler({roll_ned_rad, -pitch_ned_rad, yawEnuFromNed(yaw_ned_rad)});
}

EulerEnu eulerFromQuaternion(const QuaternionEnu& q_in) {
  const double n = std::sqrt(q_in.w * q_in.w + q_in.x * q_in.x + q_in.y * q_in.y + q_in.z * q_in.z);
  if (!(n > 0.0) || !std::isfinite(n)) return {};
  const double w = q_in.w / n, x = q_in.x / n, y = q_in.y / n, z = q_in.z / n;
  EulerEnu e;
  e.roll_rad = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  e.pitch_rad = std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0));
  e.yaw_rad = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  return e;
}

std::string_view toString(FlightMode mode) {
  switch (mode) {
    case FlightMode::kUnknown: return "unknown";
    case FlightMode::kManual: return "manual";
    case FlightMode::kPosition: return "position";
    case FlightMode::kHold: return "hold";
    case FlightMode::kTakeoff: return "takeoff";
    case FlightMode::kGuided: return "guided";
    case FlightMode::kMission: return "mission";
    case FlightMode::kLand: return "land";
    case FlightMode::kRtl: return "rtl";
    case FlightMode::kOther: return "other";
  }
  return "?";
}

std::string_view toString(LinkState state) {
  switch (state) {
    case LinkState::kWaiting: return "waiting";
    case LinkState::kUp: return "up";
    case LinkState::kLost: return "lost";
  }
  return "?";
}

std::string_view toString(CommandResult result) {
  switch (result) {
    case CommandResult::kUnknown: return "unknown";
    case CommandResult::kPending: return "pending";
    case CommandResult::kAccepted: return "accepted";
    case CommandResult::kRejected: return "rejected";
    case CommandResult::kTimedOut: return "timed_out";
  }
  return "?";
}

std::string_view commandName(std::uint16_t command) {
  switch (command) {
    case mav::kCmdNavReturnToLaunch: return "return_to_launch";
    case mav::kCmdNavLand: return "land";
    case mav::kCmdNavTakeoff: return "takeoff";
    case mav::kCmdDoSetMode: return "set_mode";
    case mav::kCmdDoDigicamControl: return "digicam_control";
    case mav::kCmdComponentArmDisarm: return "arm_disarm";
    case mav::kCmdSetMessageInterval: return "set_message_interval";
    case mav::kCmdImageStartCapture: return "image_start_capture";
    case mav::kCmdDoGimbalManagerPitchyaw: return "gimbal_manager_pitchyaw";
    default: return "command";
  }
}

FlightMode decodeFlightMode(AutopilotKind autopilot, std::uint32_t custom_mode) {
  if (autopilot == AutopilotKind::kPx4) {
    const std::uint8_t main = static_cast<std::uint8_t>((custom_mode >> 16) & 0xFF);
    const std::uint8_t sub = static_cast<std::uint8_t>((custom_mode >> 24) & 0xFF);
    switch (main) {
      case mav::kPx4MainManual:
      case mav::kPx4MainAltctl: return FlightMode::kManual;
      case mav::kPx4MainPosctl: return FlightMode::kPosition;
      case mav::kPx4MainOffboard: return FlightMode::kGuided;
      case mav::kPx4MainAuto:
        switch (sub) {
          case mav::kPx4AutoTakeoff: return FlightMode::kTakeoff;
          case mav::kPx4AutoLoiter: return FlightMode::kHold;
          case mav::kPx4AutoMission: return FlightMode::kMission;
          case mav::kPx4AutoRtl: return FlightMode::kRtl;
          case mav::kPx4AutoLand: return FlightMode::kLand;
          default: return FlightMode::kOther;
        }
      case 0: return FlightMode::kUnknown;
      default: return FlightMode::kOther;
    }
  }
  switch (custom_mode) {
    case mav::kCopterStabilize:
    case mav::kCopterAltHold: return FlightMode::kManual;
    case mav::kCopterPosHold: return FlightMode::kPosition;
    case mav::kCopterGuided: return FlightMode::kGuided;
    case mav::kCopterLoiter:
    case mav::kCopterBrake: return FlightMode::kHold;
    case mav::kCopterAuto: return FlightMode::kMission;
    case mav::kCopterLand: return FlightMode::kLand;
    case mav::kCopterRtl: return FlightMode::kRtl;
    default: return FlightMode::kOther;
  }
}

AutopilotLink::AutopilotLink(const LinkConfig& config, exec::ByteStream& stream, LinkObserver* observer)
    : config_(config),
      stream_(stream),
      observer_(observer),
      parser_(StreamFormat::kRaw),
      encoder_(config.system_id, config.component_id),
      verifier_(config.signing_key, verifierConfig(config)) {
  if (config_.signing) encoder_.enableSigning(config_.signing_key, config_.signing_link_id);
  if (config_.message_rate_count > kMaxMessageRates) config_.message_rate_count = kMaxMessageRates;
}

void AutopilotLink::updateSigningClock() {
  if (!config_.signing) return;
  const std::uint64_t unix_us = config_.unix_time_at_clock_zero_us + static_cast<std::uint64_t>(now_us_ > 0 ? now_us_ : 0);
  const std::uint64_t ts = signingTimestampFromUnixUs(unix_us);
  encoder_.setSigningClock(ts);
  verifier_.advanceLocalTimestamp(ts);
}

void AutopilotLink::poll(exec::TimeUs now_us) {
  if (now_us > now_us_) now_us_ = now_us;
  ++counters_.polls;
  updateSigningClock();
  flushTx();
  receive();
  runTimers();
  pumpCommands();
  flushTx();
}

// ---- receive ----

void AutopilotLink::receive() {
  for (std::size_t i = 0; i < kLinkMaxReadChunksPerPoll; ++i) {
    const exec::IoResult r = stream_.read(rx_);
    if (r.status == exec::IoStatus::kOk) {
      transport_open_ = true;
      counters_.bytes_read += r.bytes;
      parser_.feed(std::span<const std::uint8_t>(rx_.data(), r.bytes), *this);
      if (r.bytes < rx_.size()) return;
      continue;
    }
    if (r.status == exec::IoStatus::kClosed) {
      transportClosed();
    } else if (r.status == exec::IoStatus::kError) {
      ++counters_.read_errors;
    }
    return;
  }
}

void AutopilotLink::transportClosed() {
  if (transport_open_) {
    ++counters_.transport_closed;
    parser_.reset();  // a partial frame from before the hang-up is not the start of the next one
  }
  // Stale frames would reach a reconnected autopilot late; what is queued while closed is lost.
  counters_.tx_discarded_bytes += tx_len_;
  tx_len_ = 0;
  transport_open_ = false;
}

void AutopilotLink::onFrame(const Frame& frame) {
  ++counters_.frames_received;
  if (config_.signing) {
    const SignatureCheck c = verifier_.check(frame);
    if (!accepted(c)) {
      ++counters_.signature_rejected;
      if (c == SignatureCheck::kRejectedUnsigned) {
        ++counters_.unsigned_rejected;
        if (frame.msgid == CommandLong::kMsgId) ++counters_.unsigned_command_long_rejected;
      }
      return;
    }
  }
  ++counters_.frames_accepted;
  switch (frame.msgid) {
    case Heartbeat::kMsgId: handleHeartbeat(frame); break;
    case CommandAck::kMsgId: handleAck(frame); break;
    case CommandLong::kMsgId: handleCommandLong(frame); break;
    case LocalPositionNed::kMsgId: handleLocalPosition(frame); break;
    case Odometry::kMsgId: handleOdometry(frame); break;
    case Attitude::kMsgId: handleAttitude(frame); break;
    case ExtendedSysState::kMsgId: handleExtendedSysState(frame); break;
    case HomePosition::kMsgId: handleHomePosition(frame); break;
    case StatusText::kMsgId: handleStatusText(frame); break;
    default: break;
  }
}

void AutopilotLink::handleHeartbeat(const Frame& frame) {
  Heartbeat hb;
  decode(frame, hb);
  if (frame.sysid != config_.system_id || hb.autopilot == mav::kAutopilotInvalid || hb.type == mav::kTypeGcs ||
      hb.type == mav::kTypeOnboardController) {
    ++counters_.foreign_heartbeats;
    return;
  }
  ++counters_.heartbeats_received;
  autopilot_compid_ = frame.compid;
  const exec::TimeUs silent_us = state_ == LinkState::kWaiting ? 0 : now_us_ - last_heartbeat_us_;
  last_heartbeat_us_ = now_us_;
  vehicle_.system_status = hb.system_status;
  if (state_ != LinkState::kUp) {
    LinkEvent e;
    e.type = state_ == LinkState::kWaiting ? LinkEventType::kLinkUp : LinkEventType::kLinkRegained;
    e.time_us = now_us_;
    e.silent_us = silent_us;
    if (state_ == LinkState::kWaiting) {
      ++counters_.link_ups;
    } else {
      ++counters_.link_regains;
    }
    state_ = LinkState::kUp;
    linkCameUp();
    notify(e);
  }
  const bool armed = (hb.base_mode & mav::kModeFlagSafetyArmed) != 0;
  vehicle_.base_mode = hb.base_mode;
  if (armed != vehicle_.armed) {
    vehicle_.armed = armed;
    LinkEvent e;
    e.type = LinkEventType::kArmedChanged;
    e.time_us = now_us_;
    e.armed = armed;
    notify(e);
  }
  setMode(hb.custom_mode);
}

void AutopilotLink::setMode(std::uint32_t custom_mode) {
  const FlightMode mode = decodeFlightMode(config_.autopilot, custom_mode);
  if (custom_mode == vehicle_.custom_mode && mode == vehicle_.mode) return;
  const FlightMode previous = vehicle_.mode;
  vehicle_.custom_mode = custom_mode;
  vehicle_.mode = mode;
  ++counters_.mode_changes;
  LinkEvent e;
  e.type = LinkEventType::kModeChanged;
  e.time_us = now_us_;
  e.mode = mode;
  e.previous_mode = previous;
  e.custom_mode = custom_mode;
  e.armed = vehicle_.armed;
  notify(e);
}

void AutopilotLink::linkCameUp() {
  // Ask for the telemetry rates every time: an autopilot that rebooted has forgotten them.
  for (std::size_t i = 0; i < config_.message_rate_count; ++i) {
    const MessageRate& r = config_.message_rates[i];
    if (r.rate_hz == 0) continue;
    std::array<float, 7> p{};
    p[0] = static_cast<float>(r.msgid);
    p[1] = static_cast<float>(1'000'000.0 / r.rate_hz);
    sendCommand(mav::kCmdSetMessageInterval, p);
  }
}

void AutopilotLink::handleAck(const Frame& frame) {
  CommandAck ack;
  decode(frame, ack);
  const bool for_us = (ack.target_system == 0 || ack.target_system == config_.system_id) &&
                      (ack.target_component == 0 || ack.target_component == config_.component_id);
  if (!inflight_ || !for_us || ack.command != inflight_cmd_.msg.command) {
    ++counters_.acks_unmatched;
    return;
  }
  if (ack.result == mav::kResultInProgress) {
    ++counters_.commands_in_progress;
    inflight_cmd_.deadline_us = now_us_ + config_.command_in_progress_timeout_us;
    return;
  }
  finishInflight(ack.result == mav::kResultAccepted ? CommandResult::kAccepted : CommandResult::kRejected, ack.result);
}

void AutopilotLink::handleCommandLong(const Frame& frame) {
  CommandLong cmd;
  decode(frame, cmd);
  if (cmd.target_system != config_.system_id ||
      (cmd.target_component != 0 && cmd.target_component != config_.component_id)) {
    return;
  }
  ++counters_.commands_received;
  // Nothing on board commands the executive over MAVLink (yet): say so rather than stay silent.
  CommandAck ack;
  ack.command = cmd.command;
  ack.result = mav::kResultUnsupported;
  ack.target_system = frame.sysid;
  ack.target_component = frame.compid;
  send(ack);
}

void AutopilotLink::handleLocalPosition(const Frame& frame) {
  if (frame.sysid != config_.system_id) return;
  LocalPositionNed m;
  decode(frame, m);
  ++counters_.local_position_received;
  vehicle_.pos_enu_m = enuFromNed({m.x_m, m.y_m, m.z_m});
  vehicle_.vel_enu_m_s = enuFromNed({m.vx_m_s, m.vy_m_s, m.vz_m_s});
  vehicle_.position_valid = true;
  vehicle_.position_time_us = now_us_;
}

void AutopilotLink::handleOdometry(const Frame& frame) {
  if (frame.sysid != config_.system_id) return;
  Odometry m;
  decode(frame, m);
  if (m.frame_id != mav::kFrameLocalNed && m.frame_id != mav::kFrameLocalFrd) {
    ++counters_.odometry_unknown_frame;
    return;
  }
  ++counters_.odometry_received;
  const QuaternionNed q{m.q[0], m.q[1], m.q[2], m.q[3]};
  const double norm = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  const bool q_ok = std::isfinite(norm) && norm > 0.5 && norm < 1.5;
  if (std::isfinite(m.x_m) && std::isfinite(m.y_m) && std::isfinite(m.z_m)) {
    vehicle_.pos_enu_m = enuFromNed({m.x_m, m.y_m, m.z_m});
    vehicle_.position_valid = true;
    vehicle_.position_time_us = now_us_;
  }
  const Vec3 v{m.vx_m_s, m.vy_m_s, m.vz_m_s};
  if (std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)) {
    if (m.child_frame_id == mav::kFrameLocalNed || m.child_frame_id == mav::kFrameLocalFrd) {
      vehicle_.vel_enu_m_s = enuFromNed(v);
    } else if (m.child_frame_id == mav::kFrameBodyFrd && q_ok) {
      vehicle_.vel_enu_m_s = enuFromNed(rotateFrdToNed(q, v));
    }
  }
  if (q_ok) {
    vehicle_.yaw_enu_rad = yawEnuFromNed(yawNedFromQuaternion(q));
    vehicle_.yaw_valid = true;
    const QuaternionNed unit{q.w / norm, q.x / norm, q.y / norm, q.z / norm};
    setAttitude(enuFromFluQuaternion(unit));
  }
}

void AutopilotLink::setAttitude(const QuaternionEnu& enu_from_flu) {
  const EulerEnu e = eulerFromQuaternion(enu_from_flu);
  vehicle_.enu_from_flu = enu_from_flu;
  vehicle_.roll_enu_rad = e.roll_rad;
  vehicle_.pitch_enu_rad = e.pitch_rad;
  vehicle_.attitude_valid = true;
  vehicle_.attitude_time_us = now_us_;
}

void AutopilotLink::handleAttitude(const Frame& frame) {
  if (frame.sysid != config_.system_id) return;
  Attitude m;
  decode(frame, m);
  ++counters_.attitude_received;
  if (!std::isfinite(m.yaw_rad)) return;
  vehicle_.yaw_enu_rad = yawEnuFromNed(m.yaw_rad);
  vehicle_.yaw_valid = true;
  if (std::isfinite(m.roll_rad) && std::isfinite(m.pitch_rad)) {
    setAttitude(enuFromFluEulerNed(m.roll_rad, m.pitch_rad, m.yaw_rad));
  }
}

void AutopilotLink::handleExtendedSysState(const Frame& frame) {
  if (frame.sysid != config_.system_id) return;
  ExtendedSysState m;
  decode(frame, m);
  ++counters_.extended_sys_state_received;
  if (m.landed_state == vehicle_.landed_state) return;
  vehicle_.landed_state = m.landed_state;
  LinkEvent e;
  e.type = LinkEventType::kLandedStateChanged;
  e.time_us = now_us_;
  e.landed_state = m.landed_state;
  e.armed = vehicle_.armed;
  notify(e);
}

void AutopilotLink::handleHomePosition(const Frame& frame) {
  if (frame.sysid != config_.system_id) return;
  HomePosition m;
  decode(frame, m);
  ++counters_.home_position_received;
  vehicle_.home_valid = true;
  vehicle_.home_alt_msl_m = m.altitude_msl_mm / 1000.0;
  vehicle_.home_enu_m = enuFromNed({m.x_m, m.y_m, m.z_m});
}

void AutopilotLink::handleStatusText(const Frame& frame) {
  if (frame.sysid != config_.system_id) return;
  StatusText m;
  decode(frame, m);
  ++counters_.status_texts;
  LinkEvent e;
  e.type = LinkEventType::kStatusText;
  e.time_us = now_us_;
  e.severity = m.severity;
  e.text = m.textView();
  notify(e);
}

// ---- timers ----

void AutopilotLink::runTimers() {
  if (!heartbeat_scheduled_ || now_us_ >= next_heartbeat_us_) {
    Heartbeat hb;
    hb.type = mav::kTypeOnboardController;
    hb.autopilot = mav::kAutopilotInvalid;
    hb.base_mode = 0;
    hb.custom_mode = 0;
    hb.system_status = mav::kStateActive;
    hb.mavlink_version = 3;
    if (send(hb)) ++counters_.heartbeats_sent;
    // Keep the 1 Hz grid; after a stall, start a new grid rather than send a burst.
    next_heartbeat_us_ = heartbeat_scheduled_ ? next_heartbeat_us_ + config_.heartbeat_period_us
                                              : now_us_ + config_.heartbeat_period_us;
    if (next_heartbeat_us_ <= now_us_) next_heartbeat_us_ = now_us_ + config_.heartbeat_period_us;
    heartbeat_scheduled_ = true;
  }
  if (state_ == LinkState::kUp && now_us_ - last_heartbeat_us_ > config_.heartbeat_timeout_us) {
    state_ = LinkState::kLost;
    ++counters_.link_losses;
    LinkEvent e;
    e.type = LinkEventType::kLinkLost;
    e.time_us = now_us_;
    e.silent_us = now_us_ - last_heartbeat_us_;
    notify(e);
  }
  if (inflight_ && now_us_ >= inflight_cmd_.deadline_us) {
    if (inflight_cmd_.attempts <= config_.command_retries) {
      ++counters_.command_retries;
      transmitInflight();
    } else {
      finishInflight(CommandResult::kTimedOut, 0);
    }
  }
}

// ---- commands ----

CommandTicket AutopilotLink::enqueue(const CommandLong& msg) {
  if (queue_count_ == queue_.size()) {
    ++counters_.command_queue_full;
    last_refusal_ = CommandRefusal::kQueueFull;
    return kNoTicket;
  }
  PendingCommand& p = queue_[(queue_head_ + queue_count_) % queue_.size()];
  p = PendingCommand{};
  p.ticket = next_ticket_++;
  if (next_ticket_ == kNoTicket) next_ticket_ = 1;
  p.msg = msg;
  ++queue_count_;
  ++counters_.commands_queued;
  CommandOutcome& h = history_[p.ticket % history_.size()];
  h = CommandOutcome{};
  h.ticket = p.ticket;
  h.command = msg.command;
  h.result = CommandResult::kPending;
  last_refusal_ = CommandRefusal::kNone;
  return p.ticket;
}

CommandTicket AutopilotLink::sendCommand(std::uint16_t command, const std::array<float, 7>& params,
                                         std::uint8_t target_component) {
  CommandLong msg;
  msg.target_system = config_.system_id;
  msg.target_component = target_component;  // 0 until sent: resolved to the autopilot's then
  msg.command = command;
  msg.params = params;
  return enqueue(msg);
}

void AutopilotLink::pumpCommands() {
  if (inflight_ || queue_count_ == 0) return;
  inflight_cmd_ = queue_[queue_head_];
  queue_head_ = (queue_head_ + 1) % queue_.size();
  --queue_count_;
  if (inflight_cmd_.msg.target_component == 0) inflight_cmd_.msg.target_component = autopilotComponent();
  inflight_ = true;
  transmitInflight();
}

void AutopilotLink::transmitInflight() {
  // The confirmation field counts the transmissions of this command: 0 first, 1 for the first retry…
  inflight_cmd_.msg.confirmation = inflight_cmd_.attempts;
  ++inflight_cmd_.attempts;
  inflight_cmd_.deadline_us = now_us_ + config_.command_timeout_us;
  if (send(inflight_cmd_.msg)) ++counters_.commands_sent;
}

void AutopilotLink::finishInflight(CommandResult result, std::uint8_t mav_result) {
  inflight_ = false;
  if (result == CommandResult::kAccepted) ++counters_.commands_accepted;
  if (result == CommandResult::kRejected) ++counters_.commands_rejected;
  if (result == CommandResult::kTimedOut) ++counters_.commands_timed_out;
  CommandOutcome& h = history_[inflight_cmd_.ticket % history_.size()];
  h.ticket = inflight_cmd_.ticket;
  h.command = inflight_cmd_.msg.command;
  h.result = result;
  h.mav_result = mav_result;
  h.attempts = inflight_cmd_.attempts;
  h.finished_us = now_us_;
  LinkEvent e;
  e.type = LinkEventType::kCommandFinished;
  e.time_us = now_us_;
  e.command = h;
  notify(e);
  pumpCommands();
}

CommandOutcome AutopilotLink::outcome(CommandTicket ticket) const {
  const CommandOutcome& h = history_[ticket % history_.size()];
  if (ticket == kNoTicket || h.ticket != ticket) return CommandOutcome{ticket, 0, CommandResult::kUnknown, 0, 0, 0};
  return h;
}

CommandTicket AutopilotLink::arm(bool arm) {
  std::array<float, 7> p{};
  p[0] = arm ? 1.0f : 0.0f;
  return sendCommand(mav::kCmdComponentArmDisarm, p);
}

CommandTicket AutopilotLink::takeoff(double alt_rel_m) {
  const bool px4 = config_.autopilot == AutopilotKind::kPx4;
  std::array<float, 7> p{};
  p[3] = kNan;  // yaw: keep the current heading
  p[4] = px4 ? kNan : 0.0f;  // latitude, longitude: here
  p[5] = px4 ? kNan : 0.0f;
  // PX4 wants AMSL; ArduPilot wants the height above home.
  if (px4) {
    p[6] = vehicle_.home_valid ? static_cast<float>(vehicle_.home_alt_msl_m + alt_rel_m) : kNan;
  } else {
    p[6] = static_cast<float>(alt_rel_m);
  }
  return sendCommand(mav::kCmdNavTakeoff, p);
}

CommandTicket AutopilotLink::requestMode(FlightMode mode) {
  const ModeRequest m = modeRequest(config_.autopilot, mode);
  if (!m.ok) {
    ++counters_.mode_unsupported;
    last_refusal_ = CommandRefusal::kUnsupportedMode;
    return kNoTicket;
  }
  if (mode == FlightMode::kGuided && config_.autopilot == AutopilotKind::kPx4 &&
      streamingForUs(now_us_) < config_.offboard_min_streaming_us) {
    ++counters_.offboard_refused_not_streaming;
    last_refusal_ = CommandRefusal::kNotStreaming;
    return kNoTicket;
  }
  std::array<float, 7> p{};
  p[0] = mav::kModeFlagCustomModeEnabled;
  p[1] = m.param2;
  p[2] = m.param3;
  return sendCommand(mav::kCmdDoSetMode, p);
}

CommandTicket AutopilotLink::land() {
  const bool px4 = config_.autopilot == AutopilotKind::kPx4;
  std::array<float, 7> p{};
  p[3] = kNan;
  p[4] = px4 ? kNan : 0.0f;
  p[5] = px4 ? kNan : 0.0f;
  p[6] = px4 ? kNan : 0.0f;
  return sendCommand(mav::kCmdNavLand, p);
}

CommandTicket AutopilotLink::returnToLaunch() { return sendCommand(mav::kCmdNavReturnToLaunch, {}); }

CommandTicket AutopilotLink::triggerCamera() {
  ++camera_sequence_;
  std::array<float, 7> p{};
  CommandTicket t;
  if (config_.camera_trigger == CameraTriggerCommand::kImageStartCapture) {
    p[0] = 0;  // every camera
    p[1] = 0;  // no interval: one shot
    p[2] = 1;  // one image
    p[3] = static_cast<float>(camera_sequence_);
    t = sendCommand(mav::kCmdImageStartCapture, p);
  } else {
    p[4] = 1;  // shoot
    p[5] = static_cast<float>(camera_sequence_);  // command identity: lets the camera drop repeats
    t = sendCommand(mav::kCmdDoDigicamControl, p);
  }
  if (t != kNoTicket) ++counters_.camera_triggers;
  return t;
}

CommandTicket AutopilotLink::pointGimbal(double pitch_rad, double yaw_body_rad) {
  if (!std::isfinite(pitch_rad) || !std::isfinite(yaw_body_rad)) {
    ++counters_.gimbal_invalid_argument;
    last_refusal_ = CommandRefusal::kInvalidArgument;
    return kNoTicket;
  }
  std::array<float, 7> p{};
  p[0] = static_cast<float>(pitch_rad * kDegPerRad);               // deg, positive up
  p[1] = static_cast<float>(0.0 - wrapPi(yaw_body_rad) * kDegPerRad);  // deg, positive right (0, not −0)
  p[2] = kNan;  // pitch rate: unset
  p[3] = kNan;  // yaw rate: unset
  p[4] = static_cast<float>(mav::kGimbalManagerFlagsFollow);
  p[5] = 0;  // reserved
  p[6] = 0;  // gimbal device id: all gimbal devices of the manager
  const CommandTicket t = sendCommand(mav::kCmdDoGimbalManagerPitchyaw, p);
  if (t != kNoTicket) ++counters_.gimbal_commands;
  return t;
}

// ---- setpoints ----

void AutopilotLink::setStreaming(bool on) {
  if (!on) stream_running_ = false;
  streaming_ = on;
}

exec::TimeUs AutopilotLink::streamingForUs(exec::TimeUs now_us) const {
  if (!streaming_ || !stream_running_) return 0;
  if (now_us - last_setpoint_us_ > config_.setpoint_max_gap_us) return 0;
  return now_us - stream_since_us_;
}

bool AutopilotLink::streamSetpoint(exec::TimeUs now_us) {
  if (now_us > now_us_) now_us_ = now_us;
  if (!streaming_) return false;
  if (!stream_running_ || now_us_ - last_setpoint_us_ > config_.setpoint_max_gap_us) {
    stream_running_ = true;
    stream_since_us_ = now_us_;
    ++counters_.setpoint_stream_restarts;
  }
  last_setpoint_us_ = now_us_;
  SetPositionTargetLocalNed m;
  m.time_boot_ms = static_cast<std::uint32_t>(now_us_ / 1000);
  m.target_system = config_.system_id;
  m.target_component = autopilotComponent();
  m.coordinate_frame = mav::kFrameLocalNed;
  const Vec3 p = nedFromEnu(setpoint_.pos_enu_m);
  m.x_m = static_cast<float>(p.x);
  m.y_m = static_cast<float>(p.y);
  m.z_m = static_cast<float>(p.z);
  if (config_.setpoint_velocity_feed_forward) {
    const Vec3 v = nedFromEnu(setpoint_.vel_enu_m_s);
    m.vx_m_s = static_cast<float>(v.x);
    m.vy_m_s = static_cast<float>(v.y);
    m.vz_m_s = static_cast<float>(v.z);
    m.type_mask = mav::kTypeMaskPositionVelocityYaw;
  } else {
    m.type_mask = mav::kTypeMaskPositionYaw;
  }
  m.yaw_rad = static_cast<float>(yawNedFromEnu(setpoint_.yaw_enu_rad));
  updateSigningClock();
  const bool ok = send(m);
  if (ok) ++counters_.setpoints_sent;
  flushTx();
  return ok;
}

// ---- transmit ----

bool AutopilotLink::sendStatusText(std::uint8_t severity, std::string_view text) {
  StatusText m;
  m.severity = severity > 7 ? 7 : severity;
  (void)m.setText(text);
  return send(m);
}

template <Message M>
bool AutopilotLink::send(const M& msg) {
  if (kLinkTxBufferBytes - tx_len_ < kMaxFrameLen) {
    flushTx();
    if (kLinkTxBufferBytes - tx_len_ < kMaxFrameLen) {
      ++counters_.tx_dropped_frames;
      return false;
    }
  }
  const std::size_t n = encoder_.encode(msg, std::span<std::uint8_t>(tx_.data() + tx_len_, kLinkTxBufferBytes - tx_len_));
  if (n == 0) {
    ++counters_.encode_errors;
    return false;
  }
  tx_len_ += n;
  ++counters_.frames_sent;
  flushTx();
  return true;
}

void AutopilotLink::flushTx() {
  while (tx_len_ > 0) {
    const exec::IoResult r = stream_.write(std::span<const std::uint8_t>(tx_.data(), tx_len_));
    if (r.status == exec::IoStatus::kOk && r.bytes > 0) {
      transport_open_ = true;
      counters_.bytes_written += r.bytes;
      std::memmove(tx_.data(), tx_.data() + r.bytes, tx_len_ - r.bytes);
      tx_len_ -= r.bytes;
      continue;
    }
    if (r.status == exec::IoStatus::kClosed) {
      transportClosed();
    } else if (r.status == exec::IoStatus::kError) {
      ++counters_.write_errors;
    }
    return;
  }
}

void AutopilotLink::notify(const LinkEvent& event) {
  if (observer_ != nullptr) observer_->onLinkEvent(event);
}

}  // namespace gatsbi::mavlink
