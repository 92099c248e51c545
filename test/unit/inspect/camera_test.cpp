// Camera mounts: forward with a fixed pitch, gimbal limits, up- and down-facing; and what each can
// inspect under the rule.
#include <cmath>

#include <gtest/gtest.h>

#include "core/config/params.hpp"
#include "core/inspect/camera.hpp"
#include "core/inspect/params_adapter.hpp"
#include "core/inspect/view.hpp"

namespace gatsbi::inspect {
namespace {

double angleTo(const CameraPose& pose, const Eigen::Vector3d& p, const Eigen::Vector3d& t) {
  const Eigen::Vector3d w = t - p;
  return std::atan2(pose.axis_enu.cross(w).norm(), pose.axis_enu.dot(w));
}

TEST(InspectCamera, OpticalAxisConvention) {
  EXPECT_TRUE(opticalAxis(0, 0).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(opticalAxis(std::numbers::pi / 2, 0).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(opticalAxis(0, std::numbers::pi / 2).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(opticalAxis(1.0, -0.3).norm(), 1.0, 1e-15);
}

TEST(InspectCamera, ForwardMountKeepsItsPitchAndTurnsToTheTarget) {
  CameraModel cam;
  cam.mount = Mount::kForward;
  cam.pitch_rad = degToRad(-10.0);
  const Eigen::Vector3d p(0, 0, 5), t(3, 3, 5 + 3 * std::sqrt(2.0) * std::tan(degToRad(20.0)));
  const CameraPose pose = aimCamera(cam, p, t);
  EXPECT_NEAR(pose.yaw_enu_rad, degToRad(45.0), 1e-12);
  EXPECT_DOUBLE_EQ(pose.pitch_rad, degToRad(-10.0));
  EXPECT_NEAR(pose.axis_enu.z(), std::sin(degToRad(-10.0)), 1e-12);
  // Target 20° up, camera 10° down: 30° off the axis.
  EXPECT_NEAR(radToDeg(angleTo(pose, p, t)), 30.0, 1e-9);
}

TEST(InspectCamera, GimbalPointsAtTheTargetWithinItsLimits) {
  CameraModel cam;
  cam.mount = Mount::kGimbal;
  cam.pitch_min_rad = degToRad(-90.0);
  cam.pitch_max_rad = degToRad(30.0);
  const Eigen::Vector3d p(1, 2, 6);
  const Eigen::Vector3d below = p + Eigen::Vector3d(-2, 0, -2);  // 45° down
  const CameraPose a = aimCamera(cam, p, below);
  EXPECT_NEAR(a.pitch_rad, degToRad(-45.0), 1e-12);
  EXPECT_NEAR(a.yaw_enu_rad, std::numbers::pi, 1e-12);
  EXPECT_NEAR(angleTo(a, p, below), 0.0, 1e-12);
  const Eigen::Vector3d above = p + Eigen::Vector3d(0, 1, std::tan(degToRad(60.0)));  // 60° up: clamped to 30°
  const CameraPose b = aimCamera(cam, p, above);
  EXPECT_DOUBLE_EQ(b.pitch_rad, degToRad(30.0));
  EXPECT_NEAR(radToDeg(angleTo(b, p, above)), 30.0, 1e-9);
  // Straight down: yaw 0 by convention, pitch -90.
  const CameraPose c = aimCamera(cam, p, p - Eigen::Vector3d::UnitZ());
  EXPECT_DOUBLE_EQ(c.yaw_enu_rad, 0.0);
  EXPECT_NEAR(c.axis_enu.z(), -1.0, 1e-12);
}

TEST(InspectCamera, UpAndDownMountsLookAlongZ) {
  CameraModel up;
  up.mount = Mount::kUp;
  CameraModel down;
  down.mount = Mount::kDown;
  const Eigen::Vector3d p(0, 0, 0), t(1, 1, 1);
  EXPECT_TRUE(aimCamera(up, p, t).axis_enu.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(aimCamera(down, p, t).axis_enu.isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(aimCamera(up, p, t).yaw_enu_rad, degToRad(45.0), 1e-12);
}

TEST(InspectCamera, WhatEachMountCanInspect) {
  // A deck's top face (+z) seen from 3 m straight above, and a wall face (+x) from 3 m in front.
  const ViewModel view;
  const FaceRef top{{0, 0, 0}, map::Face::kPosZ};
  const FaceRef wall{{0, 0, 0}, map::Face::kPosX};
  const FaceRef under{{0, 0, 0}, map::Face::kNegZ};
  const Eigen::Vector3d above = faceCentre(top, 1.0) + Eigen::Vector3d(0, 0, 3);
  const Eigen::Vector3d front = faceCentre(wall, 1.0) + Eigen::Vector3d(3, 0, 0);
  const Eigen::Vector3d below = faceCentre(under, 1.0) - Eigen::Vector3d(0, 0, 3);
  auto verdict = [&](const CameraModel& cam, const FaceRef& f, const Eigen::Vector3d& p) {
    return checkViewGeometry(view, 1.0, f, p, aimCamera(cam, p, faceCentre(f, 1.0)).axis_enu).verdict;
  };
  CameraModel forward;  // pitch 0
  CameraModel gimbal;
  gimbal.mount = Mount::kGimbal;
  CameraModel down;
  down.mount = Mount::kDown;
  CameraModel up;
  up.mount = Mount::kUp;
  EXPECT_EQ(verdict(forward, wall, front), ViewVerdict::kInspected);
  EXPECT_EQ(verdict(forward, top, above), ViewVerdict::kOutsideFov);
  EXPECT_EQ(verdict(gimbal, top, above), ViewVerdict::kInspected);
  EXPECT_EQ(verdict(gimbal, wall, front), ViewVerdict::kInspected);
  EXPECT_EQ(verdict(gimbal, under, below), ViewVerdict::kOutsideFov);  // would need +90°, limit 30°
  EXPECT_EQ(verdict(down, top, above), ViewVerdict::kInspected);
  EXPECT_EQ(verdict(down, wall, front), ViewVerdict::kOutsideFov);
  EXPECT_EQ(verdict(up, under, below), ViewVerdict::kInspected);
  EXPECT_EQ(verdict(up, top, above), ViewVerdict::kOutsideFov);
}

TEST(InspectCamera, ModelsFromTheConfiguration) {
  config::Params p;
  p.camera.mount = config::CameraMount::kGimbal;
  p.camera.pitch_min_deg = -60;
  p.camera.pitch_max_deg = 10;
  const CameraModel cam = cameraFromParams(p.camera);
  EXPECT_EQ(cam.mount, Mount::kGimbal);
  EXPECT_DOUBLE_EQ(cam.lowestPitchRad(), degToRad(-60));
  EXPECT_DOUBLE_EQ(cam.highestPitchRad(), degToRad(10));
  const ViewModel view = viewFromParams(p.view);
  EXPECT_DOUBLE_EQ(view.cone_rad, degToRad(p.view.cone_deg));
  EXPECT_DOUBLE_EQ(view.min_m, p.view.min_m);
  EXPECT_DOUBLE_EQ(view.max_m, p.view.max_m);
  EXPECT_DOUBLE_EQ(view.half_fov_rad, degToRad(p.view.half_fov_deg));
  p.planner.pose_margin_m = 0.03;
  p.planner.pose_margin_deg = 0.7;
  const CandidateConfig cc = candidateConfigFromParams(p);
  EXPECT_DOUBLE_EQ(cc.margin_distance_m, 0.03);
  EXPECT_DOUBLE_EQ(cc.margin_cone_rad, degToRad(0.7));
  EXPECT_DOUBLE_EQ(cc.margin_fov_rad, degToRad(0.7));
  EXPECT_DOUBLE_EQ(cc.clearance_m, p.vehicle.radius_m + p.vehicle.safety_margin_m);
  EXPECT_DOUBLE_EQ(cc.reach_clearance_m, p.vehicle.radius_m + p.vehicle.reach_margin_m);
  EXPECT_EQ(cc.max_per_face, static_cast<std::int32_t>(p.planner.max_viewpoints_per_face));
}

}  // namespace
}  // namespace gatsbi::inspect
