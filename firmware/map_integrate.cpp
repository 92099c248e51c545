#include "firmware/map_integrate.hpp"

#include <cmath>
#include <cstdio>

#include "core/log/records.hpp"

namespace gatsbi::firmware {

vlp16::RigidTransform lidarMountInBody(const config::Params::Lidar& lidar) {
  constexpr double kDegToRad = M_PI / 180.0;
  // Upright: columns are the sensor axes in the body (FLU): x right = −y, y forward = +x, z up.
  Eigen::Matrix3d upright;
  upright << 0, 1, 0,  //
      -1, 0, 0,        //
      0, 0, 1;
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(lidar.mount_pitch_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(lidar.mount_roll_deg * kDegToRad, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(lidar.mount_yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix() *
                            upright;
  vlp16::RigidTransform m;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) m.rotation[static_cast<std::size_t>(row * 3 + col)] = r(row, col);
  m.translation_m = {lidar.mount_x_m, lidar.mount_y_m, lidar.mount_z_m};
  return m;
}

template <class T>
void PoseHistory::Timeline<T>::push(exec::TimeUs t_us, const T& value) {
  last_time_us = t_us;
  ring[head] = {t_us, value};
  head = (head + 1) % kCapacity;
  if (count < kCapacity) ++count;
}

void PoseHistory::sample(const mavlink::VehicleState& v) {
  const bool new_position = v.position_valid && v.position_time_us != positions_.last_time_us;
  if (new_position) positions_.push(v.position_time_us, {v.pos_enu_m.x, v.pos_enu_m.y, v.pos_enu_m.z});
  if (v.attitude_valid) {
    if (v.attitude_time_us == attitudes_.last_time_us) return;
    const auto& q = v.enu_from_flu;
    Eigen::Quaterniond r(q.w, q.x, q.y, q.z);
    if (!(r.norm() > 0.5) || !std::isfinite(r.norm())) return;  // the link checks; be safe
    attitudes_.push(v.attitude_time_us, r.normalized());
  } else if (new_position) {
    const double yaw = v.yaw_valid ? v.yaw_enu_rad : 0.0;
    attitudes_.push(v.position_time_us, Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())));
  }
}

void PoseHistory::observeSensorTime(double sensor_time_us, exec::TimeUs now_us) {
  const double estimate = static_cast<double>(now_us) - sensor_time_us;
  if (!have_offset_ || std::fabs(estimate - offset_us_) > 1e6) {
    offset_us_ = estimate;
    have_offset_ = true;
  } else if (estimate < offset_us_) {
    offset_us_ = estimate;
  }
}

namespace {
// The bracketing pair of samples around t (lo, lo + 1) by binary search; t strictly inside.
template <class TL>
std::size_t bracket(const TL& tl, double t) {
  std::size_t lo = 0, hi = tl.count - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (static_cast<double>(tl.at(mid).t_us) <= t) lo = mid; else hi = mid;
  }
  return lo;
}

// A timeline's value at t: held before the first sample, extrapolated past the last (ahead: time
// past it, prev / last: the last two samples, or prev == last with one), interpolated between
// the bracketing pair; false more than max_us outside the samples.
template <class TL, class T, class Extrapolate, class Interpolate>
bool sampleAt(const TL& tl, double t, double max_us, T& out, Extrapolate&& extrapolate, Interpolate&& interpolate) {
  if (tl.count == 0) return false;
  const auto& first = tl.at(0);
  const auto& last = tl.at(tl.count - 1);
  if (t <= static_cast<double>(first.t_us)) {
    if (static_cast<double>(first.t_us) - t > max_us) return false;
    out = first.value;
    return true;
  }
  if (t >= static_cast<double>(last.t_us)) {
    const double ahead = t - static_cast<double>(last.t_us);
    if (ahead > max_us) return false;
    out = last.value;
    if (tl.count >= 2) {
      const auto& prev = tl.at(tl.count - 2);
      const double dt = static_cast<double>(last.t_us - prev.t_us);
      if (dt > 0) out = extrapolate(prev.value, last.value, ahead / dt);
    }
    return true;
  }
  const std::size_t lo = bracket(tl, t);
  const auto& a = tl.at(lo);
  const auto& b = tl.at(lo + 1);
  const double span = static_cast<double>(b.t_us - a.t_us);
  out = interpolate(a.value, b.value, span > 0 ? (t - static_cast<double>(a.t_us)) / span : 0.0);
  return true;
}
}  // namespace

bool PoseHistory::positionAt(const Timeline<Eigen::Vector3d>& tl, double t, Eigen::Vector3d& out) {
  // Constant velocity past the last sample; linear in between.
  const auto line = [](const Eigen::Vector3d& p, const Eigen::Vector3d& q, double f) -> Eigen::Vector3d { return p + (q - p) * f; };
  return sampleAt(tl, t, kMaxExtrapolationUs, out, [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q, double k) {
    return Eigen::Vector3d(q + (q - p) * k);
  }, line);
}

bool PoseHistory::attitudeAt(const Timeline<Eigen::Quaterniond>& tl, double t, Eigen::Quaterniond& out) {
  const auto extrapolate = [](const Eigen::Quaterniond& prev, const Eigen::Quaterniond& last, double k) {
    // Constant angular rate: the world-frame increment prev -> last, the short way round, scaled.
    Eigen::Quaterniond delta = last * prev.conjugate();
    if (delta.w() < 0) delta.coeffs() = -delta.coeffs();
    const Eigen::AngleAxisd step(delta.normalized());
    return Eigen::Quaterniond((Eigen::Quaterniond(Eigen::AngleAxisd(step.angle() * k, step.axis())) * last).normalized());
  };
  const auto slerp = [](const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double f) {
    return Eigen::Quaterniond(a.slerp(f, b));  // Eigen's slerp takes the short way round
  };
  return sampleAt(tl, t, kMaxExtrapolationUs, out, extrapolate, slerp);
}

