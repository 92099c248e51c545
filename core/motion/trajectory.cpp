#include "core/motion/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::motion {

const char* toString(TrajectoryStatus s) {
  switch (s) {
    case TrajectoryStatus::kOk: return "ok";
    case TrajectoryStatus::kTooManyPoints: return "more waypoints than the trajectory holds";
    case TrajectoryStatus::kInvalidLimits: return "speed and acceleration limits must be positive";
    case TrajectoryStatus::kEmptyPath: return "no waypoints";
    case TrajectoryStatus::kInvalidPoint: return "non-finite waypoint";
  }
  return "unknown";
}

Trajectory::Trajectory(std::int32_t max_points)
    : seg_(static_cast<std::size_t>(std::max(max_points, 2))), v_(static_cast<std::size_t>(std::max(max_points, 2)) + 1) {}

TrajectoryStatus Trajectory::build(std::span<const Vec3> pts, const KinematicLimits& lim) {
  segments_ = 0;
  duration_s_ = 0.0;
  if (pts.empty()) return TrajectoryStatus::kEmptyPath;
  if (!(lim.max_speed_m_s > 0.0) || !(lim.max_accel_m_s2 > 0.0) || !(lim.corner_tolerance_m >= 0.0)) {
    return TrajectoryStatus::kInvalidLimits;
  }
  for (const Vec3& p : pts) {
    if (!isFinite(p)) return TrajectoryStatus::kInvalidPoint;
  }
  // Drop repeated points: a zero-length segment has no direction.
  std::int32_t n = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i > 0 && distance(pts[i], pts[i - 1]) < 1e-9) continue;
    if (n >= static_cast<std::int32_t>(seg_.size())) return TrajectoryStatus::kTooManyPoints;
    seg_[static_cast<std::size_t>(n)] = Segment{};
    seg_[static_cast<std::size_t>(n)].a = pts[i];
    if (n > 0) {
      Segment& s = seg_[static_cast<std::size_t>(n - 1)];
      s.length = distance(pts[i], s.a);
      s.dir = (pts[i] - s.a) * (1.0 / s.length);
    }
    ++n;
  }
  end_ = pts.back();
  accel_ = lim.max_accel_m_s2;
  segments_ = n - 1;
  if (segments_ <= 0) {
    segments_ = 0;
    return TrajectoryStatus::kOk;
  }
  const double vmax = lim.max_speed_m_s, a = lim.max_accel_m_s2;
  // Corner speed limits.
  v_[0] = 0.0;
  v_[static_cast<std::size_t>(segments_)] = 0.0;
  for (std::int32_t i = 1; i < segments_; ++i) {
    const double c = std::clamp(dot(seg_[static_cast<std::size_t>(i - 1)].dir, seg_[static_cast<std::size_t>(i)].dir), -1.0, 1.0);
    const double turn = std::acos(c);
    double v = vmax;
    if (turn > lim.max_turn_rad) {
      v = 0.0;
    } else if (turn > 1e-9) {
      const double s = std::sin(0.5 * turn);
      v = s >= 1.0 ? 0.0 : std::min(vmax, std::sqrt(a * lim.corner_tolerance_m * s / (1.0 - s)));
    }
    v_[static_cast<std::size_t>(i)] = v;
  }
  // Reachability: backward (can still brake), then forward (can accelerate to it).
  for (std::int32_t i = segments_ - 1; i >= 0; --i) {
    const auto u = static_cast<std::size_t>(i);
    v_[u] = std::min(v_[u], std::sqrt(v_[u + 1] * v_[u + 1] + 2.0 * a * seg_[u].length));
  }
  for (std::int32_t i = 0; i < segments_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    v_[u + 1] = std::min(v_[u + 1], std::sqrt(v_[u] * v_[u] + 2.0 * a * seg_[u].length));
  }
  double t = 0.0;
  for (std::int32_t i = 0; i < segments_; ++i) {
    const auto u = static_cast<std::size_t>(i);
    Segment& s = seg_[u];
    s.v0 = v_[u];
    s.v1 = v_[u + 1];
    s.vp = std::min(vmax, std::sqrt(a * s.length + 0.5 * (s.v0 * s.v0 + s.v1 * s.v1)));
    s.vp = std::max({s.vp, s.v0, s.v1});
    s.d_acc = (s.vp * s.vp - s.v0 * s.v0) / (2.0 * a);
    const double d_dec = (s.vp * s.vp - s.v1 * s.v1) / (2.0 * a);
    s.d_cruise = std::max(0.0, s.length - s.d_acc - d_dec);
    s.t_acc = (s.vp - s.v0) / a;
    s.t_dec = (s.vp - s.v1) / a;
    s.t_cruise = s.vp > 0.0 ? s.d_cruise / s.vp : 0.0;
    s.t_start = t;
    t += s.t_acc + s.t_cruise + s.t_dec;
  }
  duration_s_ = t;
  return TrajectoryStatus::kOk;
}

TrajectorySample Trajectory::sample(double t_s) const {
  TrajectorySample out;
  if (segments_ == 0 || !(t_s < duration_s_)) {
    out.p_m = end_;
    out.segment = std::max(segments_ - 1, 0);
    out.finished = true;
    return out;
  }
  if (!(t_s > 0.0)) t_s = 0.0;
  // Last segment starting at or before t.
  std::int32_t lo = 0, hi = segments_ - 1;
  while (lo < hi) {
    const std::int32_t mid = (lo + hi + 1) / 2;
    if (seg_[static_cast<std::size_t>(mid)].t_start <= t_s) lo = mid; else hi = mid - 1;
  }
  const Segment& s = seg_[static_cast<std::size_t>(lo)];
  const double tau = t_s - s.t_start;
  double d, v;
  if (tau < s.t_acc) {
    v = s.v0 + accel_ * tau;
    d = s.v0 * tau + 0.5 * accel_ * tau * tau;
  } else if (tau < s.t_acc + s.t_cruise) {
    v = s.vp;
    d = s.d_acc + s.vp * (tau - s.t_acc);
  } else {
    const double td = std::min(tau - s.t_acc - s.t_cruise, s.t_dec);
    v = s.vp - accel_ * td;
    d = s.d_acc + s.d_cruise + s.vp * td - 0.5 * accel_ * td * td;
  }
  d = std::clamp(d, 0.0, s.length);
  out.p_m = s.a + s.dir * d;
  out.v_m_s = s.dir * std::max(v, 0.0);
  out.segment = lo;
  return out;
}

double transitYawOffsetRad(double t_s, double duration_s, double max_rate_rad_s) {
  if (!(duration_s > 0.0) || !(max_rate_rad_s > 0.0) || !(t_s > 0.0) || t_s >= duration_s) return 0.0;
  constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
  const double turns = std::floor(max_rate_rad_s * duration_s / kTwoPi);
  if (turns >= 1.0) return std::fmod(turns * kTwoPi * (t_s / duration_s), kTwoPi);
  return max_rate_rad_s * std::min(t_s, duration_s - t_s);
}

}  // namespace gatsbi::motion
