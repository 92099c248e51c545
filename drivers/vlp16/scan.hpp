#pragma once
// Scan assembly: cuts the point stream of consecutive packets into revolutions at the azimuth
// wrap, makes per-point timestamps continuous across the top of the hour, and optionally deskews
// each revolution with poses from a caller-supplied source (no clock is read here).
// Storage is claimed once at construction; adding points never allocates. Points beyond the
// configured capacity are dropped and counted.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "drivers/vlp16/decoder.hpp"

namespace gatsbi::vlp16 {

// One revolution at 300 rpm (the slowest rate, 5 Hz) in dual-return mode: 1507 packets/s × 0.2 s,
// rounded up to whole packets.
inline constexpr std::size_t kDefaultScanCapacityPoints = 302 * kPointsPerPacket;

// Rigid transform p' = R p + t, R row-major.
struct RigidTransform {
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> translation_m{0, 0, 0};

  std::array<double, 3> apply(const std::array<double, 3>& p) const;
  RigidTransform inverse() const;
  RigidTransform then(const RigidTransform& next) const;  // next ∘ this
};

// Pose of the sensor in some fixed frame at a sensor time (µs, the unwrapped scale of the scan).
class PoseSource {
 public:
  virtual ~PoseSource() = default;
  // False when no pose is known for that time (e.g. outside the pose history).
  virtual bool sensorPoseAt(double time_us, RigidTransform& sensor_to_fixed) const = 0;
};

struct DeskewResult {
  std::size_t corrected = 0;
  std::size_t missing_pose = 0;  // points left as measured because no pose was known
  bool reference_pose_missing = false;  // nothing was corrected
};

// Moves every point from the sensor frame at its own firing time into the sensor frame at
// reference_time_us, using the pose at both times. With pose_interval_us > 0 the points whose
// times fall in the same interval [k·T, (k+1)·T) share the pose at its middle (k + ½)·T: one pose
// lookup per interval instead of per firing, at most T/2 of time error per point.
DeskewResult deskew(std::span<Point> points, double reference_time_us, const PoseSource& poses, double pose_interval_us = 0.0);

struct Scan {
  std::span<Point> points;   // valid until the callback returns
  double start_time_us = 0;  // first point's time
  double end_time_us = 0;    // last point's time; the deskew reference
  std::uint64_t sequence = 0;  // 0, 1, 2, … in emission order
  bool complete = false;     // began and ended at the cut azimuth (the first and the flushed are not)
  bool deskewed = false;
  std::size_t dropped_points = 0;     // over capacity
  std::size_t deskew_missing_pose = 0;
};

class ScanSink {
 public:
  virtual ~ScanSink() = default;
  virtual void onScan(const Scan& scan) = 0;
};

struct ScanConfig {
  std::size_t capacity_points = kDefaultScanCapacityPoints;
  double cut_azimuth_deg = 0.0;  // revolutions start when the azimuth passes this angle
  // Deskew: 0 looks the pose up at each firing time; T > 0 once per interval of T µs (see deskew).
  double deskew_interval_us = 0.0;
};

struct ScanCounters {
  std::uint64_t scans = 0;
  std::uint64_t complete_scans = 0;
  std::uint64_t points_in = 0;
  std::uint64_t points_dropped = 0;  // over capacity
  std::uint64_t hour_wraps = 0;
  std::uint64_t deskew_missing_pose = 0;
};

class ScanAssembler {
 public:
  // poses may be null (no deskew); both must outlive the assembler.
  ScanAssembler(const ScanConfig& config, ScanSink& sink, const PoseSource* poses = nullptr);
  // Points of one packet, in packet order (the decoder's output). Times are µs past the hour; the
  // points handed to the sink carry them unwrapped (µs past the hour the stream began in).
  void addPoints(std::span<const Point> points);
  // Emits the points held so far as an incomplete scan (end of a recording, sensor restart).
  void flush();
  const ScanCounters& counters() const { return counters_; }
  std::size_t pendingPoints() const { return size_; }

  // What the points handed out so far were shifted by (a whole number of hours): a raw time past
  // the hour plus this is on the scans' unwrapped scale.
  double hourBaseUs() const { return hour_base_us_; }

 private:
  void emit(bool complete);
  double relativeAzimuth_deg(float azimuth_deg) const;

  ScanConfig config_;
  ScanSink& sink_;
  const PoseSource* poses_;
  std::unique_ptr<Point[]> storage_;
  std::size_t size_ = 0;
  std::size_t dropped_ = 0;
  bool started_at_cut_ = false;  // the current scan began at a wrap
  bool have_previous_ = false;
  double furthest_relative_deg_ = 0;  // of the current scan, from the cut angle
  double cut_time_us_ = 0;
  double previous_raw_time_us_ = 0;
  double hour_base_us_ = 0;
  std::uint64_t sequence_ = 0;
  ScanCounters counters_;
};

}  // namespace gatsbi::vlp16
