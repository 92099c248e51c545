#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <set>

#include "drivers/vlp16/decoder.hpp"
#include "tools/sitl/world/lidar.hpp"
#include "tools/sitl/world/scenes.hpp"

namespace gatsbi::sitl {
namespace {

const Scene& archBridge() {
  static const Scene scene = [] {
    auto s = buildScene("arch_bridge");
    EXPECT_TRUE(s) << s.error();
    return std::move(s.value());
  }();
  return scene;
}

SensorPose tiltedPose(const Vec3& p) {
  SensorPose pose;
  pose.position_enu_m = p;
  pose.enu_from_sensor = (Eigen::AngleAxisd(0.7, Vec3::UnitZ()) * Eigen::AngleAxisd(0.15, Vec3::UnitX())).toRotationMatrix();
  return pose;
}

// Decodes every packet with the flight decoder and checks each point lies on the mesh where the
// emulator said, with the label it gave.
void checkPackets(const World& world, const SensorTrajectory& traj, const Vlp16Config& cfg, int packets,
                  std::uint64_t* points_checked, int* wrapped) {
  Vlp16Emulator emu(world, cfg);
  vlp16::PacketDecoder decoder(vlp16::DecodeOptions{.keep_no_return = true, .merge_dual_duplicates = false});
  std::array<vlp16::Point, vlp16::kPointsPerPacket> pts{};
  int seen = 0;
  double last_azimuth = -1;
  emu.emitUntil(cfg.start_time_us + packets * Vlp16Emulator::kPacketSpan_us, traj, [&](const Vlp16Packet& pkt) {
    ++seen;
    EXPECT_EQ(pkt.bytes[1204], 0x37);
    EXPECT_EQ(pkt.bytes[1205], 0x22);
    const vlp16::DecodeResult r = decoder.decode(pkt.bytes, pts);
    ASSERT_EQ(r.error, vlp16::PacketError::kNone);
    ASSERT_EQ(r.point_count, vlp16::kPointsPerPacket);
    const double expected_stamp = std::fmod(pkt.sim_time_us + static_cast<double>(cfg.hour_offset_us), 3.6e9);
    if (expected_stamp < 1e6) ++*wrapped;
    EXPECT_EQ(r.timestamp_us, static_cast<std::uint32_t>(expected_stamp));
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const vlp16::Point& p = pts[i];
      const SurfaceTag label = pkt.labels[i];
      if (p.distance_m == 0) {
        EXPECT_EQ(label, SurfaceTag::kNone);
        continue;
      }
      ASSERT_NE(label, SurfaceTag::kNone);
      // The pose at the point's own firing time (decoded time − the hour offset).
      double t_sim = p.time_us - static_cast<double>(cfg.hour_offset_us);
      if (t_sim < -1e9) t_sim += 3.6e9;  // the packet's stamp wrapped at the top of the hour
      const SensorPose pose = traj.poseAt(t_sim);
      const Vec3 world_pt = pose.enu_from_sensor * Vec3(p.x_m, p.y_m, p.z_m) + pose.position_enu_m;
      const Vec3 dir = (world_pt - pose.position_enu_m).normalized();
      const RayHit truth = world.raycast(pose.position_enu_m, dir, 150);
      ASSERT_TRUE(truth.hit);
      EXPECT_NEAR(truth.distance_m, (world_pt - pose.position_enu_m).norm(), 0.01) << "point " << i;
      EXPECT_EQ(truth.tag, label);
      ++*points_checked;
    }
    const double az = pts[0].azimuth_deg;
    if (last_azimuth >= 0) {
      double step = az - last_azimuth;
      if (step < 0) step += 360;
      EXPECT_NEAR(step, cfg.rpm * 6.0 * Vlp16Emulator::kPacketSpan_us * 1e-6, 0.02);
    }
    last_azimuth = az;
  });
  EXPECT_EQ(seen, packets);
}

TEST(Vlp16Emulator, PacketsDecodeOntoTheMeshWithLabels) {
  const World& w = archBridge().world;
  const FixedSensorPose traj(tiltedPose(Vec3(-5, -12, 6)));
  Vlp16Config cfg;
  std::uint64_t checked = 0;
  int wrapped = 0;
  checkPackets(w, traj, cfg, 76, &checked, &wrapped);  // one revolution at 10 Hz
  EXPECT_GT(checked, 8000u);
}

TEST(Vlp16Emulator, MovingSensorHourWrapAndOtherRpm) {
  const World& w = archBridge().world;
  const LinearSensorTrajectory traj(0, tiltedPose(Vec3(-20, -12, 4)), 100'000, tiltedPose(Vec3(-19, -11, 4.5)));
  Vlp16Config cfg;
  cfg.rpm = 1200;
  cfg.hour_offset_us = 3'600'000'000LL - 40'000;  // wraps at the top of the hour mid-run
  cfg.start_azimuth_deg = 123.4;
  std::uint64_t checked = 0;
  int wrapped = 0;
  checkPackets(w, traj, cfg, 60, &checked, &wrapped);
  EXPECT_GT(checked, 6000u);
  EXPECT_GT(wrapped, 20);  // packets stamped after the top of the hour
}

TEST(Vlp16Emulator, LabelsSeparateInfrastructureFromObstacle) {
  const World& w = archBridge().world;
  Vlp16Emulator emu(w);
  const FixedSensorPose traj(tiltedPose(Vec3(-5, -12, 6)));
  emu.emitUntil(100'000, traj, [](const Vlp16Packet&) {});
  const Vlp16Stats& s = emu.stats();
  EXPECT_GT(s.hits_infrastructure, 1000u);
  EXPECT_GT(s.hits_obstacle, 1000u);  // ground and trees
  EXPECT_GT(s.misses, 100u);          // the sky
  EXPECT_EQ(s.rays, s.packets * vlp16::kPointsPerPacket);
}

TEST(Vlp16Emulator, DeterministicAndStride) {
  const World& w = archBridge().world;
  const FixedSensorPose traj(tiltedPose(Vec3(-5, -12, 6)));
  Vlp16Emulator a(w), b(w);
  std::vector<std::uint8_t> bytes_a, bytes_b;
  a.emitUntil(50'000, traj, [&](const Vlp16Packet& p) { bytes_a.insert(bytes_a.end(), p.bytes.begin(), p.bytes.end()); });
  b.emitUntil(50'000, traj, [&](const Vlp16Packet& p) { bytes_b.insert(bytes_b.end(), p.bytes.begin(), p.bytes.end()); });
  EXPECT_EQ(bytes_a, bytes_b);
  Vlp16Config cfg;
  cfg.revolution_stride = 4;
  Vlp16Emulator c(w, cfg);
  std::set<std::uint64_t> revolutions;
  c.emitUntil(1'000'000, traj, [&](const Vlp16Packet& p) { revolutions.insert(p.revolution); });
  EXPECT_EQ(revolutions, (std::set<std::uint64_t>{0, 4, 8}));
  EXPECT_GT(c.stats().packets_skipped, 500u);
}

// Not a timed test (CONVENTIONS 13): prints the figure, asserts nothing about wall time.
TEST(Vlp16Emulator, ReportRevolutionCost) {
  const World& w = archBridge().world;
  Vlp16Emulator emu(w);
  const FixedSensorPose traj(tiltedPose(Vec3(-5, -12, 6)));
  const auto t0 = std::chrono::steady_clock::now();
  emu.emitUntil(1'000'000, traj, [](const Vlp16Packet&) {});  // 10 revolutions
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ lidar  ] arch_bridge: %.2f ms per revolution (28,800 rays), %.0f ns per ray\n", ms / 10.0,
              ms * 1e6 / static_cast<double>(emu.stats().rays));
}

}  // namespace
}  // namespace gatsbi::sitl
