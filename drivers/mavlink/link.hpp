#pragma once
// The autopilot link: the state machine between GATSBI and its flight controller (PX4 or
// ArduPilot) over one MAVLink 2 byte stream. Platform-free: it is handed an exec::ByteStream and
// the time (poll(now_us)); it never reads a clock and never allocates after construction.
//
// What it does, each poll():
//  - reads what the stream holds (bounded), parses, verifies signatures when signing is on and
//    dispatches: autopilot HEARTBEAT (link health, armed flag, flight mode), LOCAL_POSITION_NED and
//    ODOMETRY (pose, attitude and velocity, converted to ENU here: see frames.hpp and
//    enuFromFluQuaternion() below), ATTITUDE (full attitude, converted to ENU),
//    EXTENDED_SYS_STATE (landed state), HOME_POSITION, COMMAND_ACK, STATUSTEXT, and COMMAND_LONG
//    addressed to us (answered MAV_RESULT_UNSUPPORTED; unsigned ones are rejected and counted when
//    signing is required);
//  - sends our HEARTBEAT once per heartbeat period (MAV_TYPE_ONBOARD_CONTROLLER,
//    MAV_AUTOPILOT_INVALID, from system_id / component_id);
//  - declares the link lost when no autopilot HEARTBEAT came for heartbeat_timeout_us, and up
//    again (regained) at the next one; each time it comes up it asks for the telemetry rates
//    (MAV_CMD_SET_MESSAGE_INTERVAL), since an autopilot that rebooted has forgotten them;
//  - runs the command queue: one COMMAND_LONG in flight at a time; without a COMMAND_ACK inside
//    command_timeout_us it is sent again with the confirmation field incremented, at most
//    command_retries times; the outcome (accepted, rejected with the MAV_RESULT, timed out) is
//    reported to the observer and kept for the ticket.
// Setpoints: setSetpoint() stores an ENU target, streamSetpoint() (the setpoint_stream task, at
// mavlink.setpoint_rate_hz) sends it as SET_POSITION_TARGET_LOCAL_NED while streaming is on. PX4
// leaves OFFBOARD unless setpoints keep coming above 2 Hz, and refuses to enter it before they
// flow, so requestMode(kGuided) on PX4 is refused (and counted) until the stream has run without a
// gap for offboard_min_streaming_us.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/exec/clock.hpp"
#include "core/exec/io.hpp"
#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/frames.hpp"
#include "drivers/mavlink/messages.hpp"
#include "drivers/mavlink/parser.hpp"
#include "drivers/mavlink/signing.hpp"

