#pragma once
// What the flight side of a mission flies: legs. A leg is a collision-free polyline (ENU metres,
// its first point where the previous leg ended) and the stop at its end: the camera pose to take
// there and whether to take a picture. Planners produce legs (the GATSBI loop one at a time, the
// SITL baselines a whole Route at once); the mission executive (mission_executive.hpp) flies them,
// turns to the stop's yaw and gimbal pitch, settles, triggers the camera and reports the capture
// back to the leg source.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace gatsbi::mission {

struct Stop {
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  double yaw_enu_rad = 0.0;       // vehicle heading at the stop (the camera looks along body x)
  double gimbal_pitch_rad = 0.0;  // camera pitch, positive above the horizon
  bool capture = true;            // take a picture on arrival
  bool turn = false;              // the leg is done only once the heading is reached (a look round)
};

// Fixed capacity polyline of a leg; the executive never allocates in flight.
inline constexpr std::int32_t kMaxLegPoints = 512;

struct Leg {
  std::int32_t point_count = 0;
  Eigen::Vector3d points_enu_m[kMaxLegPoints];  // [0] is the start (where the vehicle is)
  Stop stop;                                    // at points_enu_m[point_count - 1]
  double lengthM() const {
    double l = 0.0;
    for (std::int32_t i = 1; i < point_count; ++i) l += (points_enu_m[i] - points_enu_m[i - 1]).norm();
    return l;
  }
  bool push(const Eigen::Vector3d& p) {
    if (point_count >= kMaxLegPoints) return false;
    points_enu_m[point_count++] = p;
    return true;
  }
};

// A whole precomputed route (host side: the SITL baselines build it before take-off).
struct RouteLeg {
  std::vector<Eigen::Vector3d> path_enu_m;  // first point = the previous stop (or the take-off point)
  Stop stop;
};
struct Route {
  std::vector<RouteLeg> legs;
  double lengthM() const {
    double l = 0.0;
    for (const auto& leg : legs)
      for (std::size_t i = 1; i < leg.path_enu_m.size(); ++i) l += (leg.path_enu_m[i] - leg.path_enu_m[i - 1]).norm();
    return l;
  }
};

}  // namespace gatsbi::mission
