// The mission executive (firmware/waypoint_mission) flying legs from a LegSource against the
// autopilot emulator over the real link: a source that finds the rest of its leg blocked in
// flight (LegSource::legBlocked) gets the vehicle stopped where it is and onLegAborted().
#include <gtest/gtest.h>

#include "drivers/mavlink/link.hpp"
#include "drivers/sim/memory_transport.hpp"
#include "firmware/waypoint_mission.hpp"
#include "tools/sitl/world/autopilot.hpp"

namespace gatsbi::sitl {
namespace {
namespace mav = gatsbi::mavlink;

// One straight 20 m leg along +x from where the vehicle is; blocked once the vehicle is 4 m along
// it (when `block`); after that (or after the leg) nothing is left. With `turn` the leg is done
// only once the vehicle faces its stop's heading (east); with legs_ = n it hands n legs, there and
// back.
class StraightLegSource final : public mission::LegSource {
 public:
  explicit StraightLegSource(bool block, Eigen::Vector3d along_m = Eigen::Vector3d(20.0, 0.0, 0.0)) : block_(block), along_m_(along_m) {}
  void observe(const mission::VehicleView& v) override { here_ = v.position_enu_m; }
  mission::LegRequest nextLeg(const mission::VehicleView& v, mission::Leg& out) override {
    if (handed_n_ >= legs_) return mission::LegRequest::kFinished;
    start_ = v.position_enu_m;
    out.point_count = 0;
    out.push(start_);
    out.push(start_ + (handed_n_++ % 2 == 0 ? along_m_ : Eigen::Vector3d(-along_m_)));
    out.stop = mission::Stop{};
    out.stop.position_enu_m = out.points_enu_m[1];
    out.stop.capture = false;
    out.stop.turn = turn_;
    return mission::LegRequest::kLeg;
  }
  void onCapture(const mission::CaptureReport&) override {}
  void onLegAborted(const mission::VehicleView& v) override {
    ++aborts_;
    aborted_at_ = v.position_enu_m;
  }
  bool legBlocked() const override { return block_ && aborts_ == 0 && handed_n_ > 0 && here_.x() - start_.x() >= 4.0; }

  bool turn_ = false;
  int legs_ = 1;
  int handed_n_ = 0;
  int aborts_ = 0;
  Eigen::Vector3d start_ = Eigen::Vector3d::Zero(), here_ = Eigen::Vector3d::Zero(), aborted_at_ = Eigen::Vector3d::Zero();