namespace gatsbi::mavlink {

// MAVLink enumeration values this layer uses (common.xml, minimal.xml).
namespace mav {
inline constexpr std::uint8_t kTypeGcs = 6;
inline constexpr std::uint8_t kTypeOnboardController = 18;
inline constexpr std::uint8_t kAutopilotInvalid = 8;
inline constexpr std::uint8_t kCompIdAutopilot1 = 1;
inline constexpr std::uint8_t kStateActive = 4;
inline constexpr std::uint8_t kModeFlagCustomModeEnabled = 1;
inline constexpr std::uint8_t kModeFlagSafetyArmed = 128;
inline constexpr std::uint8_t kFrameLocalNed = 1;
inline constexpr std::uint8_t kFrameBodyFrd = 12;
inline constexpr std::uint8_t kFrameLocalFrd = 20;
inline constexpr std::uint8_t kLandedStateUndefined = 0;
inline constexpr std::uint8_t kLandedStateOnGround = 1;
inline constexpr std::uint8_t kLandedStateInAir = 2;
inline constexpr std::uint16_t kCmdNavReturnToLaunch = 20;
inline constexpr std::uint16_t kCmdNavLand = 21;
inline constexpr std::uint16_t kCmdNavTakeoff = 22;
inline constexpr std::uint16_t kCmdDoSetMode = 176;
inline constexpr std::uint16_t kCmdDoDigicamControl = 203;
inline constexpr std::uint16_t kCmdComponentArmDisarm = 400;
inline constexpr std::uint16_t kCmdSetMessageInterval = 511;
inline constexpr std::uint16_t kCmdDoGimbalManagerPitchyaw = 1000;
inline constexpr std::uint16_t kCmdImageStartCapture = 2000;
// GIMBAL_MANAGER_FLAGS: none set = pitch and yaw relative to the vehicle (follow), not locked to
// the horizon / north.
inline constexpr std::uint32_t kGimbalManagerFlagsFollow = 0;
inline constexpr std::uint8_t kResultAccepted = 0;
inline constexpr std::uint8_t kResultTemporarilyRejected = 1;
inline constexpr std::uint8_t kResultDenied = 2;
inline constexpr std::uint8_t kResultUnsupported = 3;
inline constexpr std::uint8_t kResultFailed = 4;
inline constexpr std::uint8_t kResultInProgress = 5;
// POSITION_TARGET_TYPEMASK: set bits are ignored. Position and yaw only (velocity, acceleration
// and yaw rate ignored), or position, velocity feed-forward and yaw.
inline constexpr std::uint16_t kTypeMaskPositionYaw = 0x09F8;
inline constexpr std::uint16_t kTypeMaskPositionVelocityYaw = 0x09C0;
// PX4 custom modes: main mode in bits 16..23, sub mode in bits 24..31.
inline constexpr std::uint8_t kPx4MainManual = 1;
inline constexpr std::uint8_t kPx4MainAltctl = 2;
inline constexpr std::uint8_t kPx4MainPosctl = 3;
inline constexpr std::uint8_t kPx4MainAuto = 4;
inline constexpr std::uint8_t kPx4MainOffboard = 6;
inline constexpr std::uint8_t kPx4AutoTakeoff = 2;
inline constexpr std::uint8_t kPx4AutoLoiter = 3;
inline constexpr std::uint8_t kPx4AutoMission = 4;
inline constexpr std::uint8_t kPx4AutoRtl = 5;
inline constexpr std::uint8_t kPx4AutoLand = 6;
// ArduCopter custom modes.
inline constexpr std::uint32_t kCopterStabilize = 0;
inline constexpr std::uint32_t kCopterAltHold = 2;
inline constexpr std::uint32_t kCopterAuto = 3;
inline constexpr std::uint32_t kCopterGuided = 4;
inline constexpr std::uint32_t kCopterLoiter = 5;
inline constexpr std::uint32_t kCopterRtl = 6;
inline constexpr std::uint32_t kCopterLand = 9;
inline constexpr std::uint32_t kCopterPosHold = 16;
inline constexpr std::uint32_t kCopterBrake = 17;
}  // namespace mav

// Capacities.
inline constexpr std::size_t kMaxMessageRates = 8;
inline constexpr std::size_t kCommandQueueCapacity = 16;
inline constexpr std::size_t kCommandHistory = 32;       // outcomes kept for ticket look-ups
inline constexpr std::size_t kLinkTxBufferBytes = 4096;  // frames the stream has not taken yet
inline constexpr std::size_t kLinkReadChunkBytes = 512;
inline constexpr std::size_t kLinkMaxReadChunksPerPoll = 16;  // 8 KiB per poll: far above 921600 Bd

enum class AutopilotKind : std::uint8_t { kPx4, kArdupilot };
enum class CameraTriggerCommand : std::uint8_t { kImageStartCapture, kDigicamControl };

// Flight modes as GATSBI thinks of them; mapped to and from each autopilot's custom modes.
// kGuided is PX4 OFFBOARD or ArduPilot GUIDED: the mode in which our setpoints fly the vehicle.
enum class FlightMode : std::uint8_t { kUnknown, kManual, kPosition, kHold, kTakeoff, kGuided, kMission, kLand, kRtl, kOther };
std::string_view toString(FlightMode mode);
FlightMode decodeFlightMode(AutopilotKind autopilot, std::uint32_t custom_mode);

enum class LinkState : std::uint8_t { kWaiting, kUp, kLost };  // kWaiting: never heard the autopilot
std::string_view toString(LinkState state);

struct MessageRate {
  std::uint32_t msgid = 0;
  std::uint32_t rate_hz = 0;
};

struct LinkConfig {
  AutopilotKind autopilot = AutopilotKind::kPx4;
  std::uint8_t system_id = 1;      // the vehicle's: we are a component on board it
  std::uint8_t component_id = 191;  // MAV_COMP_ID_ONBOARD_COMPUTER
  exec::TimeUs heartbeat_period_us = 1'000'000;
  exec::TimeUs heartbeat_timeout_us = 1'500'000;
  exec::TimeUs command_timeout_us = 500'000;
  std::uint8_t command_retries = 3;  // resends after the first attempt
  exec::TimeUs command_in_progress_timeout_us = 10'000'000;  // after MAV_RESULT_IN_PROGRESS
  exec::TimeUs offboard_min_streaming_us = 1'000'000;
  // A stream with a gap longer than this has stopped (PX4 wants more than 2 Hz): it counts again
  // from its next setpoint.
  exec::TimeUs setpoint_max_gap_us = 500'000;
  bool setpoint_velocity_feed_forward = false;
  CameraTriggerCommand camera_trigger = CameraTriggerCommand::kImageStartCapture;
  std::array<MessageRate, kMaxMessageRates> message_rates{{{32, 30},    // LOCAL_POSITION_NED
                                                            {331, 30},   // ODOMETRY
                                                            {30, 100},   // ATTITUDE (PX4's onboard-mode rate: places the LiDAR scans)
                                                            {245, 2},    // EXTENDED_SYS_STATE
                                                            {1, 2},      // SYS_STATUS
                                                            {242, 1}}};  // HOME_POSITION
  std::size_t message_rate_count = 6;
  bool signing = false;
  SigningKey signing_key{};
  std::uint8_t signing_link_id = 0;
  // Unix time (µs) at the clock's zero, for signing timestamps (time is injected).
  std::uint64_t unix_time_at_clock_zero_us = 0;
};

// A unit quaternion (w, x, y, z) rotating body FLU (x forward, y left, z up) into local ENU: the
// ENU twin of QuaternionNed (body FRD into local NED).
struct QuaternionEnu {
  double w = 1.0;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

// Z-Y-X (yaw, pitch, roll) angles of an ENU-from-FLU rotation: R = Rz(yaw) · Ry(pitch) · Rx(roll).
// yaw counter-clockwise from east; pitch about the body's left axis, positive nose DOWN; roll about
// the forward axis, positive right side down. (Compared with MAVLink's NED/FRD angles: roll is the
// same, pitch has the opposite sign, yaw_enu = π/2 − yaw_ned.)
struct EulerEnu {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

// NED-from-FRD (ODOMETRY.q, ATTITUDE_QUATERNION) → ENU-from-FLU. q need not be normalised (the
// result has q's norm); q and −q give the same rotation.
QuaternionEnu enuFromFluQuaternion(const QuaternionNed& ned_from_frd);
// ATTITUDE's NED/FRD Euler angles (MAVLink: roll right-down, pitch nose-up, yaw clockwise from
// north) → ENU-from-FLU.
QuaternionEnu enuFromFluEulerNed(double roll_ned_rad, double pitch_ned_rad, double yaw_ned_rad);
EulerEnu eulerFromQuaternion(const QuaternionEnu& q);
QuaternionEnu quaternionFromEuler(const EulerEnu& e);

// What the vehicle is doing, in ENU (converted from NED here).
struct VehicleState {
  bool position_valid = false;
  exec::TimeUs position_time_us = 0;  // our clock, when the last pose arrived
  Vec3 pos_enu_m{};
  Vec3 vel_enu_m_s{};
  bool yaw_valid = false;
  double yaw_enu_rad = 0.0;
  // Full attitude, from ATTITUDE or ODOMETRY (whichever came last), body FLU → ENU.
  // roll_enu_rad / pitch_enu_rad / yaw_enu_rad are its EulerEnu angles (see above).
  bool attitude_valid = false;
  exec::TimeUs attitude_time_us = 0;  // our clock, when the last attitude arrived
  QuaternionEnu enu_from_flu{};
  double roll_enu_rad = 0.0;
  double pitch_enu_rad = 0.0;
  bool armed = false;
  FlightMode mode = FlightMode::kUnknown;
  std::uint32_t custom_mode = 0;
  std::uint8_t base_mode = 0;
  std::uint8_t system_status = 0;
  std::uint8_t landed_state = mav::kLandedStateUndefined;
  bool home_valid = false;
  double home_alt_msl_m = 0.0;
  Vec3 home_enu_m{};
};

using CommandTicket = std::uint32_t;  // 0: not queued
inline constexpr CommandTicket kNoTicket = 0;

enum class CommandResult : std::uint8_t { kUnknown, kPending, kAccepted, kRejected, kTimedOut };
std::string_view toString(CommandResult result);
// "arm_disarm", "takeoff", … for the commands this layer sends; "command" otherwise.
std::string_view commandName(std::uint16_t command);

struct CommandOutcome {
  CommandTicket ticket = kNoTicket;
  std::uint16_t command = 0;
  CommandResult result = CommandResult::kUnknown;
  std::uint8_t mav_result = 0;  // the ACK's MAV_RESULT when one came
  std::uint8_t attempts = 0;
  exec::TimeUs finished_us = 0;
};

// Why a command was not queued.
enum class CommandRefusal : std::uint8_t { kNone, kQueueFull, kNotStreaming, kUnsupportedMode, kInvalidArgument };

struct LinkCounters {
  std::uint64_t polls = 0;
  std::uint64_t bytes_read = 0;
  std::uint64_t bytes_written = 0;
  std::uint64_t frames_received = 0;   // CRC-valid frames (before signature checks)
  std::uint64_t frames_accepted = 0;   // past the signature policy
  std::uint64_t frames_sent = 0;
  std::uint64_t tx_dropped_frames = 0; // no room in the transmit buffer (stream not taking bytes)
  std::uint64_t tx_discarded_bytes = 0;  // queued while the stream was closed: thrown away
  std::uint64_t encode_errors = 0;
  std::uint64_t read_errors = 0;
  std::uint64_t write_errors = 0;
  std::uint64_t transport_closed = 0;  // closed episodes of the stream (unplugged, hung up)
  std::uint64_t heartbeats_sent = 0;
  std::uint64_t heartbeats_received = 0;  // from our autopilot
  std::uint64_t foreign_heartbeats = 0;   // other systems or non-autopilot components
  std::uint64_t link_ups = 0;
  std::uint64_t link_losses = 0;
  std::uint64_t link_regains = 0;
  std::uint64_t signature_rejected = 0;   // any signing rejection (see signingStats() for why)
  std::uint64_t unsigned_rejected = 0;
  std::uint64_t unsigned_command_long_rejected = 0;
  std::uint64_t commands_received = 0;    // COMMAND_LONG for us that passed the policy
  std::uint64_t commands_queued = 0;
  std::uint64_t commands_sent = 0;        // every transmission, retries included
  std::uint64_t command_retries = 0;
  std::uint64_t commands_accepted = 0;
  std::uint64_t commands_rejected = 0;
  std::uint64_t commands_timed_out = 0;
  std::uint64_t commands_in_progress = 0; // MAV_RESULT_IN_PROGRESS acks
  std::uint64_t command_queue_full = 0;
  std::uint64_t acks_unmatched = 0;
  std::uint64_t offboard_refused_not_streaming = 0;
  std::uint64_t mode_unsupported = 0;
  std::uint64_t setpoints_sent = 0;
  std::uint64_t setpoint_stream_restarts = 0;  // the stream (re)started after a gap or a stop
  std::uint64_t local_position_received = 0;
  std::uint64_t odometry_received = 0;
  std::uint64_t odometry_unknown_frame = 0;
  std::uint64_t attitude_received = 0;
  std::uint64_t extended_sys_state_received = 0;
  std::uint64_t home_position_received = 0;
  std::uint64_t status_texts = 0;
  std::uint64_t mode_changes = 0;
  std::uint64_t camera_triggers = 0;
  std::uint64_t gimbal_commands = 0;          // pointGimbal() commands queued
  std::uint64_t gimbal_invalid_argument = 0;  // pointGimbal() refused: non-finite angle
};

enum class LinkEventType : std::uint8_t {
  kLinkUp,         // first autopilot heartbeat
  kLinkLost,       // heartbeat timeout
  kLinkRegained,   // a heartbeat after a loss
  kModeChanged,
  kArmedChanged,
  kLandedStateChanged,
  kCommandFinished,
  kStatusText,
};

struct LinkEvent {
  LinkEventType type = LinkEventType::kLinkUp;
  exec::TimeUs time_us = 0;
  exec::TimeUs silent_us = 0;  // kLinkLost / kLinkRegained: time since the last heartbeat
  FlightMode mode = FlightMode::kUnknown;
  FlightMode previous_mode = FlightMode::kUnknown;
  std::uint32_t custom_mode = 0;
  bool armed = false;
  std::uint8_t landed_state = 0;
  CommandOutcome command{};
  std::uint8_t severity = 0;      // kStatusText
  std::string_view text;          // kStatusText: valid during the call
};

class LinkObserver {
 public:
  virtual void onLinkEvent(const LinkEvent& event) = 0;

