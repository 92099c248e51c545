#pragma once
// NED ↔ ENU, the one place it happens (DESIGN §3: MAVLink's NED is converted at the driver
// boundary and nowhere else). The rest of GATSBI speaks a local ENU frame: x east, y north, z up,
// yaw counter-clockwise from east. MAVLink's local frame is NED: x north, y east, z down, yaw
// clockwise from north. Both are right-handed, so the map is a swap of x and y and a sign on z, and
// yaw_enu = π/2 − yaw_ned.
#include <cmath>
#include <numbers>

namespace gatsbi::mavlink {

struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  bool operator==(const Vec3&) const = default;
};

// Wraps an angle into (−π, π].
inline double wrapPi(double a_rad) {
  a_rad = std::remainder(a_rad, 2.0 * std::numbers::pi);
  return a_rad <= -std::numbers::pi ? a_rad + 2.0 * std::numbers::pi : a_rad;
}

inline Vec3 enuFromNed(const Vec3& ned) { return {ned.y, ned.x, -ned.z}; }
inline Vec3 nedFromEnu(const Vec3& enu) { return {enu.y, enu.x, -enu.z}; }
inline double yawEnuFromNed(double yaw_ned_rad) { return wrapPi(std::numbers::pi / 2.0 - yaw_ned_rad); }
inline double yawNedFromEnu(double yaw_enu_rad) { return wrapPi(std::numbers::pi / 2.0 - yaw_enu_rad); }

// A unit quaternion (w, x, y, z) rotating body FRD into local NED (ODOMETRY, ATTITUDE_QUATERNION).
struct QuaternionNed {
  double w = 1.0;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

// Heading of the body's forward axis in NED (clockwise from north).
inline double yawNedFromQuaternion(const QuaternionNed& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

// v_ned = R(q) · v_frd.
inline Vec3 rotateFrdToNed(const QuaternionNed& q, const Vec3& v) {
  const double w = q.w, x = q.x, y = q.y, z = q.z;
  return {(1 - 2 * (y * y + z * z)) * v.x + 2 * (x * y - w * z) * v.y + 2 * (x * z + w * y) * v.z,
          2 * (x * y + w * z) * v.x + (1 - 2 * (x * x + z * z)) * v.y + 2 * (y * z - w * x) * v.z,
          2 * (x * z - w * y) * v.x + 2 * (y * z + w * x) * v.y + (1 - 2 * (x * x + y * y)) * v.z};
}

}  // namespace gatsbi::mavlink
