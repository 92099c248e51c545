#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/link.hpp"
#include "drivers/mavlink/messages.hpp"
#include "drivers/mavlink/parser.hpp"
#include "drivers/sim/memory_transport.hpp"
#include "tools/sitl/world/autopilot.hpp"

namespace gatsbi::sitl {
namespace {
using namespace gatsbi::mavlink;

constexpr std::uint16_t kArm = 400, kTakeoff = 22, kSetMode = 176, kLand = 21, kRtl = 20, kInterval = 511,
                        kImageStart = 2000, kDigicam = 203;
constexpr std::uint8_t kAccepted = 0, kTemporarilyRejected = 1, kDenied = 2, kUnsupported = 3;

// A scripted companion computer: real MAVLink bytes through a memory pipe.
class Client final : public FrameSink {
 public:
  explicit Client(exec::ByteStream& io) : io_(io) {}
  void onFrame(const Frame& f) override {
    ++count[f.msgid];
    if (f.msgid == Heartbeat::kMsgId) decode(f, heartbeat);
    if (f.msgid == CommandAck::kMsgId) {
      CommandAck a;
      decode(f, a);
      acks.push_back(a);
    }
    if (f.msgid == LocalPositionNed::kMsgId) decode(f, local);
    if (f.msgid == ExtendedSysState::kMsgId) decode(f, ext);
    if (f.msgid == CameraTrigger::kMsgId) decode(f, trigger);
    if (f.msgid == HomePosition::kMsgId) decode(f, home);
    if (f.msgid == Odometry::kMsgId) decode(f, odom);
    if (f.msgid == Attitude::kMsgId) decode(f, att);
  }
  void poll() {
    std::array<std::uint8_t, 1024> buf{};
    for (;;) {
      const exec::IoResult r = io_.read(buf);
      if (r.status != exec::IoStatus::kOk || r.bytes == 0) break;
      parser_.feed(std::span<const std::uint8_t>(buf.data(), r.bytes), *this);
    }
  }
  template <class M>
  void send(const M& m) {
    std::array<std::uint8_t, kMaxFrameLen> frame{};
    const std::size_t n = enc_.encode(m, frame);
    ASSERT_GT(n, 0u);
    ASSERT_EQ(io_.write(std::span<const std::uint8_t>(frame.data(), n)).bytes, n);
  }
  void command(std::uint16_t cmd, std::array<float, 7> p) {
    CommandLong c;
    c.target_system = 1;
    c.target_component = 1;
    c.command = cmd;
    c.params = p;
    send(c);
  }
  void setpointEnu(const Vec3& p, double yaw_enu, const Vec3* v = nullptr) {
    SetPositionTargetLocalNed s;
    s.target_system = 1;
    s.target_component = 1;
    s.coordinate_frame = 1;
    s.type_mask = v ? 0x09C0 : 0x09F8;
    s.x_m = static_cast<float>(p.y());
    s.y_m = static_cast<float>(p.x());
    s.z_m = static_cast<float>(-p.z());
    if (v) {
      s.vx_m_s = static_cast<float>(v->y());
      s.vy_m_s = static_cast<float>(v->x());
      s.vz_m_s = static_cast<float>(-v->z());
    }
    s.yaw_rad = static_cast<float>(std::numbers::pi / 2 - yaw_enu);
    send(s);
  }
  std::map<std::uint32_t, int> count;
  Heartbeat heartbeat;
  std::vector<CommandAck> acks;
  LocalPositionNed local;
  ExtendedSysState ext;
  CameraTrigger trigger;
  HomePosition home;
  Odometry odom;
  Attitude att;