 protected:
  ~LinkObserver() = default;
};

struct Setpoint {
  Vec3 pos_enu_m{};
  Vec3 vel_enu_m_s{};  // used with LinkConfig::setpoint_velocity_feed_forward
  double yaw_enu_rad = 0.0;
};

class AutopilotLink final : private FrameSink {
 public:
  // observer may be null. stream and observer must outlive the link.
  AutopilotLink(const LinkConfig& config, exec::ByteStream& stream, LinkObserver* observer = nullptr);
  AutopilotLink(const AutopilotLink&) = delete;
  AutopilotLink& operator=(const AutopilotLink&) = delete;

  // The mavlink_link task, every frame: receive and dispatch, heartbeat, link timeout, command
  // queue, transmit. Bounded: at most kLinkMaxReadChunksPerPoll reads.
  void poll(exec::TimeUs now_us);

  // --- setpoints (ENU) ---
  void setSetpoint(const Setpoint& setpoint) { setpoint_ = setpoint; }
  const Setpoint& setpoint() const { return setpoint_; }
  void setStreaming(bool on);
  bool streaming() const { return streaming_; }
  // The setpoint_stream task: sends the current setpoint when streaming is on. True if sent.
  bool streamSetpoint(exec::TimeUs now_us);
  // How long the stream has run without a gap (0 when it is not running).
  exec::TimeUs streamingForUs(exec::TimeUs now_us) const;

