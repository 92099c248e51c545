#include "tools/sitl/world/lidar.hpp"

#include <cmath>
#include <numbers>

namespace gatsbi::sitl {
namespace {
constexpr double kDegPerRev = 360.0;
constexpr std::uint8_t kReflectivityInfrastructure = 90;
constexpr std::uint8_t kReflectivityObstacle = 35;

void putLe16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
}  // namespace

LinearSensorTrajectory::LinearSensorTrajectory(double t0_us, const SensorPose& p0, double t1_us, const SensorPose& p1)
    : t0_(t0_us), t1_(t1_us), p0_(p0), p1_(p1), q0_(p0.enu_from_sensor), q1_(p1.enu_from_sensor) {}

SensorPose LinearSensorTrajectory::poseAt(double t) const {
  if (t1_ <= t0_ || t <= t0_) return p0_;
  if (t >= t1_) return p1_;
  const double s = (t - t0_) / (t1_ - t0_);
  SensorPose p;
  p.position_enu_m = p0_.position_enu_m + s * (p1_.position_enu_m - p0_.position_enu_m);
  p.enu_from_sensor = q0_.slerp(s, q1_).toRotationMatrix();
  return p;
}

Vlp16Emulator::Vlp16Emulator(const World& world, const Vlp16Config& config) : world_(world), config_(config) {
  if (!(config_.rpm > 0)) config_.rpm = 600.0;
  if (config_.revolution_stride == 0) config_.revolution_stride = 1;
  for (unsigned l = 0; l < vlp16::kLaserCount; ++l) {
    const vlp16::SensorXyz d = vlp16::sensorXyz(1.0, l, 0.0);  // azimuth 0: (0, cos ω, sin ω)
    laser_cos_[l] = d.y_m;
    laser_sin_[l] = d.z_m;
  }
}

std::int64_t Vlp16Emulator::packetStartUs(std::uint64_t n) const {
  return std::llround(config_.start_time_us + static_cast<double>(n) * kPacketSpan_us);
}

double Vlp16Emulator::rotorDeg(double t) const {
  return config_.start_azimuth_deg + config_.rpm * kDegPerRev / 60e6 * (t - config_.start_time_us);
}

double Vlp16Emulator::nextPacketReadyUs() const {
  return static_cast<double>(packetStartUs(next_)) + vlp16::firingOffset_us(vlp16::ReturnMode::kStrongest, 11, 31);
}

bool Vlp16Emulator::nextPacket(double until_us, const SensorTrajectory& trajectory, Vlp16Packet& out) {
  for (;;) {
    if (nextPacketReadyUs() > until_us) return false;
    const std::uint64_t n = next_++;
    const double t0 = static_cast<double>(packetStartUs(n));
    const double turns = (rotorDeg(t0) - config_.start_azimuth_deg) / kDegPerRev;
    const auto revolution = static_cast<std::uint64_t>(std::max(0.0, std::floor(turns)));
    if (revolution % config_.revolution_stride != 0) {
      ++stats_.packets_skipped;
      continue;
    }
    encode(n, trajectory, out);
    out.revolution = revolution;
    return true;
  }
}

void Vlp16Emulator::encode(std::uint64_t n, const SensorTrajectory& trajectory, Vlp16Packet& out) {
  using namespace vlp16;
  const std::int64_t t_start = packetStartUs(n);
  out.sim_time_us = static_cast<double>(t_start);
  out.sequence = n;
  std::int64_t stamp = (t_start + config_.hour_offset_us) % static_cast<std::int64_t>(kMicrosecondsPerHour);
  if (stamp < 0) stamp += kMicrosecondsPerHour;

  // Block azimuths first: the decoder interpolates each channel's azimuth from them.
  fields_.return_mode = ReturnMode::kStrongest;
  fields_.timestamp_us = static_cast<std::uint32_t>(stamp);
  for (unsigned b = 0; b < kBlocksPerPacket; ++b) {
    const double t_block = static_cast<double>(t_start) + firingOffset_us(ReturnMode::kStrongest, b, 0);
    double az = std::fmod(rotorDeg(t_block), kDegPerRev);
    if (az < 0) az += kDegPerRev;
    long cdeg = std::lround(az * 100.0);
    if (cdeg >= kFullTurn_cdeg) cdeg -= kFullTurn_cdeg;
    fields_.blocks[b].azimuth_cdeg = static_cast<std::uint16_t>(cdeg);
  }

  std::uint8_t* p = out.bytes.data();
  for (unsigned b = 0; b < kBlocksPerPacket; ++b) {
    std::uint8_t* block = p + b * kBlockBytes;
    putLe16(block, kBlockFlag);
    putLe16(block + 2, fields_.blocks[b].azimuth_cdeg);
    for (unsigned seq = 0; seq < 2; ++seq) {
      // Pose of this firing sequence and of the next, for the position in between.
      const double t_seq = static_cast<double>(t_start) + firingOffset_us(ReturnMode::kStrongest, b, seq * kLaserCount);
      const SensorPose pose = trajectory.poseAt(t_seq);
      const SensorPose next = trajectory.poseAt(t_seq + kFiringCycle_us);
      const Vec3 velocity_m_per_us = (next.position_enu_m - pose.position_enu_m) / kFiringCycle_us;
      // The decoder's azimuth is linear in the laser within a sequence: one sincos for the first
      // laser and one for the step, then a rotation per laser (the same direction to 1e-15; two
      // sincos per ray were a tenth of a SITL run).
      const double az0_cdeg = interpolatedAzimuth_cdeg(fields_, b, seq * kLaserCount);
      double step_cdeg = interpolatedAzimuth_cdeg(fields_, b, seq * kLaserCount + 1) - az0_cdeg;
      if (step_cdeg < -0.5 * kFullTurn_cdeg) step_cdeg += kFullTurn_cdeg;  // wrapped past 360 deg
      const double step_rad = step_cdeg * (std::numbers::pi / 18000.0);
      const double cos_step = std::cos(step_rad), sin_step = std::sin(step_rad);
      double sin_az = std::sin(az0_cdeg * (std::numbers::pi / 18000.0)), cos_az = std::cos(az0_cdeg * (std::numbers::pi / 18000.0));
      for (unsigned l = 0; l < kLaserCount; ++l) {
        const unsigned c = seq * kLaserCount + l;
        const Vec3 d(laser_cos_[l] * sin_az, laser_cos_[l] * cos_az, laser_sin_[l]);  // sensorXyz(1, l, azimuth)
        const double s_next = sin_az * cos_step + cos_az * sin_step;
        cos_az = cos_az * cos_step - sin_az * sin_step;
        sin_az = s_next;
        const Vec3 dir = pose.enu_from_sensor * d;
        const Vec3 origin = pose.position_enu_m + velocity_m_per_us * (kLaserInterval_us * l);
        const RayHit hit = world_.raycast(origin, dir.normalized(), config_.max_range_m);
        ++stats_.rays;
        std::uint16_t raw = 0;
        std::uint8_t refl = 0;
        SurfaceTag label = SurfaceTag::kNone;
        if (!hit.hit) {
          ++stats_.misses;
        } else if (hit.distance_m < config_.min_range_m) {
          ++stats_.too_close;
        } else {
          const long q = std::lround(hit.distance_m / kDistanceUnit_m);
          if (q > 0 && q <= 0xFFFF) {
            raw = static_cast<std::uint16_t>(q);
            label = hit.tag;
            const double incidence = std::abs(hit.normal_enu.dot(dir));
            const double base = hit.tag == SurfaceTag::kInfrastructure ? kReflectivityInfrastructure : kReflectivityObstacle;
            refl = static_cast<std::uint8_t>(std::lround(base * (0.4 + 0.6 * incidence)));
            if (hit.tag == SurfaceTag::kInfrastructure) ++stats_.hits_infrastructure;
            else ++stats_.hits_obstacle;
          } else {
            ++stats_.misses;
          }
        }
        std::uint8_t* ch = block + 4 + 3 * c;
        putLe16(ch, raw);
        ch[2] = refl;
        out.labels[b * kChannelsPerBlock + c] = label;
      }
    }
  }
  std::uint8_t* tail = p + kTimestampOffset;
  tail[0] = static_cast<std::uint8_t>(stamp);
  tail[1] = static_cast<std::uint8_t>(stamp >> 8);
  tail[2] = static_cast<std::uint8_t>(stamp >> 16);
  tail[3] = static_cast<std::uint8_t>(stamp >> 24);
  p[kReturnModeOffset] = static_cast<std::uint8_t>(ReturnMode::kStrongest);
  p[kProductIdOffset] = kProductIdVlp16;
  ++stats_.packets;
}

}  // namespace gatsbi::sitl