 private:
  bool block_;
  Eigen::Vector3d along_m_;
};

// What a flight ended with.
struct End {
  firmware::MissionPhase phase = firmware::MissionPhase::kIdle;
  std::uint64_t legs_blocked = 0;
  std::uint64_t touchdowns = 0;
  bool armed = true;
  Px4Mode mode = Px4Mode::kOffboard;
};

// Steps the emulator, the link and the mission (2 m/s, 1 m/s^2, the leg source's legs) until the
// mission is done or aborted, or 120 s pass; `each(ap, link, mission)` runs every step.
template <class Each>
End flyUntilEnd(StraightLegSource& source, Each each, double transit_yaw_rate_rad_s = 0.0) {
  sim::PipeByteStreamPair pipe(16384);
  AutopilotConfig ac;
  AutopilotEmulator ap(pipe.a(), ac);
  mav::LinkConfig lc;
  mav::AutopilotLink link(lc, pipe.b());
  firmware::MissionConfig mc;
  mc.legs = &source;
  mc.max_speed_m_s = 2.0;
  mc.max_accel_m_s2 = 1.0;
  mc.transit_yaw_rate_rad_s = transit_yaw_rate_rad_s;
  firmware::WaypointMission mission(mc, link, nullptr, false);
  exec::TimeUs now = 0;
  for (int i = 0; i < 100 * 120 && mission.phase() != firmware::MissionPhase::kDone && mission.phase() != firmware::MissionPhase::kAborted;
       ++i) {
    now += 10'000;
    ap.stepTo(now);
    link.poll(now);
    if (i % 5 == 0) link.streamSetpoint(now);
    if (i % 2 == 0) mission.step(now);
    each(ap, link, mission);
  }
  return End{mission.phase(), mission.counters().legs_blocked, mission.counters().touchdowns, ap.armed(), ap.mode()};
}

struct Flight {
  int aborts = 0;
  std::uint64_t legs_blocked = 0;
  double aborted_along_m = 0.0;   // how far along the leg the vehicle was when it stopped
  double furthest_along_m = 0.0;  // how far it got
};

Flight flyTheLeg(bool block) {
  StraightLegSource source(block);
  Flight f;
  const End end = flyUntilEnd(source, [&](AutopilotEmulator& ap, mav::AutopilotLink&, firmware::WaypointMission&) {
    if (source.start_.z() > 0.0) f.furthest_along_m = std::max(f.furthest_along_m, ap.positionEnu().x() - source.start_.x());
  });
  EXPECT_EQ(end.phase, firmware::MissionPhase::kDone) << "the vehicle lands after the leg";
  f.aborts = source.aborts_;
  f.legs_blocked = end.legs_blocked;
  f.aborted_along_m = source.aborted_at_.x() - source.start_.x();
  return f;
}

TEST(MissionExecutive, StopsWhereItIsWhenTheSourceFindsTheLegBlocked) {
  const Flight blocked = flyTheLeg(true);
  EXPECT_EQ(blocked.aborts, 1);
  EXPECT_EQ(blocked.legs_blocked, 1u);
  EXPECT_NEAR(blocked.aborted_along_m, 4.0, 0.5);
  // It stopped within 2 m (the autopilot brakes at its own limits; measured: 1.0 m), with 16 m
  // of the leg still ahead.
  EXPECT_LT(blocked.furthest_along_m, 4.0 + 2.0);
  const Flight clear = flyTheLeg(false);
  EXPECT_EQ(clear.aborts, 0);
  EXPECT_EQ(clear.legs_blocked, 0u);
  EXPECT_GT(clear.furthest_along_m, 19.5);
}

TEST(MissionExecutive, LandsWhereItTouchedDownInFlightAndEndsAborted) {
  // A leg straight down to the ground (as a retreat down the take-off climb once did): the
  // autopilot follows it and says on_ground. Flying on would take off again from there; the
  // executive lands instead, tells the source the leg was aborted, and ends aborted, not done.
  StraightLegSource source(false, Eigen::Vector3d(0.0, 0.0, -10.0));
  const End end = flyUntilEnd(source, [](AutopilotEmulator&, mav::AutopilotLink&, firmware::WaypointMission&) {});
  EXPECT_EQ(end.phase, firmware::MissionPhase::kAborted);
  EXPECT_EQ(end.touchdowns, 1u);
  EXPECT_EQ(source.aborts_, 1);
  EXPECT_FALSE(end.armed);
  EXPECT_EQ(end.mode, Px4Mode::kHold) << "landed (LAND), disarmed, back to hold";
}

TEST(MissionExecutive, EndsTheMissionWhenTheVehicleIsDisarmedInFlight) {
  // Forced disarm (MAV_CMD_COMPONENT_ARM_DISARM with 21196) 10 m up the leg: nothing the
  // executive asks for will fly any more. It ends aborted as soon as the heartbeat says so, before
  // the fall ends (not as a touchdown).
  StraightLegSource source(false, Eigen::Vector3d(20.0, 0.0, 20.0));
  bool sent = false;
  firmware::MissionPhase at_disarm = firmware::MissionPhase::kIdle;
  const End end = flyUntilEnd(source, [&](AutopilotEmulator& ap, mav::AutopilotLink& link, firmware::WaypointMission& mission) {
    if (!sent && source.start_.z() > 0.0 && ap.positionEnu().z() - source.start_.z() >= 10.0) {
      sent = link.sendCommand(400, {0.0f, 21196.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f}) != mav::kNoTicket;
    }
    if (sent && at_disarm == firmware::MissionPhase::kIdle && !ap.armed()) at_disarm = mission.phase();
  });
  ASSERT_TRUE(sent);
  EXPECT_EQ(at_disarm, firmware::MissionPhase::kFly);
  EXPECT_EQ(end.phase, firmware::MissionPhase::kAborted);
  EXPECT_EQ(end.touchdowns, 0u);
}

// The heading the vehicle held over a 20 m leg flown with a transit turn, and on arrival.
struct Headings {
  double widest_rad = 0.0;   // largest |heading| while 1-19 m along (the stop's heading is 0)
  double arrival_rad = 0.0;  // |heading| when the leg was done
  bool done = false;
};

Headings headingsOverTheLeg(double transit_yaw_rate_rad_s) {
  StraightLegSource source(false);
  source.turn_ = true;
  Headings h;
  std::uint64_t completed = 0;
  const End end = flyUntilEnd(
      source,
      [&](AutopilotEmulator& ap, mav::AutopilotLink&, firmware::WaypointMission& m) {
        const double along = ap.positionEnu().x() - source.start_.x();
        if (source.start_.z() > 0.0 && along > 1.0 && along < 19.0) h.widest_rad = std::max(h.widest_rad, std::fabs(ap.yawEnu()));
        if (m.counters().legs_completed > completed) {
          completed = m.counters().legs_completed;
          h.arrival_rad = std::fabs(ap.yawEnu());
          h.done = true;
        }
      },
      transit_yaw_rate_rad_s);
  EXPECT_EQ(end.phase, firmware::MissionPhase::kDone);
  return h;
}

TEST(MissionExecutive, TurnsRoundWhileItFliesALegAndFacesTheStopOnArrival) {
  // Held: east all the way (the emulator's yaw is ENU, east 0).
  const Headings held = headingsOverTheLeg(0.0);
  ASSERT_TRUE(held.done);
  EXPECT_LT(held.widest_rad, 0.05);
  // 1 rad/s over a leg of about 12 s: a whole turn, so every heading, and east again at the stop
  // (within the executive's default heading tolerance, 0.035 rad).
  const Headings turning = headingsOverTheLeg(1.0);
  ASSERT_TRUE(turning.done);
  EXPECT_GT(turning.widest_rad, 3.0);
  EXPECT_LT(turning.arrival_rad, 0.035);
}

TEST(MissionExecutive, TurnsTheOtherWayOnTheNextLeg) {
  // Two 3 m legs, there and back (about 3.5 s each: out and back, up to 1.7 rad at 1 rad/s). The
  // first turns left (the heading grows), the second right, so that a tilted LiDAR's raised side
  // sweeps both sides of the heading.
  StraightLegSource source(false, Eigen::Vector3d(3.0, 0.0, 0.0));
  source.turn_ = true;
  source.legs_ = 2;
  double most[2] = {-10.0, -10.0}, least[2] = {10.0, 10.0};
  const End end = flyUntilEnd(
      source,
      [&](AutopilotEmulator& ap, mav::AutopilotLink&, firmware::WaypointMission& m) {
        if (source.handed_n_ == 0 || m.phase() != firmware::MissionPhase::kFly) return;
        const int leg = source.handed_n_ - 1;
        most[leg] = std::max(most[leg], ap.yawEnu());
        least[leg] = std::min(least[leg], ap.yawEnu());
      },
      1.0);
  EXPECT_EQ(end.phase, firmware::MissionPhase::kDone);
  EXPECT_GT(most[0], 1.0);
  EXPECT_GT(least[0], -0.05);
  EXPECT_LT(least[1], -1.0);
  EXPECT_LT(most[1], 0.05);
}

}  // namespace
}  // namespace gatsbi::sitl