  // --- commands: queued, sent one at a time with retries; kNoTicket when refused ---
  CommandTicket arm(bool arm);
  // Climb to alt_rel_m above home (PX4: AMSL from HOME_POSITION when known, else its default).
  CommandTicket takeoff(double alt_rel_m);
  CommandTicket requestMode(FlightMode mode);
  CommandTicket land();
  CommandTicket returnToLaunch();
  CommandTicket triggerCamera();
  // A STATUSTEXT to the ground station (through the autopilot, which forwards it): severity is
  // MAV_SEVERITY (0 emergency .. 7 debug), text cut to 50 characters. False when it was not sent.
  bool sendStatusText(std::uint8_t severity, std::string_view text);
  // Points the camera gimbal: MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW (1000) to the autopilot's gimbal
  // manager, all gimbal devices (param7 0), angles relative to the vehicle (flags 0).
  // pitch_rad: elevation of the camera axis, positive UP (−π/2: straight down); yaw_body_rad:
  // counter-clockwise seen from above (ENU sense; MAVLink's param2 is positive to the right, so
  // it is sent negated). Angle rates are NaN (the gimbal's own). Non-finite angles are refused
  // (kInvalidArgument, counted); the range is the gimbal's to check (it answers DENIED).
  CommandTicket pointGimbal(double pitch_rad, double yaw_body_rad = 0.0);
  CommandTicket sendCommand(std::uint16_t command, const std::array<float, 7>& params,
                            std::uint8_t target_component = 0);  // 0: the autopilot's
  CommandRefusal lastRefusal() const { return last_refusal_; }
  // The outcome of a ticket (kUnknown when it is too old or was never issued).
  CommandOutcome outcome(CommandTicket ticket) const;
  std::size_t commandsPending() const { return queue_count_ + (inflight_ ? 1 : 0); }

