// The flight autopilot link (drivers/mavlink AutopilotLink) against the emulator: the pair SITL
// runs. Arm, take off, OFFBOARD (refused before the stream runs), fly, picture, land.
#include <gtest/gtest.h>

#include "drivers/mavlink/link.hpp"
#include "drivers/sim/memory_transport.hpp"
#include "tools/sitl/world/autopilot.hpp"

namespace gatsbi::sitl {
namespace {
namespace mav = gatsbi::mavlink;

TEST(LinkIntegration, FlightLinkFliesTheEmulator) {
  sim::PipeByteStreamPair pipe(16384);
  AutopilotConfig ac;
  ac.home_enu_m = Vec3(-10, 4, 0);
  AutopilotEmulator ap(pipe.a(), ac);
  int shots = 0;
  ap.setCameraCallback([&](const CameraTriggerEvent&) { ++shots; });
  mav::LinkConfig lc;
  mav::AutopilotLink link(lc, pipe.b());
  exec::TimeUs now = 0;
  auto run = [&](double seconds, bool stream) {
    for (int i = 0; i < static_cast<int>(seconds * 100 + 0.5); ++i) {
      now += 10'000;
      ap.stepTo(now);
      link.poll(now);
      if (stream && (i % 5 == 0)) link.streamSetpoint(now);
    }
  };
  auto settle = [&](mav::CommandTicket t) {
    for (int i = 0; i < 200 && link.outcome(t).result == mav::CommandResult::kPending; ++i) run(0.01, link.streaming());
    return link.outcome(t).result;
  };
  run(2.0, false);
  ASSERT_TRUE(link.up());
  ASSERT_TRUE(link.vehicle().position_valid);
  EXPECT_NEAR(link.vehicle().pos_enu_m.x, -10.0, 1e-3);  // the link's ENU is the world frame
  EXPECT_NEAR(link.vehicle().pos_enu_m.y, 4.0, 1e-3);
  ASSERT_TRUE(link.vehicle().home_valid);
  EXPECT_EQ(settle(link.arm(true)), mav::CommandResult::kAccepted);
  EXPECT_EQ(settle(link.takeoff(4.0)), mav::CommandResult::kAccepted);  // AMSL from HOME_POSITION
  run(6.0, false);
  EXPECT_NEAR(ap.positionEnu().z(), 4.0, 0.15);
  EXPECT_EQ(link.vehicle().mode, mav::FlightMode::kHold);
  // The link itself refuses OFFBOARD before its stream has run for a second.
  link.setSetpoint({{-10, 4, 4}, {}, 0.0});
  link.setStreaming(true);
  EXPECT_EQ(link.requestMode(mav::FlightMode::kGuided), mav::kNoTicket);
  run(1.2, true);
  EXPECT_EQ(settle(link.requestMode(mav::FlightMode::kGuided)), mav::CommandResult::kAccepted);
  link.setSetpoint({{5, -3, 7}, {}, 0.5});
  run(12.0, true);
  EXPECT_EQ(link.vehicle().mode, mav::FlightMode::kGuided);
  EXPECT_LT((ap.positionEnu() - Vec3(5, -3, 7)).norm(), 0.1);
  EXPECT_NEAR(link.vehicle().yaw_enu_rad, 0.5, 0.03);
  EXPECT_NEAR(link.vehicle().pos_enu_m.z, 7.0, 0.1);
  EXPECT_EQ(settle(link.triggerCamera()), mav::CommandResult::kAccepted);
  EXPECT_EQ(shots, 1);
  link.setStreaming(false);
  EXPECT_EQ(settle(link.land()), mav::CommandResult::kAccepted);
  run(15.0, false);
  EXPECT_FALSE(ap.armed());
  EXPECT_FALSE(link.vehicle().armed);
  EXPECT_EQ(link.vehicle().landed_state, mav::mav::kLandedStateOnGround);
  EXPECT_EQ(ap.counters().bytes_dropped, 0u);
  EXPECT_EQ(link.parserStats().crc_fail, 0u);
}

}  // namespace
}  // namespace gatsbi::sitl
