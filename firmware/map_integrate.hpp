#pragma once
// Map integration: revolutions from the VLP-16 receiver, deskewed with the vehicle's pose history
// (from the autopilot link's odometry), placed in the world frame (ENU = the link's local frame)
// and integrated into the core/map SemanticMap by the fixed-rate `map_integrate` task.
//
//   lidar_rx (100 Hz)      LidarRxShell: samples link.vehicle() into PoseHistory, then one
//                          receiver poll; the assembler deskews each revolution with PoseHistory
//                          and hands it to MapScanSink, which transforms it to the world frame and
//                          keeps the latest complete one (a newer one replaces an unintegrated one,
//                          counted as `replaced`).
//   map_integrate (10 Hz)  MapIntegrateTask: integrates the pending scan (at most one per run).
//
// Point classes: flight has none (PlatformIo::point_labels null): points are segmented by
// core/map's options (map.ground_height_m; everything else obstacle). SITL hands a PointLabels
// that looks the emulator's labels up by firing time (tools/sitl/runner/labels.hpp).
//
// Attitude: the sensor pose uses the vehicle's full attitude (VehicleState::enu_from_flu, from
// ATTITUDE / ODOMETRY, converted to ENU by the link). Position and attitude are kept on their own
// timelines (position_time_us, attitude_time_us): the autopilot streams them as different messages
// at different phases, and pairing a fresh position with the attitude of an older message would
// lag the attitude by up to a stream period (1.6 rad/s × 33 ms ≈ 3° of yaw). Each is interpolated
// (linearly / by slerp) or extrapolated (last two samples' velocity / angular rate) on its own.
// Before any attitude arrived, a yaw-only rotation (yaw_enu_rad, else identity) is recorded at the
// position's time instead.
//
// Sensor time vs our clock: the VLP-16 stamps µs past the hour (its own clock, PPS-synchronised in
// flight). The offset to our clock is estimated as the smallest (clock after a poll − last firing
// of the newest packet it read) seen, reset when it jumps by more than a second (sensor restart,
// clock step). Packets come every 1.33 ms, so the bound is tight; a revolution's end, read by a
// 100 Hz task, can be up to 10 ms old at the same phase every revolution (600 rpm), and that lag
// put the whole scan 10 ms late: 1 degree of yaw at the 92 degree/s turn rate, 0.3 m at 20 m.
//
// Memory: every buffer is sized at construction (scan capacity of the receiver); no allocation per
// scan except inside SemanticMap's tree (bounded by its share).
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/exec/clock.hpp"
#include "core/exec/scheduler.hpp"
#include "core/config/params.hpp"
#include "core/log/writer.hpp"
#include "core/map/semantic_map.hpp"
#include "drivers/mavlink/link.hpp"
#include "drivers/vlp16/receiver.hpp"
#include "drivers/vlp16/scan.hpp"
#include "firmware/flight_tasks.hpp"

namespace gatsbi::firmware {

// Where the VLP-16 sits on the vehicle (lidar.mount_*). Sensor frame: x right, y azimuth 0, z the
// spin axis; body FLU. With every angle 0 the sensor is upright with azimuth 0 forward; yaw turns
// it about the body's up axis first, then the spin axis tilts toward the right (roll) and toward
// the front (pitch). The SITL runner places the emulated sensor with the same transform.
vlp16::RigidTransform lidarMountInBody(const config::Params::Lidar& lidar);

// Per-point source classes, from a side channel (SITL only). Fills out[i] for points[i].
class PointLabels {
 public:
  virtual void classify(std::span<const vlp16::Point> points, std::span<map::PointClass> out) = 0;

 protected:
  ~PointLabels() = default;
};

// Recent vehicle poses (our clock) → sensor poses in the world frame at sensor times.
class PoseHistory final : public vlp16::PoseSource {
 public:
  static constexpr std::size_t kCapacity = 256;      // per timeline: ≥ 1.9 s of 30 Hz ODOMETRY + 100 Hz ATTITUDE
  static constexpr double kMaxExtrapolationUs = 150'000;

  explicit PoseHistory(const vlp16::RigidTransform& mount) : mount_(mount) {}
  // Records the link's latest pose when it is new.
  void sample(const mavlink::VehicleState& v);
  // Something stamped sensor_time_us (a scan's end, a packet's last firing) had arrived by our
  // clock now_us: now_us - sensor_time_us bounds the offset from above; the smallest bound is kept.
  void observeSensorTime(double sensor_time_us, exec::TimeUs now_us);
  bool sensorPoseAt(double sensor_time_us, vlp16::RigidTransform& sensor_to_world) const override;
  bool haveOffset() const { return have_offset_; }
  double offsetUs() const { return offset_us_; }
  std::size_t size() const { return positions_.count; }
  std::size_t attitudeSamples() const { return attitudes_.count; }

