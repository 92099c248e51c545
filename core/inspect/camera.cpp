#include "core/inspect/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace gatsbi::inspect {

double CameraModel::lowestPitchRad() const {
  switch (mount) {
    case Mount::kForward: return pitch_rad;
    case Mount::kGimbal: return std::min(pitch_min_rad, pitch_max_rad);
    case Mount::kUp: return std::numbers::pi / 2;
    case Mount::kDown: return -std::numbers::pi / 2;
  }
  return pitch_rad;
}

double CameraModel::highestPitchRad() const {
  switch (mount) {
    case Mount::kForward: return pitch_rad;
    case Mount::kGimbal: return std::max(pitch_min_rad, pitch_max_rad);
    case Mount::kUp: return std::numbers::pi / 2;
    case Mount::kDown: return -std::numbers::pi / 2;
  }
  return pitch_rad;
}

Eigen::Vector3d opticalAxis(double yaw_enu_rad, double pitch_rad) {
  const double cp = std::cos(pitch_rad);
  return {cp * std::cos(yaw_enu_rad), cp * std::sin(yaw_enu_rad), std::sin(pitch_rad)};
}

CameraPose poseFor(const CameraModel& camera, double yaw_enu_rad, double pitch_request_rad) {
  CameraPose pose;
  pose.yaw_enu_rad = yaw_enu_rad;
  const double lo = camera.lowestPitchRad(), hi = camera.highestPitchRad();
  pose.pitch_rad = std::isfinite(pitch_request_rad) ? std::clamp(pitch_request_rad, lo, hi) : lo;
  pose.axis_enu = opticalAxis(pose.yaw_enu_rad, pose.pitch_rad);
  return pose;
}

CameraPose aimCamera(const CameraModel& camera, const Eigen::Vector3d& p, const Eigen::Vector3d& t) {
  const Eigen::Vector3d d = t - p;
  const double horizontal = std::hypot(d.x(), d.y());
  const double yaw = horizontal > 0.0 ? std::atan2(d.y(), d.x()) : 0.0;
  const double pitch = (horizontal > 0.0 || d.z() != 0.0) ? std::atan2(d.z(), horizontal) : 0.0;
  return poseFor(camera, yaw, pitch);
}

}  // namespace gatsbi::inspect