  // --- state ---
  LinkState state() const { return state_; }
  bool up() const { return state_ == LinkState::kUp; }
  const VehicleState& vehicle() const { return vehicle_; }
  exec::TimeUs lastHeartbeatUs() const { return last_heartbeat_us_; }
  const LinkConfig& config() const { return config_; }
  const LinkCounters& counters() const { return counters_; }
  const ParserStats& parserStats() const { return parser_.stats(); }
  const SigningStats& signingStats() const { return verifier_.stats(); }
  const EncoderStats& encoderStats() const { return encoder_.stats(); }

 private:
  struct PendingCommand {
    CommandTicket ticket = kNoTicket;
    CommandLong msg{};
    std::uint8_t attempts = 0;
    exec::TimeUs deadline_us = 0;
  };

  void onFrame(const Frame& frame) override;
  void handleHeartbeat(const Frame& frame);
  void handleAck(const Frame& frame);
  void handleCommandLong(const Frame& frame);
  void handleLocalPosition(const Frame& frame);
  void handleOdometry(const Frame& frame);
  void handleAttitude(const Frame& frame);
  void setAttitude(const QuaternionEnu& enu_from_flu);
  void handleExtendedSysState(const Frame& frame);
  void handleHomePosition(const Frame& frame);
  void handleStatusText(const Frame& frame);
  void linkCameUp();
  void setMode(std::uint32_t custom_mode);
  void receive();
  void runTimers();
  void pumpCommands();
  void finishInflight(CommandResult result, std::uint8_t mav_result);
  void transmitInflight();
  CommandTicket enqueue(const CommandLong& msg);
  template <Message M>
  bool send(const M& msg);
  void flushTx();
  void transportClosed();
  void notify(const LinkEvent& event);
  void updateSigningClock();
  std::uint8_t autopilotComponent() const { return autopilot_compid_; }

