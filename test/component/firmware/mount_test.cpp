// The LiDAR mount (lidar.mount_*): the transform the map's deskew and the SITL emulator share.
#include <gtest/gtest.h>

#include <array>

#include "firmware/map_integrate.hpp"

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

}  // namespace
}  // namespace gatsbi::firmware
