#include "drivers/vlp16/decoder.hpp"

#include <cmath>
#include <numbers>

#include "drivers/vlp16/bytes.hpp"

namespace gatsbi::vlp16 {
namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kCdegToRad = std::numbers::pi / 18000.0;

bool isDual(ReturnMode mode) { return mode == ReturnMode::kDual; }
}  // namespace

const char* toString(PacketError error) {
  switch (error) {
    case PacketError::kNone: return "none";
    case PacketError::kWrongSize: return "wrong_size";
    case PacketError::kBadBlockFlag: return "bad_block_flag";
    case PacketError::kAzimuthOutOfRange: return "azimuth_out_of_range";
    case PacketError::kTimestampOutOfRange: return "timestamp_out_of_range";
    case PacketError::kUnknownReturnMode: return "unknown_return_mode";
    case PacketError::kWrongProduct: return "wrong_product";
    case PacketError::kDualAzimuthMismatch: return "dual_azimuth_mismatch";
  }
  return "unknown";
}

std::uint64_t DataPacketCounters::rejectedTotal() const {
  std::uint64_t total = 0;
  for (std::uint64_t n : rejected) total += n;
  return total;
}

PacketError parseDataPacket(std::span<const std::uint8_t> bytes, DataPacket& out) {
  if (bytes.size() != kDataPacketBytes) return PacketError::kWrongSize;
  const std::uint8_t* p = bytes.data();
  // Factory bytes first: a packet from another sensor model should say so, not "bad flag".
  const std::uint8_t mode = p[kReturnModeOffset];
  if (mode != static_cast<std::uint8_t>(ReturnMode::kStrongest) &&
      mode != static_cast<std::uint8_t>(ReturnMode::kLast) && mode != static_cast<std::uint8_t>(ReturnMode::kDual)) {
    return PacketError::kUnknownReturnMode;
  }
  if (p[kProductIdOffset] != kProductIdVlp16) return PacketError::kWrongProduct;
  out.return_mode = static_cast<ReturnMode>(mode);
  out.product_id = p[kProductIdOffset];
  out.timestamp_us = bytes::le32(p + kTimestampOffset);
  if (out.timestamp_us >= kMicrosecondsPerHour) return PacketError::kTimestampOutOfRange;

  for (std::size_t b = 0; b < kBlocksPerPacket; ++b) {
    const std::uint8_t* block = p + b * kBlockBytes;
    if (bytes::le16(block) != kBlockFlag) return PacketError::kBadBlockFlag;
    DataBlock& db = out.blocks[b];
    db.azimuth_cdeg = bytes::le16(block + 2);
    if (db.azimuth_cdeg >= kFullTurn_cdeg) return PacketError::kAzimuthOutOfRange;
    const std::uint8_t* ch = block + 4;
    for (std::size_t c = 0; c < kChannelsPerBlock; ++c, ch += 3) {
      db.distance_2mm[c] = bytes::le16(ch);
      db.reflectivity[c] = ch[2];
    }
  }
  if (isDual(out.return_mode)) {
    for (std::size_t b = 0; b < kBlocksPerPacket; b += 2) {
      if (out.blocks[b].azimuth_cdeg != out.blocks[b + 1].azimuth_cdeg) return PacketError::kDualAzimuthMismatch;
    }
  }
  return PacketError::kNone;
}

double firingOffset_us(ReturnMode mode, unsigned block, unsigned channel) {
  const unsigned timing_block = isDual(mode) ? (block & ~1u) / 2u : block;
  const unsigned sequence = 2u * timing_block + channel / kLaserCount;
  return kFiringCycle_us * sequence + kLaserInterval_us * laserId(channel);
}

int azimuthStep_cdeg(const DataPacket& packet, unsigned block) {
  const unsigned stride = isDual(packet.return_mode) ? 2u : 1u;
  unsigned first = block - block % stride;  // first block of the pair in dual mode
  if (first + stride >= kBlocksPerPacket) first -= stride;  // last one reuses the previous step
  int step = static_cast<int>(packet.blocks[first + stride].azimuth_cdeg) - static_cast<int>(packet.blocks[first].azimuth_cdeg);
  if (step < 0) step += kFullTurn_cdeg;
  return step;
}