  LinkConfig config_;
  exec::ByteStream& stream_;
  LinkObserver* observer_;
  Parser parser_;
  FrameEncoder encoder_;
  SignatureVerifier verifier_;
  exec::TimeUs now_us_ = 0;

  LinkState state_ = LinkState::kWaiting;
  exec::TimeUs last_heartbeat_us_ = 0;
  exec::TimeUs next_heartbeat_us_ = 0;
  bool heartbeat_scheduled_ = false;
  std::uint8_t autopilot_compid_ = mav::kCompIdAutopilot1;
  bool transport_open_ = true;
  VehicleState vehicle_{};

  Setpoint setpoint_{};
  bool streaming_ = false;
  bool stream_running_ = false;
  exec::TimeUs stream_since_us_ = 0;
  exec::TimeUs last_setpoint_us_ = 0;

  std::array<PendingCommand, kCommandQueueCapacity> queue_{};
  std::size_t queue_head_ = 0;
  std::size_t queue_count_ = 0;
  PendingCommand inflight_cmd_{};
  bool inflight_ = false;
  CommandTicket next_ticket_ = 1;
  std::array<CommandOutcome, kCommandHistory> history_{};
  CommandRefusal last_refusal_ = CommandRefusal::kNone;
  std::uint32_t camera_sequence_ = 0;

  std::array<std::uint8_t, kLinkTxBufferBytes> tx_{};
  std::size_t tx_len_ = 0;
  std::array<std::uint8_t, kLinkReadChunkBytes> rx_{};
  LinkCounters counters_{};
};

}  // namespace gatsbi::mavlink
