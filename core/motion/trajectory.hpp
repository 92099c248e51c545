#pragma once
// Time parameterisation of a polyline for setpoint streaming: sample(t) -> position, velocity.
//
// Each segment is flown along its straight line with a trapezoidal (or triangular) speed profile
// limited by max_speed and max_accel. At a corner the speed is limited so that the change of
// velocity direction stays small: v_corner = sqrt(a * delta * s / (1 - s)), s = sin(theta / 2),
// theta the turn angle (the "junction deviation" rule of CNC controllers, delta = corner_tolerance);
// a turn of more than max_turn stops. A backward and a forward pass make every corner speed
// reachable within the acceleration limit; the ends are at rest. Positions never leave the
// polyline, so the checked path is the flown path.
//
// Memory: allocated in the constructor for max_points; build() and sample() never allocate.
#include <cstdint>
#include <span>
#include <vector>

#include "core/motion/geometry.hpp"

namespace gatsbi::motion {

struct KinematicLimits {
  double max_speed_m_s = 2.0;
  double max_accel_m_s2 = 1.0;
  double corner_tolerance_m = 0.05;
  double max_turn_rad = 2.0;  // sharper corners are taken from standstill
};

enum class TrajectoryStatus : std::uint8_t { kOk = 0, kTooManyPoints, kInvalidLimits, kEmptyPath, kInvalidPoint };
const char* toString(TrajectoryStatus s);

struct TrajectorySample {
  Vec3 p_m;
  Vec3 v_m_s;
  std::int32_t segment = 0;  // index of the segment being flown (its start waypoint)
  bool finished = false;     // t is at or past the end: at rest on the last waypoint
};

class Trajectory {
 public:
  explicit Trajectory(std::int32_t max_points);

  TrajectoryStatus build(std::span<const Vec3> waypoints_m, const KinematicLimits& limits);
  double durationS() const { return duration_s_; }
  TrajectorySample sample(double t_s) const;
  std::int32_t segments() const { return segments_; }
  // Speed at waypoint i (0 at both ends).
  double waypointSpeedMS(std::int32_t i) const { return v_[static_cast<std::size_t>(i)]; }

 private:
  struct Segment {
    Vec3 a;
    Vec3 dir;
    double length = 0.0;
    double v0 = 0.0, vp = 0.0, v1 = 0.0;  // entry, peak, exit speed
    double t_acc = 0.0, t_cruise = 0.0, t_dec = 0.0;
    double d_acc = 0.0, d_cruise = 0.0;
    double t_start = 0.0;
  };
  std::vector<Segment> seg_;
  std::vector<double> v_;
  std::int32_t segments_ = 0;
  double accel_ = 1.0;
  double duration_s_ = 0.0;
  Vec3 end_;
};

// Heading offset (rad in [0, 2 pi), from the stop's heading) at t_s into a leg of duration_s flown
// with a transit turn of at most max_rate_rad_s: the vehicle turns about its vertical axis while it
// flies and faces the stop's heading again when it gets there, so that a LiDAR whose spin axis is
// tilted on its mount scans up and down all round instead of in one fixed band, and no turn is left
// to make before the picture. A leg long enough for whole turns makes k = floor(rate * duration /
// 2 pi) of them, one way, at 2 pi k / duration; a shorter one turns out at max_rate_rad_s for half
// the leg and back for the other half. A smooth turn: turning one way at the rate and back to the
// stop's heading at the autopilot's own rate on arrival (a jump of up to half a turn) instead left
// 11 infrastructure voxels in silo's map that the scene does not have and 79 legs without a path
// (the smooth turn: 1 and 2). 0 at both ends, before the start, after the end, and for a rate or
// duration <= 0. The mission executive turns the other way on every other leg (the offset negated),
// so that a tilted LiDAR's raised side sweeps both sides of the heading on short legs.
double transitYawOffsetRad(double t_s, double duration_s, double max_rate_rad_s);

}  // namespace gatsbi::motion
