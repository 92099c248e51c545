// The autopilot link against a scripted fake autopilot over an in-memory serial cable, with a
// stepped clock: heartbeat rate and content, link loss and regain, telemetry rate requests,
// command retries and outcomes, the OFFBOARD / GUIDED rules, setpoints and poses through the
// NED <-> ENU boundary, signing, and no allocation in steady state.
#include "drivers/mavlink/link.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <vector>

#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/parser.hpp"
#include "drivers/sim/memory_transport.hpp"
#include "drivers/sim/stepped_clock.hpp"
#include "test/unit/mavlink/alloc_counter.hpp"

namespace gatsbi::mavlink {
namespace {

constexpr exec::TimeUs kFrameUs = 10'000;  // the mavlink_link task at 100 Hz

SigningKey testKey() {
  SigningKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(0x40 + i);
  return k;
}

// Plays the autopilot: parses what the link sends, answers COMMAND_LONG by a script, and sends
// whatever the test asks for.
class FakeAutopilot final : public FrameSink {
 public:
  explicit FakeAutopilot(exec::ByteStream& stream) : stream_(stream), encoder_(1, 1) {}

  void onFrame(const Frame& f) override {
    frames.push_back(f);
    times_us.push_back(now_us);
    if (f.msgid == CommandLong::kMsgId) {
      CommandLong c;
      decode(f, c);
      commands.push_back(c);
      int& ignore = ignore_count[c.command];
      if (ignore > 0) {
        --ignore;
        return;
      }
      if (!auto_ack) return;
      CommandAck a;
      a.command = c.command;
      a.result = results.count(c.command) ? results[c.command] : mav::kResultAccepted;
      a.target_system = f.sysid;
      a.target_component = f.compid;
      send(a);
    }
  }

  void pump() {
    std::array<std::uint8_t, 512> buf{};
    for (;;) {
      const exec::IoResult r = stream_.read(buf);
      if (r.status != exec::IoStatus::kOk || r.bytes == 0) return;
      parser_.feed(std::span<const std::uint8_t>(buf.data(), r.bytes), *this);
    }
  }

  template <Message M>
  void send(const M& m, bool sign = true) {
    std::array<std::uint8_t, kMaxFrameLen> out{};
    const bool was = encoder_.signing();
    if (!sign && was) encoder_.disableSigning();
    encoder_.setSigningClock(++sign_ticks_);
    const std::size_t n = encoder_.encode(m, out);
    if (!sign && was) encoder_.enableSigning(key_, 0);
    ASSERT_GT(n, 0u);
    stream_.write(std::span<const std::uint8_t>(out.data(), n));
  }

  void heartbeat(std::uint32_t custom_mode = 0, bool armed = false) {
    Heartbeat hb;
    hb.type = 2;        // quadrotor
    hb.autopilot = 12;  // PX4
    hb.base_mode = static_cast<std::uint8_t>(mav::kModeFlagCustomModeEnabled | (armed ? mav::kModeFlagSafetyArmed : 0));
    hb.custom_mode = custom_mode;
    hb.system_status = mav::kStateActive;
    send(hb);
  }

  void enableSigning(const SigningKey& key, std::uint64_t unix_us) {
    key_ = key;
    encoder_.enableSigning(key, 0);
    sign_ticks_ = signingTimestampFromUnixUs(unix_us);
  }

  std::vector<Frame> framesOf(std::uint32_t msgid) const {
    std::vector<Frame> out;
    for (const auto& f : frames)
      if (f.msgid == msgid) out.push_back(f);
    return out;
  }
  std::vector<CommandLong> commandsOf(std::uint16_t cmd) const {
    std::vector<CommandLong> out;
    for (const auto& c : commands)
      if (c.command == cmd) out.push_back(c);
    return out;
  }

  exec::TimeUs now_us = 0;
  std::vector<Frame> frames;
  std::vector<exec::TimeUs> times_us;
  std::vector<CommandLong> commands;
  std::map<std::uint16_t, int> ignore_count;
  std::map<std::uint16_t, std::uint8_t> results;
  bool auto_ack = true;

 private:
  exec::ByteStream& stream_;
  Parser parser_;
  FrameEncoder encoder_;
  SigningKey key_{};
  std::uint64_t sign_ticks_ = 0;
};

class Events final : public LinkObserver {
 public:
  void onLinkEvent(const LinkEvent& e) override {
    if (record) events.push_back(e);
  }
  bool record = true;
  std::vector<LinkEvent> of(LinkEventType t) const {
    std::vector<LinkEvent> out;
    for (const auto& e : events)
      if (e.type == t) out.push_back(e);
    return out;
  }
  std::vector<LinkEvent> events;
};

struct Rig {
  explicit Rig(LinkConfig c = {}) : config(c), link(config, pipe.a(), &events), autopilot(pipe.b()) {}