 private:
  // A fixed-capacity ring of (time, value) samples, oldest first through at().
  template <class T>
  struct Timeline {
    struct Sample {
      exec::TimeUs t_us = 0;
      T value{};
    };
    std::array<Sample, kCapacity> ring{};
    std::size_t head = 0;  // next write
    std::size_t count = 0;
    exec::TimeUs last_time_us = -1;
    void push(exec::TimeUs t_us, const T& value);
    const Sample& at(std::size_t i) const { return ring[(head + kCapacity - count + i) % kCapacity]; }
  };
  // The value at our clock t_us; false when t is more than kMaxExtrapolationUs outside the samples.
  static bool positionAt(const Timeline<Eigen::Vector3d>& tl, double t_us, Eigen::Vector3d& out);
  static bool attitudeAt(const Timeline<Eigen::Quaterniond>& tl, double t_us, Eigen::Quaterniond& out);

  vlp16::RigidTransform mount_;
  Timeline<Eigen::Vector3d> positions_{};
  Timeline<Eigen::Quaterniond> attitudes_{};  // ENU from body FLU, unit
  bool have_offset_ = false;
  double offset_us_ = 0;  // clock = sensor + offset
};

struct MapSinkCounters {
  std::uint64_t scans = 0;             // every revolution seen
  std::uint64_t incomplete = 0;        // first / flushed partial revolutions: not integrated
  std::uint64_t not_deskewed = 0;      // no pose for some points (integrated as measured)
  std::uint64_t no_pose = 0;           // no pose at the scan's end: not integrated
  std::uint64_t accepted = 0;          // handed to map_integrate
  std::uint64_t replaced = 0;          // a newer scan arrived before the pending one was integrated
  std::uint64_t no_return_points = 0;  // beams with no return placed at lidar.no_return_free_m
};

// The lidar's scan sink: counts (ScanCounterSink), deskews (via the receiver), places in the world.
// With no_return_free_m > 0 (lidar.no_return_free_m; the receiver must keep no-return channels) a
// beam that returned nothing becomes a PointClass::kNoReturn point that far along the beam: the
// map carves it free and occupies nothing. Without it, the sky a VLP-16 looks into beside a
// structure stays unknown, and so does all space above the sensor's +15 deg.
class MapScanSink final : public vlp16::ScanSink {
 public:
  MapScanSink(const exec::Clock& clock, ScanCounterSink& counter, PoseHistory& poses, PointLabels* labels,
              std::size_t capacity_points, double no_return_free_m = 0.0);
  void onScan(const vlp16::Scan& scan) override;

  bool pending() const { return pending_; }
  map::ScanInput pendingInput() const;
  void consume() { pending_ = false; }
  const MapSinkCounters& counters() const { return counters_; }

 private:
  const exec::Clock& clock_;
  ScanCounterSink& counter_;
  PoseHistory& poses_;
  PointLabels* labels_;
  double no_return_free_m_ = 0.0;
  std::vector<Eigen::Vector3f> points_;
  std::vector<map::PointClass> classes_;
  std::size_t size_ = 0;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  bool pending_ = false;
  MapSinkCounters counters_{};
};

// lidar_rx: pose sample, then one receiver poll; the newest packet it read bounds the sensor's
// clock offset (PoseHistory::observeSensorTime).
class LidarRxShell final : public exec::Task {
 public:
  LidarRxShell(const exec::Clock& clock, vlp16::Vlp16Receiver& receiver, PoseHistory& poses, const mavlink::AutopilotLink& link)
      : clock_(clock), receiver_(receiver), poses_(poses), link_(link) {}
  void run(exec::Budget& budget) override {
    poses_.sample(link_.vehicle());
    const vlp16::PollResult r = receiver_.poll(&budget);
    if (r.newest_valid) poses_.observeSensorTime(r.newest_end_us, clock_.nowUs());
  }

 private:
  const exec::Clock& clock_;
  vlp16::Vlp16Receiver& receiver_;
  PoseHistory& poses_;
  const mavlink::AutopilotLink& link_;
};

struct MapTaskCounters {
  std::uint64_t integrated = 0;
  std::uint64_t partial = 0;
  std::uint64_t rejected = 0;
  std::uint64_t points = 0;
};

// map_integrate (fixed, 10 Hz): the pending scan into the map.
class MapIntegrateTask final : public exec::Task, public TelemetrySource {
 public:
  MapIntegrateTask(MapScanSink& sink, map::SemanticMap& map) : sink_(sink), map_(map) {}
  void run(exec::Budget&) override;
  void writeTelemetry(exec::TimeUs now_us, log::FlightLogWriter& log) override;
  std::size_t describe(std::span<char> out) const;
  const MapTaskCounters& counters() const { return counters_; }

 private:
  MapScanSink& sink_;
  map::SemanticMap& map_;
  MapTaskCounters counters_{};
};

}  // namespace gatsbi::firmware
