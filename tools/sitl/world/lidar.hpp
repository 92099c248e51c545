#pragma once
// VLP-16 emulator: ray casts the 16 lasers of a Velodyne VLP-16 into a World with the sensor's
// real firing timing and emits real 1206-byte data packets (strongest return, product 0x22), so
// SITL feeds the flight decoder the bytes the sensor would send. Beside each packet it hands out the
// label of every channel (infrastructure / obstacle / none), in packet order, for segmentation.
//
// Timing (VLP-16 manual): a firing sequence every 55.296 µs, laser n fires 2.304·n µs into it; a
// block holds two sequences (110.592 µs), a packet 12 blocks (1327.104 µs, 753.5 packets/s). The
// rotation rate sets the azimuth step (600 rpm: 0.1991° a sequence). Block azimuths are the rounded
// rotor angle at the block's first firing; each ray is cast along the azimuth the decoder will
// interpolate (drivers/vlp16's own functions), at the pose of its firing sequence (position
// interpolated linearly to the next sequence, so straight-line motion is exact).
#include <array>
#include <cstdint>

#include <Eigen/Geometry>

#include "drivers/vlp16/decoder.hpp"
#include "tools/sitl/world/world.hpp"

namespace gatsbi::sitl {

// Sensor frame as the decoder reports points: x right, y forward (azimuth 0), z up (rotor axis).
struct SensorPose {
  Vec3 position_enu_m = Vec3::Zero();
  Eigen::Matrix3d enu_from_sensor = Eigen::Matrix3d::Identity();
};

class SensorTrajectory {
 public:
  virtual ~SensorTrajectory() = default;
  virtual SensorPose poseAt(double sim_time_us) const = 0;
};

class FixedSensorPose final : public SensorTrajectory {
 public:
  explicit FixedSensorPose(SensorPose pose) : pose_(pose) {}
  SensorPose poseAt(double) const override { return pose_; }

 private:
  SensorPose pose_;
};

// Constant velocity between two poses (rotation slerped), clamped outside [t0, t1].
class LinearSensorTrajectory final : public SensorTrajectory {
 public:
  LinearSensorTrajectory(double t0_us, const SensorPose& p0, double t1_us, const SensorPose& p1);
  SensorPose poseAt(double sim_time_us) const override;

 private:
  double t0_, t1_;
  SensorPose p0_, p1_;
  Eigen::Quaterniond q0_, q1_;
};

struct Vlp16Config {
  double rpm = 600.0;              // 300–1200 on the real sensor; 600 → 10 Hz, 0.2° steps
  double max_range_m = 100.0;      // beyond it: no return (distance 0)
  double min_range_m = 0.4;        // closer returns are dropped, as the sensor does
  double start_azimuth_deg = 0.0;  // rotor angle at start_time_us
  double start_time_us = 0.0;      // sim time of the first firing of the first packet
  std::int64_t hour_offset_us = 0; // packet timestamp = (sim µs + offset) mod 1 h
  std::uint32_t revolution_stride = 1;  // emit one revolution in N; the others are skipped, not cast
};

struct Vlp16Packet {
  std::array<std::uint8_t, vlp16::kDataPacketBytes> bytes{};
  std::array<SurfaceTag, vlp16::kPointsPerPacket> labels{};  // index = block · 32 + channel
  double sim_time_us = 0;       // first firing of block 0 (= decoded timestamp − hour offset)
  std::uint64_t sequence = 0;   // packet number since start, skipped ones included
  std::uint64_t revolution = 0;
};

struct Vlp16Stats {
  std::uint64_t packets = 0;
  std::uint64_t packets_skipped = 0;  // by revolution_stride
  std::uint64_t rays = 0;
  std::uint64_t hits_infrastructure = 0;
  std::uint64_t hits_obstacle = 0;
  std::uint64_t misses = 0;
  std::uint64_t too_close = 0;
};

class Vlp16Emulator {
 public:
  static constexpr double kPacketSpan_us = vlp16::kBlocksPerPacket * vlp16::kBlockSpan_us;  // 1327.104

  Vlp16Emulator(const World& world, const Vlp16Config& config = {});

  // Sim time of the last firing of the next packet: it can be emitted once the clock reaches it.
  double nextPacketReadyUs() const;
  // Ray casts and encodes the next packet (skipping the revolutions the stride leaves out) if it is
  // complete by until_us; false otherwise.
  bool nextPacket(double until_us, const SensorTrajectory& trajectory, Vlp16Packet& out);
  // All packets complete by until_us, each handed to sink(const Vlp16Packet&). Returns the count.
  template <class Sink>
  std::size_t emitUntil(double until_us, const SensorTrajectory& trajectory, Sink&& sink) {
    std::size_t n = 0;
    while (nextPacket(until_us, trajectory, scratch_)) {
      sink(static_cast<const Vlp16Packet&>(scratch_));
      ++n;
    }
    return n;
  }

  const Vlp16Stats& stats() const { return stats_; }
  const Vlp16Config& config() const { return config_; }
  double packetsPerSecond() const { return 1e6 / kPacketSpan_us; }

 private:
  std::int64_t packetStartUs(std::uint64_t n) const;  // integer µs, as the timestamp field holds
  double rotorDeg(double sim_time_us) const;
  void encode(std::uint64_t n, const SensorTrajectory& trajectory, Vlp16Packet& out);

  const World& world_;
  Vlp16Config config_;
  std::uint64_t next_ = 0;
  Vlp16Stats stats_;
  Vlp16Packet scratch_;
  vlp16::DataPacket fields_;
  std::array<double, vlp16::kLaserCount> laser_cos_{}, laser_sin_{};  // each laser's elevation
};

}  // namespace gatsbi::sitl
