#pragma once
// Camera mounts and aiming. Frames: ENU world, yaw_enu_rad measured from +x (east) towards +y
// (north), pitch_rad positive above the horizon. A body-fixed camera looks along the body's x axis
// tilted by its pitch, so its optical axis is opticalAxis(yaw, pitch).
//
// Mounts (camera.mount): forward (fixed pitch camera.pitch_deg), gimbal (pitch chosen within
// [camera.pitch_min_deg, camera.pitch_max_deg]), up (+90°) and down (-90°). aimCamera() returns the
// pose that puts the target on the optical axis when the mount allows it, else the closest one the
// mount allows (same azimuth, pitch clamped: the angle to the target is then |pitch error|); the
// caller checks the half-FOV condition with checkViewGeometry()/checkFaceView().
#include <cstdint>

#include <Eigen/Core>

namespace gatsbi::inspect {

enum class Mount : std::uint8_t { kForward = 0, kGimbal = 1, kUp = 2, kDown = 3 };

struct CameraModel {
  Mount mount = Mount::kForward;
  double pitch_rad = 0.0;       // forward: the fixed pitch; gimbal: unused (aim picks it)
  double pitch_min_rad = -1.5707963267948966;
  double pitch_max_rad = 0.5235987755982988;
  // The pitch range the mount can take.
  double lowestPitchRad() const;
  double highestPitchRad() const;
};

struct CameraPose {
  double yaw_enu_rad = 0.0;
  double pitch_rad = 0.0;
  Eigen::Vector3d axis_enu = Eigen::Vector3d::UnitX();  // unit optical axis
};

// Unit optical axis for a yaw and a pitch.
Eigen::Vector3d opticalAxis(double yaw_enu_rad, double pitch_rad);

// The pose from camera position p that looks at target t as directly as the mount allows. When t is
// straight above or below p the azimuth is undefined and yaw 0 is used. p == t gives yaw 0 and the
// mount's pitch closest to 0.
CameraPose aimCamera(const CameraModel& camera, const Eigen::Vector3d& camera_enu_m, const Eigen::Vector3d& target_enu_m);

// The pose a mount takes for a given yaw and (gimbal) pitch request.
CameraPose poseFor(const CameraModel& camera, double yaw_enu_rad, double pitch_request_rad);

}  // namespace gatsbi::inspect