 private:
  exec::ByteStream& io_;
  FrameEncoder enc_{1, 191};  // the onboard computer's component
  Parser parser_;
};

struct Rig {
  Rig() : pipe(16384), client(pipe.b()) {
    AutopilotConfig cfg;
    cfg.home_enu_m = Vec3(3, -4, 1.0);  // ground at 1 m
    ap = std::make_unique<AutopilotEmulator>(pipe.a(), cfg);
  }
  // Steps 10 ms at a time; streams the setpoint at 20 Hz while `streaming`.
  void run(double seconds) {
    const int steps = static_cast<int>(seconds * 100 + 0.5);
    for (int i = 0; i < steps; ++i) {
      if (streaming && (tick++ % 5 == 0)) client.setpointEnu(target, target_yaw);
      ap->step(10'000);
      client.poll();
    }
  }
  // Arm, stream toward `to` for 1.2 s (PX4 wants the stream before OFFBOARD), switch to OFFBOARD
  // and fly for settle_s.
  void armIntoOffboard(const Vec3& to, double settle_s) {
    client.command(kArm, {1, 0, 0, 0, 0, 0, 0});
    target = to;
    streaming = true;
    run(1.2);
    client.command(kSetMode, {1, 6, 0, 0, 0, 0, 0});
    run(settle_s);
  }
  std::uint8_t lastAck(std::uint16_t cmd) const {
    for (auto it = client.acks.rbegin(); it != client.acks.rend(); ++it)
      if (it->command == cmd) return it->result;
    return 255;
  }
  std::uint8_t mainMode() const { return static_cast<std::uint8_t>(client.heartbeat.custom_mode >> 16); }
  std::uint8_t subMode() const { return static_cast<std::uint8_t>(client.heartbeat.custom_mode >> 24); }

  sim::PipeByteStreamPair pipe;
  Client client;
  std::unique_ptr<AutopilotEmulator> ap;
  bool streaming = false;
  Vec3 target = Vec3::Zero();
  double target_yaw = 0;
  int tick = 0;
};

TEST(Autopilot, ArmTakeoffOffboardFlyLand) {
  Rig rig;
  std::vector<CameraTriggerEvent> shots;
  rig.ap->setCameraCallback([&](const CameraTriggerEvent& e) { shots.push_back(e); });
  rig.run(1.5);
  ASSERT_GE(rig.client.count[Heartbeat::kMsgId], 1);
  EXPECT_EQ(rig.client.heartbeat.autopilot, 12);  // PX4
  EXPECT_EQ(rig.client.heartbeat.base_mode & 128, 0);
  EXPECT_EQ(rig.client.ext.landed_state, 1);
  EXPECT_GE(rig.client.count[HomePosition::kMsgId], 1);
  EXPECT_FLOAT_EQ(rig.client.home.x_m, -4.0f);  // NED of ENU (3, −4, 1)
  EXPECT_FLOAT_EQ(rig.client.home.y_m, 3.0f);
  EXPECT_FLOAT_EQ(rig.client.home.z_m, -1.0f);

  // Takeoff before arming is denied; arm, then take off to 2.5 m (PX4's default).
  rig.client.command(kTakeoff, {0, 0, 0, NAN, NAN, NAN, NAN});
  rig.run(0.1);
  EXPECT_EQ(rig.lastAck(kTakeoff), kDenied);
  rig.client.command(kArm, {1, 0, 0, 0, 0, 0, 0});
  rig.run(0.1);
  EXPECT_EQ(rig.lastAck(kArm), kAccepted);
  EXPECT_TRUE(rig.ap->armed());
  rig.client.command(kTakeoff, {0, 0, 0, NAN, NAN, NAN, NAN});
  rig.run(0.5);
  EXPECT_EQ(rig.lastAck(kTakeoff), kAccepted);
  EXPECT_EQ(rig.ap->mode(), Px4Mode::kTakeoff);
  EXPECT_EQ(rig.client.ext.landed_state, 3);
  rig.run(0.6);  // the next 1 Hz heartbeat says AUTO.TAKEOFF
  EXPECT_EQ(rig.mainMode(), 4);
  EXPECT_EQ(rig.subMode(), 2);
  rig.run(5.0);
  EXPECT_NEAR(rig.ap->positionEnu().z(), 3.5, 0.15);
  EXPECT_EQ(rig.subMode(), 3);  // AUTO.LOITER after takeoff
  EXPECT_EQ(rig.client.ext.landed_state, 2);

  // OFFBOARD is refused until setpoints have streamed for a second.
  rig.client.command(kSetMode, {1, 6, 0, 0, 0, 0, 0});
  rig.run(0.1);
  EXPECT_EQ(rig.lastAck(kSetMode), kTemporarilyRejected);
  rig.target = rig.ap->positionEnu();
  rig.streaming = true;
  rig.run(0.5);
  rig.client.command(kSetMode, {1, 6, 0, 0, 0, 0, 0});
  rig.run(0.1);
  EXPECT_EQ(rig.lastAck(kSetMode), kTemporarilyRejected);
  rig.run(0.6);
  rig.client.command(kSetMode, {1, 6, 0, 0, 0, 0, 0});
  rig.run(0.1);
  EXPECT_EQ(rig.lastAck(kSetMode), kAccepted);
  EXPECT_EQ(rig.ap->mode(), Px4Mode::kOffboard);

  // Fly to a setpoint with a yaw; the vehicle respects its speed limit.
  rig.target = Vec3(15, 6, 9);
  rig.target_yaw = 1.0;
  double max_speed = 0;
  for (int i = 0; i < 150; ++i) {
    rig.run(0.1);
    max_speed = std::max(max_speed, rig.ap->velocityEnu().head<2>().norm());
  }
  EXPECT_LT((rig.ap->positionEnu() - rig.target).norm(), 0.1);
  EXPECT_NEAR(rig.ap->yawEnu(), 1.0, 0.02);
  EXPECT_EQ(rig.mainMode(), 6);  // heartbeat: OFFBOARD
  EXPECT_LE(max_speed, 5.0 * 1.01);  // the limit is on the command; the attitude lag overshoots it a little
  EXPECT_GT(max_speed, 4.0);
  // LOCAL_POSITION_NED reports the truth in NED.
  EXPECT_NEAR(rig.client.local.x_m, rig.ap->positionEnu().y(), 0.05);
  EXPECT_NEAR(rig.client.local.y_m, rig.ap->positionEnu().x(), 0.05);
  EXPECT_NEAR(rig.client.local.z_m, -rig.ap->positionEnu().z(), 0.05);
  EXPECT_GT(rig.client.count[Odometry::kMsgId], 100);
  EXPECT_GT(rig.client.count[Attitude::kMsgId], 100);
  EXPECT_GT(rig.client.count[SysStatus::kMsgId], 5);
  EXPECT_GT(rig.client.count[BatteryStatus::kMsgId], 5);
  EXPECT_NEAR(rig.client.odom.q[0] * rig.client.odom.q[0] + rig.client.odom.q[3] * rig.client.odom.q[3], 1.0, 0.02);

  // Pictures: IMAGE_START_CAPTURE for one image and DO_DIGICAM_CONTROL.
  rig.client.command(kImageStart, {0, 0, 1, 1, 0, 0, 0});
  rig.run(0.1);
  rig.client.command(kDigicam, {0, 0, 0, 0, 1, 0, 0});
  rig.run(0.1);
  EXPECT_EQ(rig.lastAck(kImageStart), kAccepted);
  ASSERT_EQ(shots.size(), 2u);
  EXPECT_EQ(rig.client.count[CameraTrigger::kMsgId], 2);
  EXPECT_EQ(rig.client.trigger.seq, 1u);
  EXPECT_LT((shots[0].position_enu_m - rig.target).norm(), 0.1);

  // Land: descends, lands, disarms by itself.
  rig.streaming = false;
  rig.client.command(kLand, {0, 0, 0, NAN, NAN, NAN, NAN});
  rig.run(0.2);
  EXPECT_EQ(rig.lastAck(kLand), kAccepted);
  EXPECT_EQ(rig.ap->mode(), Px4Mode::kLand);
  rig.run(1.0);
  EXPECT_EQ(rig.subMode(), 6);
  rig.run(16.0);
  EXPECT_NEAR(rig.ap->positionEnu().z(), 1.0, 1e-9);
  EXPECT_FALSE(rig.ap->armed());
  EXPECT_EQ(rig.client.ext.landed_state, 1);
  EXPECT_EQ(rig.ap->counters().offboard_failsafes, 0u);
}

TEST(Autopilot, OffboardLossFailsafeHolds) {
  Rig rig;
  rig.armIntoOffboard(Vec3(3, -4, 6), 4.0);
  ASSERT_EQ(rig.ap->mode(), Px4Mode::kOffboard);
  rig.streaming = false;
  rig.run(0.4);
  EXPECT_EQ(rig.ap->mode(), Px4Mode::kOffboard);
  rig.run(0.3);
  EXPECT_EQ(rig.ap->mode(), Px4Mode::kHold);
  EXPECT_EQ(rig.ap->counters().offboard_failsafes, 1u);
  const Vec3 held = rig.ap->positionEnu();
  rig.run(3.0);
  EXPECT_LT((rig.ap->positionEnu() - held).norm(), 0.5);
  EXPECT_EQ(rig.mainMode(), 4);
  EXPECT_EQ(rig.subMode(), 3);
}

TEST(Autopilot, RtlIntervalsUnknownCommandsAndDisarmRules) {
  Rig rig;
  rig.client.command(kArm, {1, 0, 0, 0, 0, 0, 0});
  rig.client.command(kTakeoff, {0, 0, 0, NAN, NAN, NAN, 488.0f + 6.0f});  // AMSL: 6 m above home
  rig.run(8.0);
  EXPECT_NEAR(rig.ap->positionEnu().z(), 7.0, 0.15);
  // Disarming in the air is denied unless forced.
  rig.client.command(kArm, {0, 0, 0, 0, 0, 0, 0});
  rig.run(0.1);
  EXPECT_EQ(rig.lastAck(kArm), kDenied);
  EXPECT_TRUE(rig.ap->armed());
  // Message rates: LOCAL_POSITION_NED at 5 Hz.
  rig.client.command(kInterval, {32, 200'000, 0, 0, 0, 0, 0});
  rig.run(0.1);
  EXPECT_EQ(rig.lastAck(kInterval), kAccepted);
  const int before = rig.client.count[LocalPositionNed::kMsgId];
  rig.run(2.0);
  EXPECT_NEAR(rig.client.count[LocalPositionNed::kMsgId] - before, 10, 1);
  rig.client.command(kInterval, {9999, 1000, 0, 0, 0, 0, 0});
  rig.client.command(31000, {0, 0, 0, 0, 0, 0, 0});
  rig.run(0.1);
  EXPECT_EQ(rig.lastAck(kInterval), kUnsupported);
  EXPECT_EQ(rig.lastAck(31000), kUnsupported);
  // RTL: climbs to 30 m above home, comes home, lands.
  rig.client.command(kRtl, {0, 0, 0, 0, 0, 0, 0});
  double top = 0;
  for (int i = 0; i < 600; ++i) {
    rig.run(0.1);
    top = std::max(top, rig.ap->positionEnu().z());
    if (!rig.ap->armed()) break;
  }
  EXPECT_NEAR(top, 31.0, 0.3);
  EXPECT_FALSE(rig.ap->armed());
  EXPECT_LT((rig.ap->positionEnu() - Vec3(3, -4, 1)).norm(), 0.4);
}

TEST(Autopilot, GimbalPitchSlewsClampsAndStampsPictures) {
  constexpr std::uint16_t kGimbal = 1000;
  constexpr double kDeg = std::numbers::pi / 180.0;
  Rig rig;
  std::vector<CameraTriggerEvent> shots;
  rig.ap->setCameraCallback([&](const CameraTriggerEvent& e) { shots.push_back(e); });
  rig.run(0.5);
  EXPECT_EQ(rig.ap->gimbalPitchRad(), 0.0);  // starts level
  // −60° down: accepted, reached at 1.5 rad/s in 0.70 s, not before.
  rig.client.command(kGimbal, {-60.0f, 0, NAN, NAN, 0, 0, 0});
  rig.run(0.01);  // read at the start of this step, slewed over it
  EXPECT_EQ(rig.lastAck(kGimbal), kAccepted);
  EXPECT_NEAR(rig.ap->gimbalTargetPitchRad(), -60 * kDeg, 1e-6);
  EXPECT_NEAR(rig.ap->gimbalPitchRad(), -1.5 * 0.01, 1e-9);
  rig.run(0.49);
  EXPECT_NEAR(rig.ap->gimbalPitchRad(), -1.5 * 0.5, 1e-9);
  // A picture mid-slew carries the pitch of that instant.
  rig.client.command(kDigicam, {0, 0, 0, 0, 1, 0, 0});
  rig.run(0.01);
  ASSERT_EQ(shots.size(), 1u);
  EXPECT_NEAR(shots[0].gimbal_pitch_rad, -0.75, 1e-9);
  rig.run(0.3);
  EXPECT_NEAR(rig.ap->gimbalPitchRad(), -60 * kDeg, 1e-9);
  rig.client.command(kImageStart, {0, 0, 1, 1, 0, 0, 0});
  rig.run(0.01);
  ASSERT_EQ(shots.size(), 2u);
  EXPECT_NEAR(shots[1].gimbal_pitch_rad, -60 * kDeg, 1e-6);

  // Beyond the mechanical range (−90..+90° by default): accepted and clamped.
  rig.client.command(kGimbal, {-170.0f, 0, NAN, NAN, 0, 0, 0});
  rig.run(1.0);
  EXPECT_EQ(rig.lastAck(kGimbal), kAccepted);
  EXPECT_NEAR(rig.ap->gimbalPitchRad(), -std::numbers::pi / 2, 1e-9);
  // NaN, beyond MAVLink's −180..180°, or another gimbal device: denied, nothing moves.
  const std::size_t acks = rig.client.acks.size();
  rig.client.command(kGimbal, {NAN, 0, NAN, NAN, 0, 0, 0});
  rig.client.command(kGimbal, {200.0f, 0, NAN, NAN, 0, 0, 0});
  rig.client.command(kGimbal, {-10.0f, 0, NAN, NAN, 0, 0, 7});
  rig.run(0.5);
  ASSERT_EQ(rig.client.acks.size(), acks + 3);
  for (std::size_t i = acks; i < acks + 3; ++i) {
    EXPECT_EQ(rig.client.acks[i].command, kGimbal);
    EXPECT_EQ(rig.client.acks[i].result, kDenied) << i;
  }
  EXPECT_NEAR(rig.ap->gimbalPitchRad(), -std::numbers::pi / 2, 1e-9);
  EXPECT_EQ(rig.ap->counters().gimbal_commands, 2u);
  // Straight ahead again, addressed to MAV_COMP_ID_GIMBAL.
  rig.client.command(kGimbal, {0.0f, 15.0f, NAN, NAN, 0, 0, 154});
  rig.run(1.1);
  EXPECT_EQ(rig.lastAck(kGimbal), kAccepted);
  EXPECT_EQ(rig.ap->gimbalPitchRad(), 0.0);
}

TEST(Autopilot, GimbalLimitsAndRateFromTheConfig) {
  sim::PipeByteStreamPair pipe(16384);
  Client client(pipe.b());
  AutopilotConfig cfg;
  cfg.gimbal_pitch_min_rad = -1.0;
  cfg.gimbal_pitch_max_rad = 0.2;
  cfg.gimbal_rate_rad_s = 0.5;
  AutopilotEmulator ap(pipe.a(), cfg);
  client.command(1000, {45.0f, 0, NAN, NAN, 0, 0, 0});
  ap.step(10'000);
  EXPECT_DOUBLE_EQ(ap.gimbalTargetPitchRad(), 0.2);
  ap.step(390'000);
  EXPECT_NEAR(ap.gimbalPitchRad(), 0.2, 1e-12);  // 0.4 s × 0.5 rad/s = 0.2
  client.command(1000, {-90.0f, 0, NAN, NAN, 0, 0, 0});
  ap.step(1'000'000);
  EXPECT_NEAR(ap.gimbalPitchRad(), 0.2 - 0.5, 1e-12);
  ap.step(10'000'000);
  EXPECT_NEAR(ap.gimbalPitchRad(), -1.0, 1e-12);
}

// ATTITUDE and ODOMETRY carry the truth attitude (ap.enuFromBody()), in NED / FRD.
TEST(Autopilot, AttitudeAndOdometryCarryTheTrueTilt) {
  Rig rig;
  // Both at 100 Hz, so that each 10 ms step ends with a fresh pair.
  rig.client.command(kInterval, {30, 10'000, 0, 0, 0, 0, 0});
  rig.client.command(kInterval, {331, 10'000, 0, 0, 0, 0, 0});
  rig.target_yaw = 0.7;
  rig.armIntoOffboard(Vec3(3, -4, 6), 3.0);
  rig.target = Vec3(20, 5, 6);  // accelerate hard: a visible tilt
  bool saw_tilt = false;
  for (int i = 0; i < 20; ++i) {
    rig.run(0.1);
    // Streams go out after the last sub-step of a step: the last ones read are of "now".
    const Eigen::Quaterniond truth = rig.ap->enuFromBody();
    const mavlink::QuaternionEnu from_odom = mavlink::enuFromFluQuaternion(
        {rig.client.odom.q[0], rig.client.odom.q[1], rig.client.odom.q[2], rig.client.odom.q[3]});
    const mavlink::QuaternionEnu from_att =
        mavlink::enuFromFluEulerNed(rig.client.att.roll_rad, rig.client.att.pitch_rad, rig.client.att.yaw_rad);
    for (const auto& q : {from_odom, from_att}) {
      const Eigen::Quaterniond got(q.w, q.x, q.y, q.z);
      EXPECT_LT(got.normalized().angularDistance(truth), 1e-5) << i;
    }
    const double tilt = std::acos(std::clamp((truth * Vec3::UnitZ()).z(), -1.0, 1.0));
    if (tilt > 0.1) saw_tilt = true;
  }
  EXPECT_TRUE(saw_tilt);
}

// The attitude follows its command with the airframe's lag: a setpoint that jumps 10 m (full
// acceleration at once) or a 90 degree yaw turns the vehicle smoothly, never by more than the lag
// allows in one 10 ms step; without the lag the tilt stepped by the whole 22 degrees at once.
TEST(Autopilot, AttitudeRespondsWithTheAirframeLag) {
  Rig rig;
  rig.armIntoOffboard(Vec3(3, -4, 6), 6.0);  // settled at the target
  const MultirotorLimits limits;
  ASSERT_GT(limits.tilt_time_constant_s, 0.0);
  // Tilt change in 10 ms, about: the full tilt (atan(max accel / g)) times 1 - exp(-dt / tau);
  // twice that bounds it (the vertical acceleration changes the tilt too).
  const double full_tilt = std::atan(limits.max_accel_m_s2 / 9.80665);
  const double max_step = 2.0 * full_tilt * (1.0 - std::exp(-0.01 / limits.tilt_time_constant_s));
  rig.target = Vec3(13, -4, 6);
  rig.target_yaw = std::numbers::pi / 2;
  Eigen::Quaterniond prev = rig.ap->enuFromBody();
  double largest_step = 0, largest_tilt = 0;
  for (int i = 0; i < 300; ++i) {
    rig.run(0.01);
    const Eigen::Quaterniond now = rig.ap->enuFromBody();
    // Tilt only: remove the yaw, which turns at up to max_yaw_rate_rad_s.
    const double tilt_now = std::acos(std::clamp((now * Vec3::UnitZ()).z(), -1.0, 1.0));
    const double tilt_prev = std::acos(std::clamp((prev * Vec3::UnitZ()).z(), -1.0, 1.0));
    largest_step = std::max(largest_step, std::abs(tilt_now - tilt_prev));
    largest_tilt = std::max(largest_tilt, tilt_now);
    EXPECT_LE(now.angularDistance(prev), max_step + limits.max_yaw_rate_rad_s * 0.01 + 1e-9) << i;
    prev = now;
  }
  EXPECT_LE(largest_step, max_step + 1e-9);
  EXPECT_GT(largest_tilt, 0.5 * full_tilt);  // it did tilt hard
  EXPECT_LT(largest_step, 0.2 * full_tilt);  // but not at once
}

TEST(Autopilot, Deterministic) {
  auto trace = [] {
    Rig rig;
    rig.armIntoOffboard(Vec3(10, 2, 5), 5.0);
    return rig.ap->positionEnu();
  };
  EXPECT_EQ(trace(), trace());
}

}  // namespace
}  // namespace gatsbi::sitl