bool PoseHistory::sensorPoseAt(double sensor_time_us, vlp16::RigidTransform& sensor_to_world) const {
  if (!have_offset_) return false;
  const double t = sensor_time_us + offset_us_;
  Eigen::Vector3d pos;
  Eigen::Quaterniond rot;
  if (!positionAt(positions_, t, pos) || !attitudeAt(attitudes_, t, rot)) return false;
  vlp16::RigidTransform body;
  const Eigen::Matrix3d r = rot.toRotationMatrix();
  body.rotation = {r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2)};  // row-major
  body.translation_m = {pos.x(), pos.y(), pos.z()};
  sensor_to_world = mount_.then(body);
  return true;
}

MapScanSink::MapScanSink(const exec::Clock& clock, ScanCounterSink& counter, PoseHistory& poses, PointLabels* labels,
                         std::size_t capacity_points, double no_return_free_m)
    : clock_(clock), counter_(counter), poses_(poses), labels_(labels),
      no_return_free_m_(std::isfinite(no_return_free_m) && no_return_free_m > 0 ? no_return_free_m : 0.0), points_(capacity_points),
      classes_(labels != nullptr || no_return_free_m_ > 0 ? capacity_points : 0) {}

void MapScanSink::onScan(const vlp16::Scan& scan) {
  counter_.onScan(scan);
  ++counters_.scans;
  poses_.observeSensorTime(scan.end_time_us, clock_.nowUs());
  if (!scan.complete) {
    ++counters_.incomplete;
    return;
  }
  if (!scan.deskewed || scan.deskew_missing_pose > 0) ++counters_.not_deskewed;
  vlp16::RigidTransform to_world;
  if (!poses_.sensorPoseAt(scan.end_time_us, to_world)) {
    ++counters_.no_pose;
    return;
  }
  if (pending_) ++counters_.replaced;
  const std::size_t n = scan.points.size() < points_.size() ? scan.points.size() : points_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const vlp16::Point& p = scan.points[i];
    const auto w = to_world.apply({p.x_m, p.y_m, p.z_m});
    points_[i] = {static_cast<float>(w[0]), static_cast<float>(w[1]), static_cast<float>(w[2])};
  }
  if (labels_ != nullptr) {
    labels_->classify(scan.points.first(n), std::span<map::PointClass>(classes_).first(n));
  } else if (!classes_.empty()) {
    std::fill(classes_.begin(), classes_.begin() + static_cast<std::ptrdiff_t>(n), map::PointClass::kUnknown);
  }
  if (no_return_free_m_ > 0) {
    // The beam's direction from its laser and azimuth (the point itself sits at the sensor).
    for (std::size_t i = 0; i < n; ++i) {
      const vlp16::Point& p = scan.points[i];
      if (p.distance_m != 0.0f) continue;
      const vlp16::SensorXyz s = vlp16::sensorXyz(no_return_free_m_, p.laser_id, static_cast<double>(p.azimuth_deg) * 100.0);
      const auto w = to_world.apply({s.x_m, s.y_m, s.z_m});
      points_[i] = {static_cast<float>(w[0]), static_cast<float>(w[1]), static_cast<float>(w[2])};
      classes_[i] = map::PointClass::kNoReturn;
      ++counters_.no_return_points;
    }
  }
  origin_ = {to_world.translation_m[0], to_world.translation_m[1], to_world.translation_m[2]};
  size_ = n;
  pending_ = true;
  ++counters_.accepted;
}

map::ScanInput MapScanSink::pendingInput() const {
  map::ScanInput in;
  in.origin_enu_m = origin_;
  in.points_enu_m = std::span<const Eigen::Vector3f>(points_).first(size_);
  if (!classes_.empty()) in.classes = std::span<const map::PointClass>(classes_).first(size_);
  return in;
}

void MapIntegrateTask::run(exec::Budget&) {
  if (!sink_.pending()) return;
  const map::ScanStats s = map_.integrateScan(sink_.pendingInput());
  sink_.consume();
  ++counters_.integrated;
  counters_.points += s.points;
  if (s.status == map::ScanStatus::kPartial || s.status == map::ScanStatus::kOutOfMemory) ++counters_.partial;
  if (s.status == map::ScanStatus::kRejectedPose) ++counters_.rejected;
}

std::size_t MapIntegrateTask::describe(std::span<char> out) const {
  const auto& c = sink_.counters();
  const auto& l = map_.counts();
  const auto m = map_.memory();
  using ull = unsigned long long;
  const int n = std::snprintf(
      out.data(), out.size(),
      "scans=%llu incomplete=%llu no_pose=%llu not_deskewed=%llu replaced=%llu integrated=%llu partial=%llu "
      "rejected=%llu points=%llu free=%llu obstacle=%llu infra=%llu inspected=%llu tree_bytes=%zu",
      (ull)c.scans, (ull)c.incomplete, (ull)c.no_pose, (ull)c.not_deskewed, (ull)c.replaced, (ull)counters_.integrated,
      (ull)counters_.partial, (ull)counters_.rejected, (ull)counters_.points, (ull)l.free, (ull)l.obstacle,
      (ull)l.infra_uninspected, (ull)l.infra_inspected, m.tree_bytes);
  if (n < 0) return 0;
  return static_cast<std::size_t>(n) < out.size() ? static_cast<std::size_t>(n) : out.size() - 1;
}

void MapIntegrateTask::writeTelemetry(exec::TimeUs now_us, log::FlightLogWriter& log) {
  char text[512];
  describe(text);
  log.write(now_us, log::KvRecord{"map", text});
}

}  // namespace gatsbi::firmware