  // Steps the clock frame by frame; the autopilot sends a heartbeat each second while hb is on
  // (custom mode and armed flag from the members), and streamed setpoints go out at stream_hz.
  void run(exec::TimeUs duration_us) {
    const exec::TimeUs end = clock.nowUs() + duration_us;
    while (clock.nowUs() < end) {
      clock.advanceUs(kFrameUs);
      const exec::TimeUs now = clock.nowUs();
      autopilot.now_us = now;
      if (hb && now >= next_hb_us) {
        autopilot.heartbeat(custom_mode, armed);
        next_hb_us = now + 1'000'000;
      }
      link.poll(now);
      if (stream_hz > 0 && (now / kFrameUs) % (100 / stream_hz) == 0) link.streamSetpoint(now);
      autopilot.pump();
    }
  }

  LinkConfig config;
  sim::PipeByteStreamPair pipe{8192};
  sim::SteppedClock clock{0};
  Events events;
  AutopilotLink link;
  FakeAutopilot autopilot;
  bool hb = true;
  exec::TimeUs next_hb_us = 0;
  std::uint32_t custom_mode = 0;
  bool armed = false;
  std::uint32_t stream_hz = 0;
};

std::uint32_t px4Mode(std::uint8_t main, std::uint8_t sub = 0) {
  return (static_cast<std::uint32_t>(main) << 16) | (static_cast<std::uint32_t>(sub) << 24);
}

TEST(Frames, EnuNedSwapAxesAndFlipZ) {
  const Vec3 ned = nedFromEnu({1.0, 2.0, 3.0});
  EXPECT_EQ(ned, (Vec3{2.0, 1.0, -3.0}));
  EXPECT_EQ(enuFromNed(ned), (Vec3{1.0, 2.0, 3.0}));
  EXPECT_NEAR(yawNedFromEnu(0.0), std::numbers::pi / 2, 1e-12);  // facing east
  EXPECT_NEAR(yawEnuFromNed(0.0), std::numbers::pi / 2, 1e-12);  // facing north
  EXPECT_NEAR(yawEnuFromNed(std::numbers::pi / 2), 0.0, 1e-12);
  EXPECT_NEAR(yawEnuFromNed(yawNedFromEnu(-2.5)), -2.5, 1e-12);
  // A body yawed 90° (facing east) moving forward moves east.
  const double h = std::sqrt(0.5);
  const QuaternionNed q{h, 0, 0, h};
  EXPECT_NEAR(yawNedFromQuaternion(q), std::numbers::pi / 2, 1e-12);
  const Vec3 v = rotateFrdToNed(q, {1.0, 0.0, 0.0});
  EXPECT_NEAR(v.x, 0.0, 1e-12);
  EXPECT_NEAR(v.y, 1.0, 1e-12);
}

TEST(Link, SendsOnboardControllerHeartbeatAtOneHertz) {
  Rig r;
  r.hb = false;
  r.run(10'000'000);
  const auto hbs = r.autopilot.framesOf(Heartbeat::kMsgId);
  ASSERT_EQ(hbs.size(), 10u);  // at 0.01 s, 1.01 s, … 9.01 s
  for (const auto& f : hbs) {
    Heartbeat hb;
    decode(f, hb);
    EXPECT_EQ(hb.type, 18);
    EXPECT_EQ(hb.autopilot, 8);
    EXPECT_EQ(f.sysid, 1);
    EXPECT_EQ(f.compid, 191);
    EXPECT_FALSE(f.is_signed);
  }
  std::vector<exec::TimeUs> t;
  for (std::size_t i = 0; i < r.autopilot.frames.size(); ++i)
    if (r.autopilot.frames[i].msgid == Heartbeat::kMsgId) t.push_back(r.autopilot.times_us[i]);
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_EQ(t[i] - t[i - 1], 1'000'000);
  EXPECT_EQ(r.link.counters().heartbeats_sent, 10u);
  EXPECT_EQ(r.link.state(), LinkState::kWaiting);
}

TEST(Link, LosesAndRegainsTheLinkOnHeartbeatTimeout) {
  Rig r;
  r.run(3'000'000);
  ASSERT_EQ(r.link.state(), LinkState::kUp);
  ASSERT_EQ(r.events.of(LinkEventType::kLinkUp).size(), 1u);
  const exec::TimeUs last_hb = r.link.lastHeartbeatUs();
  r.hb = false;
  r.run(3'000'000);
  EXPECT_EQ(r.link.state(), LinkState::kLost);
  const auto lost = r.events.of(LinkEventType::kLinkLost);
  ASSERT_EQ(lost.size(), 1u);
  // Declared in the first frame past the 1.5 s timeout.
  EXPECT_GT(lost[0].time_us - last_hb, 1'500'000);
  EXPECT_LE(lost[0].time_us - last_hb, 1'500'000 + kFrameUs);
  EXPECT_EQ(lost[0].silent_us, lost[0].time_us - last_hb);
  EXPECT_EQ(r.link.counters().link_losses, 1u);
  // Our heartbeat keeps going while the autopilot is silent.
  EXPECT_GE(r.link.counters().heartbeats_sent, 6u);
  r.hb = true;
  r.next_hb_us = 0;
  r.run(1'000'000);
  EXPECT_EQ(r.link.state(), LinkState::kUp);
  ASSERT_EQ(r.events.of(LinkEventType::kLinkRegained).size(), 1u);
  EXPECT_EQ(r.link.counters().link_regains, 1u);
  // The telemetry rates are asked for again after the regain (6 at the first up, 6 again).
  EXPECT_EQ(r.autopilot.commandsOf(mav::kCmdSetMessageInterval).size(), 12u);
}

TEST(Link, RequestsTelemetryRatesWhenTheLinkComesUp) {
  Rig r;
  r.run(1'000'000);
  const auto cmds = r.autopilot.commandsOf(mav::kCmdSetMessageInterval);
  ASSERT_EQ(cmds.size(), 6u);
  std::map<int, float> interval_us;
  for (const auto& c : cmds) {
    interval_us[static_cast<int>(c.params[0])] = c.params[1];
    EXPECT_EQ(c.target_system, 1);
    EXPECT_EQ(c.target_component, 1);
    EXPECT_EQ(c.confirmation, 0);
  }
  EXPECT_NEAR(interval_us[32], 33333.3f, 1.0f);   // LOCAL_POSITION_NED 30 Hz
  EXPECT_NEAR(interval_us[331], 33333.3f, 1.0f);  // ODOMETRY
  EXPECT_NEAR(interval_us[30], 10000.0f, 1.0f);   // ATTITUDE 100 Hz
  EXPECT_NEAR(interval_us[245], 500000.0f, 1.0f); // EXTENDED_SYS_STATE
  EXPECT_EQ(r.link.counters().commands_accepted, 6u);
}

TEST(Link, RetriesACommandWithTheConfirmationIncremented) {
  Rig r;
  r.run(1'000'000);
  r.autopilot.ignore_count[mav::kCmdComponentArmDisarm] = 2;
  const CommandTicket t = r.link.arm(true);
  ASSERT_NE(t, kNoTicket);
  EXPECT_EQ(r.link.outcome(t).result, CommandResult::kPending);
  r.run(2'000'000);
  const auto sent = r.autopilot.commandsOf(mav::kCmdComponentArmDisarm);
  ASSERT_EQ(sent.size(), 3u);
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(sent[i].confirmation, i);
    EXPECT_EQ(sent[i].params[0], 1.0f);
  }
  const CommandOutcome o = r.link.outcome(t);
  EXPECT_EQ(o.result, CommandResult::kAccepted);
  EXPECT_EQ(o.attempts, 3);
  EXPECT_EQ(r.link.counters().command_retries, 2u);
  const auto done = r.events.of(LinkEventType::kCommandFinished);
  ASSERT_FALSE(done.empty());
  EXPECT_EQ(done.back().command.ticket, t);
}

TEST(Link, GivesUpAfterBoundedRetriesAndReportsTimeout) {
  Rig r;
  r.run(1'000'000);
  r.autopilot.auto_ack = false;
  const CommandTicket t = r.link.land();
  const CommandTicket next = r.link.returnToLaunch();
  r.run(5'000'000);
  EXPECT_EQ(r.autopilot.commandsOf(mav::kCmdNavLand).size(), 4u);  // first + 3 retries
  EXPECT_EQ(r.link.outcome(t).result, CommandResult::kTimedOut);
  EXPECT_EQ(r.link.outcome(t).attempts, 4);
  // The queue moves on to the next command after the timeout.
  EXPECT_EQ(r.autopilot.commandsOf(mav::kCmdNavReturnToLaunch).size(), 4u);
  EXPECT_EQ(r.link.outcome(next).result, CommandResult::kTimedOut);
  EXPECT_EQ(r.link.counters().commands_timed_out, 2u);
}

TEST(Link, ReportsARejectionWithItsResult) {
  Rig r;
  r.run(1'000'000);
  r.autopilot.results[mav::kCmdComponentArmDisarm] = mav::kResultDenied;
  const CommandTicket t = r.link.arm(true);
  r.run(500'000);
  EXPECT_EQ(r.link.outcome(t).result, CommandResult::kRejected);
  EXPECT_EQ(r.link.outcome(t).mav_result, mav::kResultDenied);
  EXPECT_EQ(r.autopilot.commandsOf(mav::kCmdComponentArmDisarm).size(), 1u);  // no retry after an answer
  EXPECT_EQ(r.link.counters().commands_rejected, 1u);
}

TEST(Link, Px4OffboardOnlyAfterASecondOfSetpoints) {
  Rig r;
  r.run(1'000'000);
  EXPECT_EQ(r.link.requestMode(FlightMode::kGuided), kNoTicket);
  EXPECT_EQ(r.link.lastRefusal(), CommandRefusal::kNotStreaming);
  r.link.setSetpoint({{0, 0, 3}, {}, 0});
  r.link.setStreaming(true);
  r.stream_hz = 20;
  r.run(500'000);
  EXPECT_EQ(r.link.requestMode(FlightMode::kGuided), kNoTicket);
  r.run(600'000);
  const CommandTicket t = r.link.requestMode(FlightMode::kGuided);
  ASSERT_NE(t, kNoTicket);
  r.run(200'000);
  const auto modes = r.autopilot.commandsOf(mav::kCmdDoSetMode);
  ASSERT_EQ(modes.size(), 1u);
  EXPECT_EQ(modes[0].params[0], 1.0f);  // MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
  EXPECT_EQ(modes[0].params[1], 6.0f);  // PX4_CUSTOM_MAIN_MODE_OFFBOARD
  EXPECT_EQ(r.link.outcome(t).result, CommandResult::kAccepted);
  EXPECT_EQ(r.link.counters().offboard_refused_not_streaming, 2u);
  // The mode request went out only after setpoints had flowed for a second.
  exec::TimeUs first_sp = -1, mode_at = -1;
  for (std::size_t i = 0; i < r.autopilot.frames.size(); ++i) {
    const auto& f = r.autopilot.frames[i];
    if (f.msgid == SetPositionTargetLocalNed::kMsgId && first_sp < 0) first_sp = r.autopilot.times_us[i];
    if (f.msgid == CommandLong::kMsgId && r.autopilot.frames[i].payload[28] == 176 && mode_at < 0) mode_at = r.autopilot.times_us[i];
  }
  ASSERT_GE(first_sp, 0);
  ASSERT_GE(mode_at, 0);
  EXPECT_GE(mode_at - first_sp, 1'000'000);
  // A gap in the stream resets the count.
  r.stream_hz = 0;
  r.run(600'000);
  EXPECT_EQ(r.link.streamingForUs(r.clock.nowUs()), 0);
  EXPECT_EQ(r.link.requestMode(FlightMode::kGuided), kNoTicket);
}

TEST(Link, ArduPilotGuidedIsCustomModeFourWithoutStreaming) {
  LinkConfig c;
  c.autopilot = AutopilotKind::kArdupilot;
  Rig r(c);
  r.run(1'000'000);
  const CommandTicket t = r.link.requestMode(FlightMode::kGuided);
  ASSERT_NE(t, kNoTicket);
  const CommandTicket to = r.link.takeoff(4.0);
  r.run(300'000);
  const auto modes = r.autopilot.commandsOf(mav::kCmdDoSetMode);
  ASSERT_EQ(modes.size(), 1u);
  EXPECT_EQ(modes[0].params[1], 4.0f);
  const auto tk = r.autopilot.commandsOf(mav::kCmdNavTakeoff);
  ASSERT_EQ(tk.size(), 1u);
  EXPECT_EQ(tk[0].params[6], 4.0f);  // relative altitude on ArduPilot
  EXPECT_EQ(r.link.outcome(to).result, CommandResult::kAccepted);
  EXPECT_EQ(decodeFlightMode(AutopilotKind::kArdupilot, 4), FlightMode::kGuided);
  EXPECT_EQ(decodeFlightMode(AutopilotKind::kArdupilot, 6), FlightMode::kRtl);
}

TEST(Link, TracksArmedFlagAndModeFromTheHeartbeat) {
  Rig r;
  r.run(1'500'000);
  EXPECT_FALSE(r.link.vehicle().armed);
  r.armed = true;
  r.custom_mode = px4Mode(mav::kPx4MainAuto, mav::kPx4AutoTakeoff);
  r.run(1'000'000);
  EXPECT_TRUE(r.link.vehicle().armed);
  EXPECT_EQ(r.link.vehicle().mode, FlightMode::kTakeoff);
  r.custom_mode = px4Mode(mav::kPx4MainOffboard);
  r.run(1'000'000);
  EXPECT_EQ(r.link.vehicle().mode, FlightMode::kGuided);
  const auto changes = r.events.of(LinkEventType::kModeChanged);
  ASSERT_EQ(changes.size(), 2u);
  EXPECT_EQ(changes[1].previous_mode, FlightMode::kTakeoff);
  EXPECT_EQ(r.events.of(LinkEventType::kArmedChanged).size(), 1u);
}

TEST(Link, StreamsSetpointsInNed) {
  Rig r;
  r.run(1'000'000);
  r.link.setSetpoint({{1.0, 2.0, 3.0}, {}, 0.0});  // 1 m east, 2 m north, 3 m up, facing east
  r.link.setStreaming(true);
  r.stream_hz = 20;
  r.run(2'000'000);
  const auto sps = r.autopilot.framesOf(SetPositionTargetLocalNed::kMsgId);
  ASSERT_EQ(sps.size(), 40u);
  SetPositionTargetLocalNed m;
  decode(sps.back(), m);
  EXPECT_FLOAT_EQ(m.x_m, 2.0f);
  EXPECT_FLOAT_EQ(m.y_m, 1.0f);
  EXPECT_FLOAT_EQ(m.z_m, -3.0f);
  EXPECT_NEAR(m.yaw_rad, std::numbers::pi / 2, 1e-6);
  EXPECT_EQ(m.coordinate_frame, mav::kFrameLocalNed);
  EXPECT_EQ(m.type_mask, mav::kTypeMaskPositionYaw);
  EXPECT_EQ(m.target_system, 1);
  EXPECT_EQ(m.target_component, 1);
  r.link.setStreaming(false);
  r.run(500'000);
  EXPECT_EQ(r.autopilot.framesOf(SetPositionTargetLocalNed::kMsgId).size(), 40u);
}

TEST(Link, PoseFromLocalPositionAndOdometryInEnu) {
  Rig r;
  r.run(1'000'000);
  LocalPositionNed lp;
  lp.x_m = 5;   // north
  lp.y_m = -2;  // west... east −2
  lp.z_m = -4;  // 4 m up
  lp.vx_m_s = 1;
  r.autopilot.send(lp);
  r.run(20'000);
  const VehicleState& v = r.link.vehicle();
  ASSERT_TRUE(v.position_valid);
  EXPECT_DOUBLE_EQ(v.pos_enu_m.x, -2);
  EXPECT_DOUBLE_EQ(v.pos_enu_m.y, 5);
  EXPECT_DOUBLE_EQ(v.pos_enu_m.z, 4);
  EXPECT_DOUBLE_EQ(v.vel_enu_m_s.y, 1);

  Odometry od;
  od.frame_id = mav::kFrameLocalNed;
  od.child_frame_id = mav::kFrameBodyFrd;
  od.x_m = 1;
  od.y_m = 2;
  od.z_m = -3;
  const float h = std::sqrt(0.5f);
  od.q = {h, 0, 0, h};  // facing east
  od.vx_m_s = 2;        // forward, i.e. east
  r.autopilot.send(od);
  r.run(20'000);
  EXPECT_NEAR(v.pos_enu_m.x, 2, 1e-6);
  EXPECT_NEAR(v.pos_enu_m.y, 1, 1e-6);
  EXPECT_NEAR(v.pos_enu_m.z, 3, 1e-6);
  EXPECT_NEAR(v.vel_enu_m_s.x, 2, 1e-5);
  EXPECT_NEAR(v.vel_enu_m_s.y, 0, 1e-5);
  EXPECT_NEAR(v.yaw_enu_rad, 0, 1e-6);  // east
  EXPECT_EQ(r.link.counters().odometry_received, 1u);

  od.frame_id = 8;  // MAV_FRAME_BODY_NED: not a local frame we can use
  r.autopilot.send(od);
  r.run(20'000);
  EXPECT_EQ(r.link.counters().odometry_unknown_frame, 1u);
}

TEST(Link, TakeoffOnPx4UsesHomeAltitudeWhenKnown) {
  Rig r;
  r.run(1'000'000);
  HomePosition home;
  home.altitude_msl_mm = 100'000;
  r.autopilot.send(home);
  r.run(20'000);
  r.link.takeoff(3.0);
  r.run(100'000);
  const auto tk = r.autopilot.commandsOf(mav::kCmdNavTakeoff);
  ASSERT_EQ(tk.size(), 1u);
  EXPECT_FLOAT_EQ(tk[0].params[6], 103.0f);
}

TEST(Link, CameraTriggerCommandFollowsTheConfiguration) {
  Rig a;
  a.run(1'000'000);
  a.link.triggerCamera();
  a.link.triggerCamera();
  a.run(200'000);
  const auto isc = a.autopilot.commandsOf(mav::kCmdImageStartCapture);
  ASSERT_EQ(isc.size(), 2u);
  EXPECT_EQ(isc[0].params[2], 1.0f);
  EXPECT_EQ(isc[1].params[3], 2.0f);  // sequence number

  LinkConfig c;
  c.camera_trigger = CameraTriggerCommand::kDigicamControl;
  Rig b(c);
  b.run(1'000'000);
  b.link.triggerCamera();
  b.run(200'000);
  const auto dc = b.autopilot.commandsOf(mav::kCmdDoDigicamControl);
  ASSERT_EQ(dc.size(), 1u);
  EXPECT_EQ(dc[0].params[4], 1.0f);
  EXPECT_EQ(b.link.counters().camera_triggers, 1u);
}

TEST(Link, IncomingCommandForUsIsAnsweredUnsupported) {
  Rig r;
  r.run(1'000'000);
  CommandLong c;
  c.target_system = 1;
  c.target_component = 191;
  c.command = 42;
  r.autopilot.send(c);
  r.run(50'000);
  EXPECT_EQ(r.link.counters().commands_received, 1u);
  const auto acks = r.autopilot.framesOf(CommandAck::kMsgId);
  ASSERT_EQ(acks.size(), 1u);
  CommandAck a;
  decode(acks[0], a);
  EXPECT_EQ(a.command, 42);
  EXPECT_EQ(a.result, mav::kResultUnsupported);
}

TEST(Link, SigningSignsOutgoingAndRejectsUnsignedCommands) {
  LinkConfig c;
  c.signing = true;
  c.signing_key = testKey();
  c.unix_time_at_clock_zero_us = 1'700'000'000'000'000ULL;
  Rig r(c);
  r.autopilot.enableSigning(testKey(), c.unix_time_at_clock_zero_us);
  r.run(2'000'000);
  ASSERT_EQ(r.link.state(), LinkState::kUp);  // signed heartbeats accepted
  SignatureVerifier check(testKey());
  std::size_t signed_ok = 0;
  for (const auto& f : r.autopilot.frames) {
    EXPECT_TRUE(f.is_signed);
    signed_ok += check.check(f) == SignatureCheck::kAccepted;
  }
  EXPECT_EQ(signed_ok, r.autopilot.frames.size());
  CommandLong cmd;
  cmd.target_system = 1;
  cmd.target_component = 191;
  cmd.command = 42;
  r.autopilot.send(cmd, /*sign=*/false);
  r.autopilot.send(cmd, /*sign=*/false);
  r.run(50'000);
  EXPECT_EQ(r.link.counters().unsigned_command_long_rejected, 2u);
  EXPECT_EQ(r.link.counters().commands_received, 0u);
  EXPECT_TRUE(r.autopilot.framesOf(CommandAck::kMsgId).empty());
  r.autopilot.send(cmd, /*sign=*/true);
  r.run(50'000);
  EXPECT_EQ(r.link.counters().commands_received, 1u);
  EXPECT_EQ(r.autopilot.framesOf(CommandAck::kMsgId).size(), 1u);
  // An unsigned heartbeat does not keep the link up either.
  r.hb = false;
  Heartbeat hb;
  hb.type = 2;
  hb.autopilot = 12;
  for (int i = 0; i < 3; ++i) {
    r.autopilot.send(hb, false);
    r.run(1'000'000);
  }
  EXPECT_EQ(r.link.state(), LinkState::kLost);
  EXPECT_GE(r.link.counters().unsigned_rejected, 5u);
}

TEST(Link, SurvivesAHangUpAndAReplug) {
  Rig r;
  r.run(2'000'000);
  r.pipe.b().close();
  r.hb = false;
  r.run(2'000'000);
  EXPECT_EQ(r.link.state(), LinkState::kLost);
  EXPECT_EQ(r.link.counters().transport_closed, 1u);
  r.pipe.reopen();
  r.hb = true;
  r.next_hb_us = 0;
  r.run(1'000'000);
  EXPECT_EQ(r.link.state(), LinkState::kUp);
  EXPECT_EQ(r.link.counters().link_regains, 1u);
}

// ---- attitude: NED/FRD → ENU/FLU ----

// v_enu = R(q) · v_flu.
Vec3 rotate(const QuaternionEnu& q, const Vec3& v) {
  const QuaternionNed as{q.w, q.x, q.y, q.z};  // the same Hamilton rotation formula
  return rotateFrdToNed(as, v);
}

QuaternionNed nedQuaternionFromEuler(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2), cp = std::cos(pitch / 2), sp = std::sin(pitch / 2),
               cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
  return {cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
          cr * cp * sy - sr * sp * cy};
}

TEST(Frames, NedQuaternionToEnuAttitude) {
  // Level, facing north: ENU yaw π/2, a quarter turn about up.
  const QuaternionEnu north = enuFromFluQuaternion({1, 0, 0, 0});
  const double h = std::sqrt(0.5);
  EXPECT_NEAR(north.w, h, 1e-12);
  EXPECT_NEAR(north.z, h, 1e-12);
  // Facing east (NED yaw 90°): the ENU identity.
  const QuaternionEnu east = enuFromFluQuaternion({h, 0, 0, h});
  EXPECT_NEAR(std::abs(east.w), 1.0, 1e-12);
  // Known attitude: right side down 0.2 rad, nose up 0.1 rad, heading 0.3 rad east of north.
  const double roll = 0.2, pitch_up = 0.1, heading = 0.3;
  const QuaternionNed q = nedQuaternionFromEuler(roll, pitch_up, heading);
  const EulerEnu e = eulerFromQuaternion(enuFromFluQuaternion(q));
  EXPECT_NEAR(e.roll_rad, roll, 1e-12);
  EXPECT_NEAR(e.pitch_rad, -pitch_up, 1e-12);  // ENU/FLU pitch is positive nose down
  EXPECT_NEAR(e.yaw_rad, std::numbers::pi / 2 - heading, 1e-12);
  // The same from ATTITUDE's Euler angles.
  const EulerEnu a = eulerFromQuaternion(enuFromFluEulerNed(roll, pitch_up, heading));
  EXPECT_NEAR(a.roll_rad, e.roll_rad, 1e-12);
  EXPECT_NEAR(a.pitch_rad, e.pitch_rad, 1e-12);
  EXPECT_NEAR(a.yaw_rad, e.yaw_rad, 1e-12);
  // Axis by axis against the frame definitions: FLU forward = FRD forward, FLU left = −FRD right,
  // FLU up = −FRD down; the NED result, converted to ENU, must match the ENU rotation.
  const QuaternionEnu qe = enuFromFluQuaternion(q);
  const Vec3 flu[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const Vec3 frd[3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
  for (int i = 0; i < 3; ++i) {
    const Vec3 want = enuFromNed(rotateFrdToNed(q, frd[i]));
    const Vec3 got = rotate(qe, flu[i]);
    EXPECT_NEAR(got.x, want.x, 1e-12) << i;
    EXPECT_NEAR(got.y, want.y, 1e-12) << i;
    EXPECT_NEAR(got.z, want.z, 1e-12) << i;
  }
  // Nose up in NED means the forward axis points up in ENU.
  EXPECT_GT(rotate(qe, {1, 0, 0}).z, 0.09);
  // Euler round trip.
  const EulerEnu r = eulerFromQuaternion(quaternionFromEuler({-0.4, 0.7, -2.9}));
  EXPECT_NEAR(r.roll_rad, -0.4, 1e-12);
  EXPECT_NEAR(r.pitch_rad, 0.7, 1e-12);
  EXPECT_NEAR(r.yaw_rad, -2.9, 1e-12);
}

TEST(Link, AttitudeFromAttitudeAndOdometryInEnu) {
  Rig r;
  r.run(1'000'000);
  EXPECT_FALSE(r.link.vehicle().attitude_valid);
  Attitude at;
  at.roll_rad = 0.05f;
  at.pitch_rad = -0.08f;  // nose down
  at.yaw_rad = static_cast<float>(std::numbers::pi);  // facing south
  r.autopilot.send(at);
  r.run(20'000);
  const VehicleState& v = r.link.vehicle();
  ASSERT_TRUE(v.attitude_valid);
  EXPECT_NEAR(v.roll_enu_rad, 0.05, 1e-6);
  EXPECT_NEAR(v.pitch_enu_rad, 0.08, 1e-6);
  EXPECT_NEAR(std::abs(v.yaw_enu_rad), std::numbers::pi / 2, 1e-6);
  EXPECT_LT(v.yaw_enu_rad, 0);  // −π/2: south
  const EulerEnu from_q = eulerFromQuaternion(v.enu_from_flu);
  EXPECT_NEAR(from_q.yaw_rad, v.yaw_enu_rad, 1e-6);
  EXPECT_NEAR(from_q.roll_rad, 0.05, 1e-6);
  const exec::TimeUs t_att = v.attitude_time_us;

  // NaN roll: yaw still taken, attitude left as it was.
  at.roll_rad = NAN;
  at.yaw_rad = 0;
  r.autopilot.send(at);
  r.run(20'000);
  EXPECT_NEAR(v.yaw_enu_rad, std::numbers::pi / 2, 1e-6);
  EXPECT_EQ(v.attitude_time_us, t_att);

  Odometry od;
  od.frame_id = mav::kFrameLocalNed;
  od.child_frame_id = mav::kFrameBodyFrd;
  const QuaternionNed q = nedQuaternionFromEuler(-0.1, 0.15, 0.0);  // left side down, nose up, north
  od.q = {static_cast<float>(2 * q.w), static_cast<float>(2 * q.x), static_cast<float>(2 * q.y),
          static_cast<float>(2 * q.z)};  // not unit: rejected (|q| outside 0.5..1.5)
  r.autopilot.send(od);
  r.run(20'000);
  EXPECT_EQ(v.attitude_time_us, t_att);
  od.q = {static_cast<float>(q.w), static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.z)};
  r.autopilot.send(od);
  r.run(20'000);
  EXPECT_GT(v.attitude_time_us, t_att);
  EXPECT_NEAR(v.roll_enu_rad, -0.1, 1e-6);
  EXPECT_NEAR(v.pitch_enu_rad, -0.15, 1e-6);
  EXPECT_NEAR(v.yaw_enu_rad, std::numbers::pi / 2, 1e-6);
  const double n = std::sqrt(v.enu_from_flu.w * v.enu_from_flu.w + v.enu_from_flu.x * v.enu_from_flu.x +
                             v.enu_from_flu.y * v.enu_from_flu.y + v.enu_from_flu.z * v.enu_from_flu.z);
  EXPECT_NEAR(n, 1.0, 1e-6);
}

// ---- gimbal ----

TEST(Link, PointGimbalSendsDoGimbalManagerPitchyaw) {
  Rig r;
  r.run(1'000'000);
  r.autopilot.ignore_count[mav::kCmdDoGimbalManagerPitchyaw] = 1;  // one retry
  const CommandTicket t = r.link.pointGimbal(-std::numbers::pi / 4, 0.25);
  ASSERT_NE(t, kNoTicket);
  r.run(1'000'000);
  EXPECT_EQ(r.link.outcome(t).result, CommandResult::kAccepted);
  EXPECT_EQ(r.link.outcome(t).attempts, 2);
  const auto sent = r.autopilot.commandsOf(mav::kCmdDoGimbalManagerPitchyaw);
  ASSERT_EQ(sent.size(), 2u);
  for (std::size_t i = 0; i < sent.size(); ++i) {
    const CommandLong& c = sent[i];
    EXPECT_EQ(c.command, 1000);
    EXPECT_EQ(c.confirmation, i);
    EXPECT_EQ(c.target_system, 1);
    EXPECT_EQ(c.target_component, 1);  // the autopilot: PX4's gimbal manager
    EXPECT_FLOAT_EQ(c.params[0], -45.0f);  // pitch, deg, positive up
    EXPECT_NEAR(c.params[1], -0.25 * 180.0 / std::numbers::pi, 1e-4);  // yaw, deg, positive right
    EXPECT_TRUE(std::isnan(c.params[2]));  // pitch rate
    EXPECT_TRUE(std::isnan(c.params[3]));  // yaw rate
    EXPECT_EQ(c.params[4], 0.0f);          // flags: follow the vehicle
    EXPECT_EQ(c.params[5], 0.0f);
    EXPECT_EQ(c.params[6], 0.0f);          // every gimbal device
  }
  // On the wire: params 1..7 as little-endian floats first, then the command id (0x03E8).
  const auto frames = r.autopilot.framesOf(CommandLong::kMsgId);
  const Frame* f = nullptr;
  for (const auto& fr : frames) {
    CommandLong c;
    decode(fr, c);
    if (c.command == mav::kCmdDoGimbalManagerPitchyaw) f = &fr;
  }
  ASSERT_NE(f, nullptr);
  const auto p = f->fullPayload();
  ASSERT_GE(p.size(), 33u);
  EXPECT_EQ(p[28], 0xE8);
  EXPECT_EQ(p[29], 0x03);
  const std::uint8_t minus45[4] = {0x00, 0x00, 0x34, 0xC2};  // −45.0f
  for (int i = 0; i < 4; ++i) EXPECT_EQ(p[i], minus45[i]) << i;
  const std::uint8_t nan_bytes[4] = {0x00, 0x00, 0xC0, 0x7F};  // quiet NaN
  for (int i = 0; i < 4; ++i) EXPECT_EQ(p[8 + i], nan_bytes[i]) << i;
  EXPECT_EQ(r.link.counters().gimbal_commands, 1u);
  EXPECT_EQ(commandName(mav::kCmdDoGimbalManagerPitchyaw), "gimbal_manager_pitchyaw");

  // Default yaw is straight ahead; non-finite angles are refused before they are queued.
  const CommandTicket level = r.link.pointGimbal(0.0);
  r.run(200'000);
  EXPECT_EQ(r.link.outcome(level).result, CommandResult::kAccepted);
  const auto all = r.autopilot.commandsOf(mav::kCmdDoGimbalManagerPitchyaw);
  EXPECT_EQ(all.back().params[1], 0.0f);
  EXPECT_FALSE(std::signbit(all.back().params[1]));
  EXPECT_EQ(r.link.pointGimbal(NAN), kNoTicket);
  EXPECT_EQ(r.link.lastRefusal(), CommandRefusal::kInvalidArgument);
  EXPECT_EQ(r.link.pointGimbal(0.1, INFINITY), kNoTicket);
  EXPECT_EQ(r.link.counters().gimbal_invalid_argument, 2u);
  EXPECT_EQ(r.link.counters().gimbal_commands, 2u);

  // A refusal by the gimbal manager is reported with its result.
  r.autopilot.results[mav::kCmdDoGimbalManagerPitchyaw] = mav::kResultDenied;
  const CommandTicket denied = r.link.pointGimbal(-3.5);
  r.run(200'000);
  EXPECT_EQ(r.link.outcome(denied).result, CommandResult::kRejected);
  EXPECT_EQ(r.link.outcome(denied).mav_result, mav::kResultDenied);
}

TEST(Link, SteadyStateDoesNotAllocate) {
  Rig r;
  r.run(2'000'000);
  r.link.setSetpoint({{0, 0, 2}, {}, 0});
  r.link.setStreaming(true);
  r.stream_hz = 20;
  r.run(2'000'000);
  r.events.record = false;
  // Only the link, not the test's recording fake, is counted.
  const exec::TimeUs end = r.clock.nowUs() + 2'000'000;
  std::size_t allocs = 0;
  while (r.clock.nowUs() < end) {
    r.clock.advanceUs(kFrameUs);
    r.autopilot.now_us = r.clock.nowUs();
    if (r.clock.nowUs() >= r.next_hb_us) {
      r.autopilot.heartbeat();
      r.next_hb_us = r.clock.nowUs() + 1'000'000;
    }
    test::armAllocCounter(true);
    r.link.poll(r.clock.nowUs());
    r.link.streamSetpoint(r.clock.nowUs());
    r.link.arm(false);
    test::armAllocCounter(false);
    allocs += test::allocCount();
    r.autopilot.pump();
  }
  EXPECT_EQ(allocs, 0u);
}

}  // namespace
}  // namespace gatsbi::mavlink

namespace gatsbi::mavlink {
namespace {
TEST(Link, StatusTextReachesThePeerCutTo50Characters) {
  Rig r;
  r.run(500'000);
  ASSERT_TRUE(r.link.sendStatusText(4, "detector: off: unsupported model file version 2 (this build reads version 1)"));
  r.run(100'000);
  const auto frames = r.autopilot.framesOf(StatusText::kMsgId);
  ASSERT_EQ(frames.size(), 1u);
  StatusText m;
  ASSERT_TRUE(decode(frames[0], m));
  EXPECT_EQ(m.severity, 4);
  EXPECT_EQ(m.textView(), std::string_view("detector: off: unsupported model file version 2 (t"));
  EXPECT_TRUE(r.link.sendStatusText(42, "x"));  // severity clamped to debug (7)
  r.run(100'000);
  const auto frames2 = r.autopilot.framesOf(StatusText::kMsgId);
  ASSERT_EQ(frames2.size(), 2u);
  ASSERT_TRUE(decode(frames2[1], m));
  EXPECT_EQ(m.severity, 7);
}
}  // namespace
}  // namespace gatsbi::mavlink
