#include "firmware/map_integrate.hpp"

#include <cmath>
#include <cstdio>

#include "core/log/records.hpp"

namespace gatsbi::firmware {

vlp16::RigidTransform lidarMountInBody() {
  vlp16::RigidTransform m;
  // Columns are the sensor axes in the body (FLU): x right = −y, y forward = +x, z up = +z.
  m.rotation = {0, 1, 0,  //
                -1, 0, 0,  //
                0, 0, 1};
  m.translation_m = {0, 0, 0.15};
  return m;
}

void PoseHistory::sample(const mavlink::VehicleState& v) {
  if (!v.position_valid || v.position_time_us == last_time_us_) return;
  last_time_us_ = v.position_time_us;
  Sample& s = ring_[head_];
  s.t_us = v.position_time_us;
  s.pos = {v.pos_enu_m.x, v.pos_enu_m.y, v.pos_enu_m.z};
  s.yaw = v.yaw_valid ? v.yaw_enu_rad : 0.0;
  head_ = (head_ + 1) % kCapacity;
  if (count_ < kCapacity) ++count_;
}

void PoseHistory::observeScanEnd(double sensor_end_us, exec::TimeUs now_us) {
  const double estimate = static_cast<double>(now_us) - sensor_end_us;
  if (!have_offset_ || std::fabs(estimate - offset_us_) > 1e6) {
    offset_us_ = estimate;
    have_offset_ = true;
  } else if (estimate < offset_us_) {
    offset_us_ = estimate;
  }
}

bool PoseHistory::sensorPoseAt(double sensor_time_us, vlp16::RigidTransform& sensor_to_world) const {
  if (!have_offset_ || count_ == 0) return false;
  const double t = sensor_time_us + offset_us_;
  const Sample& first = at(0);
  const Sample& last = at(count_ - 1);
  Eigen::Vector3d pos;
  double yaw;
  if (t <= static_cast<double>(first.t_us)) {
    if (static_cast<double>(first.t_us) - t > kMaxExtrapolationUs) return false;
    pos = first.pos;
    yaw = first.yaw;
  } else if (t >= static_cast<double>(last.t_us)) {
    const double ahead = t - static_cast<double>(last.t_us);
    if (ahead > kMaxExtrapolationUs) return false;
    pos = last.pos;
    yaw = last.yaw;
    if (count_ >= 2) {  // constant velocity from the last two samples
      const Sample& prev = at(count_ - 2);
      const double dt = static_cast<double>(last.t_us - prev.t_us);
      if (dt > 0) {
        pos += (last.pos - prev.pos) * (ahead / dt);
        double dyaw = std::remainder(last.yaw - prev.yaw, 2 * M_PI);
        yaw += dyaw * (ahead / dt);
      }
    }
  } else {
    // Binary search for the bracketing pair.
    std::size_t lo = 0, hi = count_ - 1;
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      if (static_cast<double>(at(mid).t_us) <= t) lo = mid; else hi = mid;
    }
    const Sample& a = at(lo);
    const Sample& b = at(hi);
    const double span = static_cast<double>(b.t_us - a.t_us);
    const double f = span > 0 ? (t - static_cast<double>(a.t_us)) / span : 0.0;
    pos = a.pos + (b.pos - a.pos) * f;
    yaw = a.yaw + std::remainder(b.yaw - a.yaw, 2 * M_PI) * f;
  }
  vlp16::RigidTransform body;
  const double c = std::cos(yaw), s = std::sin(yaw);
  body.rotation = {c, -s, 0, s, c, 0, 0, 0, 1};
  body.translation_m = {pos.x(), pos.y(), pos.z()};
  sensor_to_world = mount_.then(body);
  return true;
}

MapScanSink::MapScanSink(const exec::Clock& clock, ScanCounterSink& counter, PoseHistory& poses, PointLabels* labels,
                         std::size_t capacity_points)
    : clock_(clock), counter_(counter), poses_(poses), labels_(labels), points_(capacity_points),
      classes_(labels != nullptr ? capacity_points : 0) {}

void MapScanSink::onScan(const vlp16::Scan& scan) {
  counter_.onScan(scan);
  ++counters_.scans;
  poses_.observeScanEnd(scan.end_time_us, clock_.nowUs());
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
  if (labels_ != nullptr) labels_->classify(scan.points.first(n), std::span<map::PointClass>(classes_).first(n));
  origin_ = {to_world.translation_m[0], to_world.translation_m[1], to_world.translation_m[2]};
  size_ = n;
  pending_ = true;
  ++counters_.accepted;
}

map::ScanInput MapScanSink::pendingInput() const {
  map::ScanInput in;
  in.origin_enu_m = origin_;
  in.points_enu_m = std::span<const Eigen::Vector3f>(points_).first(size_);
  if (labels_ != nullptr) in.classes = std::span<const map::PointClass>(classes_).first(size_);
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
