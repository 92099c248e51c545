// The LiDAR mount (lidar.mount_*): the transform the map's deskew and the SITL emulator share;
// and the map sink's placing of beams that returned nothing (lidar.no_return_free_m).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "firmware/flight_tasks.hpp"
#include "firmware/map_integrate.hpp"
#include "firmware/topology.hpp"

namespace gatsbi::firmware {
namespace {

// Sensor axis `col` (0 x, 1 y, 2 z) in the body frame.
std::array<double, 3> axis(const vlp16::RigidTransform& m, int col) {
  return {m.rotation[static_cast<std::size_t>(col)], m.rotation[static_cast<std::size_t>(3 + col)],
          m.rotation[static_cast<std::size_t>(6 + col)]};
}

void expectNear(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[static_cast<std::size_t>(i)], b[static_cast<std::size_t>(i)], 1e-12) << i;
}

TEST(LidarMount, UprightByDefaultWithAzimuthZeroForward) {
  config::Params::Lidar l;
  l.mount_z_m = 0.15;
  const vlp16::RigidTransform m = lidarMountInBody(l);
  expectNear(axis(m, 0), {0, -1, 0});  // sensor x: right
  expectNear(axis(m, 1), {1, 0, 0});   // azimuth 0: forward
  expectNear(axis(m, 2), {0, 0, 1});   // spin axis: up
  expectNear(m.translation_m, {0, 0, 0.15});
}

TEST(LidarMount, PitchTiltsTheSpinAxisForwardRollToTheRightYawTurnsLeft) {
  config::Params::Lidar l;
  l.mount_pitch_deg = 90.0;
  expectNear(axis(lidarMountInBody(l), 2), {1, 0, 0});
  l = {};
  l.mount_roll_deg = 90.0;
  expectNear(axis(lidarMountInBody(l), 2), {0, -1, 0});
  l = {};
  l.mount_yaw_deg = 90.0;
  expectNear(axis(lidarMountInBody(l), 1), {0, 1, 0});
  expectNear(axis(lidarMountInBody(l), 2), {0, 0, 1});
  l = {};
  l.mount_x_m = 0.2;
  l.mount_y_m = -0.1;
  l.mount_z_m = 0.3;
  // A point on the spin axis 1 m up lands 1 m above the offset.
  const vlp16::RigidTransform m = lidarMountInBody(l);
  expectNear(m.apply({0, 0, 1}), {0.2, -0.1, 1.3});
}

class FixedClock final : public exec::Clock {
 public:
  exec::TimeUs nowUs() const override { return now_us; }
  void waitUntilUs(exec::TimeUs t_us) override { now_us = t_us; }
  exec::TimeUs now_us = 1'000'000;
};

TEST(MapScanSink, PlacesBeamsWithNoReturnAlongTheirLaserAsFreeOnlyPoints) {
  FixedClock clock;
  ScanCounterSink counter;
  config::Params::Lidar l;  // upright, at the body origin
  PoseHistory poses(lidarMountInBody(l));
  mavlink::VehicleState v;
  v.position_valid = v.yaw_valid = true;
  v.pos_enu_m = {10.0, 20.0, 5.0};
  v.yaw_enu_rad = 0.0;  // body x (forward) = east
  for (exec::TimeUs t : {900'000, 1'000'000}) {
    v.position_time_us = t;
    poses.sample(v);
  }
  std::vector<vlp16::Point> pts(2);
  pts[0].distance_m = 0.0f;  // laser 1 (+1 deg), azimuth 0 (the sensor's +y: forward): no return
  pts[0].laser_id = 1;
  pts[0].azimuth_deg = 0.0f;
  pts[1].distance_m = 4.0f;  // a return, 4 m along the sensor's +y at laser 0 (-15 deg)
  pts[1].laser_id = 0;
  const vlp16::SensorXyz r = vlp16::sensorXyz(4.0, 0, 0.0);
  pts[1].x_m = static_cast<float>(r.x_m);
  pts[1].y_m = static_cast<float>(r.y_m);
  pts[1].z_m = static_cast<float>(r.z_m);
  vlp16::Scan scan;
  scan.points = pts;
  scan.complete = true;
  scan.end_time_us = 1000.0;
  for (const double free_m : {0.0, 12.0}) {
    MapScanSink sink(clock, counter, poses, nullptr, 16, free_m);
    sink.onScan(scan);
    ASSERT_TRUE(sink.pending());
    const map::ScanInput in = sink.pendingInput();
    ASSERT_EQ(in.points_enu_m.size(), 2u);
    if (free_m == 0.0) {
      EXPECT_TRUE(in.classes.empty()) << "no labels, no no-return beams: no classes";
      EXPECT_EQ(sink.counters().no_return_points, 0u);
      continue;
    }
    ASSERT_EQ(in.classes.size(), 2u);
    EXPECT_EQ(in.classes[0], map::PointClass::kNoReturn);
    EXPECT_EQ(in.classes[1], map::PointClass::kUnknown);
    const double el = 1.0 * M_PI / 180.0;
    EXPECT_NEAR(in.points_enu_m[0].x(), 10.0 + 12.0 * std::cos(el), 1e-4);  // forward = east
    EXPECT_NEAR(in.points_enu_m[0].y(), 20.0, 1e-4);
    EXPECT_NEAR(in.points_enu_m[0].z(), 5.0 + 12.0 * std::sin(el), 1e-4);
    EXPECT_NEAR(in.points_enu_m[1].x(), 10.0 + 4.0 * std::cos(15.0 * M_PI / 180.0), 1e-4);
    EXPECT_EQ(sink.counters().no_return_points, 1u);
  }
}

// The sensor-to-clock offset is the smallest bound seen (clock at arrival - sensor time), so a
// late read (a revolution's end, read by a 100 Hz task) does not shift every scan; a jump of
// more than a second (sensor restart, the hour wrapping) starts again.
TEST(PoseHistory, SensorClockOffsetKeepsTheTightestBoundAndRestartsOnAJump) {
  PoseHistory poses(lidarMountInBody(config::Params::Lidar{}));
  EXPECT_FALSE(poses.haveOffset());
  poses.observeSensorTime(1'000.0, 11'000);  // read 10 ms late
  ASSERT_TRUE(poses.haveOffset());
  EXPECT_DOUBLE_EQ(poses.offsetUs(), 10'000.0);
  poses.observeSensorTime(2'000.0, 2'500);  // a packet read 0.5 ms after its last firing
  EXPECT_DOUBLE_EQ(poses.offsetUs(), 500.0);
  poses.observeSensorTime(3'000.0, 20'000);  // a looser bound changes nothing
  EXPECT_DOUBLE_EQ(poses.offsetUs(), 500.0);
  poses.observeSensorTime(3'599'999'000.0, 3'000'000);  // the sensor's hour wrapped: a new offset
  EXPECT_DOUBLE_EQ(poses.offsetUs(), 3'000'000.0 - 3'599'999'000.0);
}

// Every [map] key reaches the map: a key dropped here would be validated, documented and ignored.
TEST(MapConfigFrom, CarriesEveryMapKey) {
  config::Params p;
  p.map.resolution_m = 0.5;
  p.map.max_range_m = 25.0;
  p.map.ground_height_m = -3.0;
  p.map.pin_infrastructure_hits = 3;
  p.map.pin_obstacle_hits = 4;
  p.map.surface_face_band = 0.125;
  p.map.tree_reserve_mib = 96.0;
  p.exec.map_share_mib = 512;
  const map::MapConfig c = mapConfigFrom(p);
  EXPECT_EQ(c.resolution_m, 0.5);
  EXPECT_EQ(c.max_range_m, 25.0);
  EXPECT_EQ(c.segmentation.ground_height_m, -3.0);
  EXPECT_EQ(c.pin_infrastructure_hits, 3);
  EXPECT_EQ(c.pin_obstacle_hits, 4);
  EXPECT_EQ(c.surface_face_band, 0.125);
  EXPECT_EQ(c.tree_reserve_mib, 96.0);
  EXPECT_EQ(c.memory_mib, 512.0);
}

}  // namespace
}  // namespace gatsbi::firmware