double interpolatedAzimuth_cdeg(const DataPacket& packet, unsigned block, unsigned channel) {
  const double within_block_us = kFiringCycle_us * (channel / kLaserCount) + kLaserInterval_us * laserId(channel);
  double azimuth = packet.blocks[block].azimuth_cdeg + azimuthStep_cdeg(packet, block) * within_block_us / kBlockSpan_us;
  if (azimuth >= kFullTurn_cdeg) azimuth -= kFullTurn_cdeg;
  return azimuth;
}

namespace {
// cos and sin of each laser's vertical angle, computed once with the same expressions as before,
// so points are bit-identical; one sincos per point is left, for the azimuth.
struct LaserTrig {
  std::array<double, kLaserCount> cos_omega{}, sin_omega{};
  LaserTrig() {
    for (unsigned l = 0; l < kLaserCount; ++l) {
      const double omega = kVerticalAngle_deg[l] * kDegToRad;
      cos_omega[l] = std::cos(omega);
      sin_omega[l] = std::sin(omega);
    }
  }
};
const LaserTrig kLaserTrig;
}  // namespace

SensorXyz sensorXyz(double distance_m, unsigned laser_id, double azimuth_cdeg) {
  const unsigned l = laser_id % kLaserCount;
  const double alpha = azimuth_cdeg * kCdegToRad;
  const double horizontal = distance_m * kLaserTrig.cos_omega[l];
  return {horizontal * std::sin(alpha), horizontal * std::cos(alpha), distance_m * kLaserTrig.sin_omega[l]};
}

ReturnTag returnTag(ReturnMode mode, unsigned block) {
  switch (mode) {
    case ReturnMode::kStrongest: return ReturnTag::kStrongest;
    case ReturnMode::kLast: return ReturnTag::kLast;
    case ReturnMode::kDual: return (block % 2u == 0u) ? ReturnTag::kLast : ReturnTag::kStrongest;
  }
  return ReturnTag::kStrongest;
}

DecodeResult PacketDecoder::decode(std::span<const std::uint8_t> bytes, PacketPoints out) {
  DecodeResult result;
  result.error = parseDataPacket(bytes, packet_);
  if (result.error != PacketError::kNone) {
    ++counters_.rejected[static_cast<std::size_t>(result.error)];
    return result;
  }
  ++counters_.accepted;
  result.return_mode = packet_.return_mode;
  result.timestamp_us = packet_.timestamp_us;
  const bool dual = isDual(packet_.return_mode);
  std::size_t n = 0;
  for (unsigned b = 0; b < kBlocksPerPacket; ++b) {
    const DataBlock& block = packet_.blocks[b];
    for (unsigned c = 0; c < kChannelsPerBlock; ++c) {
      const std::uint16_t raw = block.distance_2mm[c];
      if (raw == 0 && !options_.keep_no_return) {
        ++counters_.no_return_dropped;
        continue;
      }
      ReturnTag tag = returnTag(packet_.return_mode, b);
      if (dual && options_.merge_dual_duplicates) {
        // Even block = last return, odd block = strongest. When the pair reports the same return,
        // the last-return point stands for both and the strongest copy is dropped.
        const DataBlock& partner = packet_.blocks[b ^ 1u];
        if (partner.distance_2mm[c] == raw && partner.reflectivity[c] == block.reflectivity[c]) {
          if (b % 2u == 1u) {
            ++counters_.dual_duplicates_merged;
            continue;
          }
          tag = ReturnTag::kStrongestAndLast;
        }
      }
      const unsigned laser = laserId(c);
      const double distance_m = raw * kDistanceUnit_m;
      const double azimuth_cdeg = interpolatedAzimuth_cdeg(packet_, b, c);
      const SensorXyz xyz = sensorXyz(distance_m, laser, azimuth_cdeg);
      Point& pt = out[n++];
      pt.time_us = packet_.timestamp_us + firingOffset_us(packet_.return_mode, b, c);
      pt.x_m = static_cast<float>(xyz.x_m);
      pt.y_m = static_cast<float>(xyz.y_m);
      pt.z_m = static_cast<float>(xyz.z_m);
      pt.distance_m = static_cast<float>(distance_m);
      pt.azimuth_deg = static_cast<float>(azimuth_cdeg / 100.0);
      if (pt.azimuth_deg >= 360.0f) pt.azimuth_deg = 0.0f;  // float rounding just below 36000 cdeg
      pt.laser_id = static_cast<std::uint8_t>(laser);
      pt.reflectivity = block.reflectivity[c];
      pt.tag = tag;
    }
  }
  counters_.points_out += n;
  result.point_count = n;
  return result;
}

}  // namespace gatsbi::vlp16
