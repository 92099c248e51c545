#include "drivers/vlp16/scan.hpp"

#include <cmath>

namespace gatsbi::vlp16 {
namespace {
constexpr double kFullTurn_deg = 360.0;
constexpr double kHalfTurn_deg = 180.0;
// A firing time that jumps back by more than this is the top of the hour, not dual-return order.
constexpr double kHourWrapThreshold_us = kMicrosecondsPerHour / 2.0;
// Dual-return points fired before the cut may arrive this long after it (one block pair).
constexpr double kLatePointWindow_us = kBlockSpan_us;
}  // namespace

std::array<double, 3> RigidTransform::apply(const std::array<double, 3>& p) const {
  const auto& r = rotation;
  return {r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + translation_m[0],
          r[3] * p[0] + r[4] * p[1] + r[5] * p[2] + translation_m[1],
          r[6] * p[0] + r[7] * p[1] + r[8] * p[2] + translation_m[2]};
}

RigidTransform RigidTransform::inverse() const {
  RigidTransform inv;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) inv.rotation[i * 3 + j] = rotation[j * 3 + i];
  }
  const auto& r = inv.rotation;
  const auto& t = translation_m;
  inv.translation_m = {-(r[0] * t[0] + r[1] * t[1] + r[2] * t[2]), -(r[3] * t[0] + r[4] * t[1] + r[5] * t[2]),
                       -(r[6] * t[0] + r[7] * t[1] + r[8] * t[2])};
  return inv;
}

RigidTransform RigidTransform::then(const RigidTransform& next) const {
  RigidTransform out;
  const auto& a = next.rotation;
  const auto& b = rotation;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out.rotation[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
    }
  }
  out.translation_m = next.apply(translation_m);
  return out;
}

DeskewResult deskew(std::span<Point> points, double reference_time_us, const PoseSource& poses, double pose_interval_us) {
  const bool binned = pose_interval_us > 0 && std::isfinite(pose_interval_us);
  DeskewResult result;
  RigidTransform reference;
  if (!poses.sensorPoseAt(reference_time_us, reference)) {
    result.reference_pose_missing = true;
    result.missing_pose = points.size();
    return result;
  }
  const RigidTransform fixed_to_reference = reference.inverse();
  // Consecutive points often share a firing time (dual returns), so keep the last transform.
  bool have_cached = false;
  bool cached_ok = false;
  double cached_time_us = 0;
  RigidTransform point_to_reference;
  for (Point& p : points) {
    // The pose is taken at the point's own time, or with binning at the middle of its interval.
    const double key_us = binned ? std::floor(p.time_us / pose_interval_us) : p.time_us;
    if (!have_cached || key_us != cached_time_us) {
      RigidTransform at_point;
      cached_ok = poses.sensorPoseAt(binned ? (key_us + 0.5) * pose_interval_us : p.time_us, at_point);
      if (cached_ok) point_to_reference = at_point.then(fixed_to_reference);
      cached_time_us = key_us;
      have_cached = true;
    }
    if (!cached_ok) {
      ++result.missing_pose;
      continue;
    }
    const auto q = point_to_reference.apply({p.x_m, p.y_m, p.z_m});
    p.x_m = static_cast<float>(q[0]);
    p.y_m = static_cast<float>(q[1]);
    p.z_m = static_cast<float>(q[2]);
    ++result.corrected;
  }
  return result;
}

ScanAssembler::ScanAssembler(const ScanConfig& config, ScanSink& sink, const PoseSource* poses)
    : config_(config), sink_(sink), poses_(poses), storage_(new Point[config.capacity_points]) {}

double ScanAssembler::relativeAzimuth_deg(float azimuth_deg) const {
  double rel = std::fmod(static_cast<double>(azimuth_deg) - config_.cut_azimuth_deg, kFullTurn_deg);
  if (rel < 0) rel += kFullTurn_deg;
  return rel;
}

void ScanAssembler::addPoints(std::span<const Point> points) {
  for (const Point& in : points) {
    ++counters_.points_in;
    const double relative_deg = relativeAzimuth_deg(in.azimuth_deg);
    if (have_previous_) {
      if (in.time_us < previous_raw_time_us_ - kHourWrapThreshold_us) {
        hour_base_us_ += kMicrosecondsPerHour;
        ++counters_.hour_wraps;
      }
    }
    const double time_us = in.time_us + hour_base_us_;
    if (!have_previous_) {
      furthest_relative_deg_ = relative_deg;
    } else if (relative_deg < furthest_relative_deg_ - kHalfTurn_deg) {
      // Fell back by more than half a turn from the furthest azimuth: the cut angle was passed.
      emit(started_at_cut_);
      started_at_cut_ = true;
      cut_time_us_ = time_us;
      furthest_relative_deg_ = relative_deg;
    } else if (relative_deg > furthest_relative_deg_ + kHalfTurn_deg && started_at_cut_ &&
               time_us - cut_time_us_ < kLatePointWindow_us) {
      // Dual-return order: the strongest-return block of the pair that straddles the cut comes
      // after its last-return block has crossed. It stays in this scan (its time is right) but
      // must not move the furthest azimuth, or the next point would look like another cut.
    } else if (relative_deg > furthest_relative_deg_) {
      furthest_relative_deg_ = relative_deg;
    }
    have_previous_ = true;
    previous_raw_time_us_ = in.time_us;
    if (size_ == config_.capacity_points) {
      ++dropped_;
      ++counters_.points_dropped;
      continue;
    }
    Point& out = storage_[size_++];
    out = in;
    out.time_us = time_us;
  }
}

void ScanAssembler::flush() {
  emit(false);
  started_at_cut_ = false;
  have_previous_ = false;
}

void ScanAssembler::emit(bool complete) {
  if (size_ == 0 && dropped_ == 0) return;
  Scan scan;
  scan.points = std::span<Point>(storage_.get(), size_);
  if (size_ > 0) {
    scan.start_time_us = storage_[0].time_us;
    scan.end_time_us = storage_[size_ - 1].time_us;
    // Dual-return order is not strictly monotonic in time; take the true extremes.
    for (const Point& p : scan.points) {
      if (p.time_us < scan.start_time_us) scan.start_time_us = p.time_us;
      if (p.time_us > scan.end_time_us) scan.end_time_us = p.time_us;
    }
  }
  scan.sequence = sequence_++;
  scan.complete = complete;
  scan.dropped_points = dropped_;
  if (poses_ != nullptr && size_ > 0) {
    const DeskewResult d = deskew(scan.points, scan.end_time_us, *poses_, config_.deskew_interval_us);
    scan.deskewed = d.corrected > 0;
    scan.deskew_missing_pose = d.missing_pose;
    counters_.deskew_missing_pose += d.missing_pose;
  }
  ++counters_.scans;
  if (complete) ++counters_.complete_scans;
  sink_.onScan(scan);
  size_ = 0;
  dropped_ = 0;
}

}  // namespace gatsbi::vlp16
