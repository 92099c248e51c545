#pragma once
// VLP-16 data packet (UDP payload, 1206 bytes): validation, raw fields, firing geometry and
// conversion to points. Bytes in, points out; no sockets, no files, no clocks, no allocation.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace gatsbi::vlp16 {

// ---- Protocol constants (VLP-16 user manual, "Data Packet Structure" and "Timing") ----
inline constexpr std::size_t kDataPacketBytes = 1206;
inline constexpr std::size_t kBlocksPerPacket = 12;
inline constexpr std::size_t kBlockBytes = 100;  // flag 2 + azimuth 2 + 32 × 3
inline constexpr std::size_t kChannelsPerBlock = 32;
inline constexpr std::size_t kLaserCount = 16;
inline constexpr std::size_t kPointsPerPacket = kBlocksPerPacket * kChannelsPerBlock;  // 384
inline constexpr std::size_t kTimestampOffset = kBlocksPerPacket * kBlockBytes;     // 1200
inline constexpr std::size_t kReturnModeOffset = kTimestampOffset + 4;              // 1204
inline constexpr std::size_t kProductIdOffset = kReturnModeOffset + 1;              // 1205
inline constexpr std::uint16_t kBlockFlag = 0xEEFF;  // bytes FF EE, read little-endian
inline constexpr std::uint8_t kProductIdVlp16 = 0x22;
inline constexpr std::uint16_t kFullTurn_cdeg = 36000;
inline constexpr std::uint32_t kMicrosecondsPerHour = 3'600'000'000u;
inline constexpr double kDistanceUnit_m = 0.002;
inline constexpr double kFiringCycle_us = 55.296;  // one firing sequence of the 16 lasers
inline constexpr double kLaserInterval_us = 2.304;
inline constexpr double kBlockSpan_us = 2.0 * kFiringCycle_us;  // a block holds two sequences
// Vertical angle of laser id 0..15, degrees (interleaved −15, 1, −13, 3, …, −1, 15).
inline constexpr std::array<int, kLaserCount> kVerticalAngle_deg = {-15, 1, -13, 3,  -11, 5,  -9, 7,
                                                                    -7,  9, -5,  11, -3,  13, -1, 15};

enum class ReturnMode : std::uint8_t { kStrongest = 0x37, kLast = 0x38, kDual = 0x39 };

// Bit mask: a merged dual-return duplicate is both the strongest and the last return.
enum class ReturnTag : std::uint8_t { kStrongest = 1, kLast = 2, kStrongestAndLast = 3 };

// Why a data packet was rejected. Values index DataPacketCounters::rejected.
enum class PacketError : std::uint8_t {
  kNone = 0,
  kWrongSize,             // payload is not 1206 bytes
  kBadBlockFlag,          // a block does not start with FF EE
  kAzimuthOutOfRange,     // azimuth ≥ 36000 cdeg
  kTimestampOutOfRange,   // µs past the hour ≥ 3.6e9
  kUnknownReturnMode,     // factory byte not 0x37 / 0x38 / 0x39
  kWrongProduct,          // factory byte not 0x22 (VLP-16)
  kDualAzimuthMismatch,   // dual mode, the two blocks of a pair disagree on azimuth
};
inline constexpr std::size_t kPacketErrorCount = 8;
const char* toString(PacketError error);

// Raw fields of one validated packet, in sensor units.
struct DataBlock {
  std::uint16_t azimuth_cdeg = 0;
  std::array<std::uint16_t, kChannelsPerBlock> distance_2mm{};  // 0 = no return
  std::array<std::uint8_t, kChannelsPerBlock> reflectivity{};
};
struct DataPacket {
  std::array<DataBlock, kBlocksPerPacket> blocks{};
  std::uint32_t timestamp_us = 0;  // µs past the top of the hour, first firing of block 0
  ReturnMode return_mode = ReturnMode::kStrongest;
  std::uint8_t product_id = kProductIdVlp16;
};

// Validates and unpacks; `out` is only meaningful when kNone is returned.
PacketError parseDataPacket(std::span<const std::uint8_t> bytes, DataPacket& out);

// ---- Geometry, shared by the point decoder and the CSV tool so both say the same thing ----
inline constexpr unsigned laserId(unsigned channel) { return channel % kLaserCount; }
// Firing time of (block, channel) after the packet timestamp. In dual mode a block pair shares
// its timing: sequence index = 2 × (block / 2) + channel / 16.
double firingOffset_us(ReturnMode mode, unsigned block, unsigned channel);
// Block azimuth plus the fraction of the azimuth step to the next block (pair) that has elapsed at
// the firing; the last block (pair) reuses the previous step. Result in [0, 36000).
double interpolatedAzimuth_cdeg(const DataPacket& packet, unsigned block, unsigned channel);
// Azimuth step in cdeg from this block (pair) to the next, wrap-corrected, as used above.
int azimuthStep_cdeg(const DataPacket& packet, unsigned block);
struct SensorXyz {
  double x_m = 0, y_m = 0, z_m = 0;
};
// x = R cos ω sin α, y = R cos ω cos α, z = R sin ω (sensor frame, y forward at azimuth 0, z up).
SensorXyz sensorXyz(double distance_m, unsigned laser_id, double azimuth_cdeg);
// Strongest/last mode tag every block alike; in dual mode even blocks hold the last return and odd
// blocks the strongest.
ReturnTag returnTag(ReturnMode mode, unsigned block);

// ---- Points ----
struct Point {
  double time_us = 0;  // firing time, µs past the top of the hour (double: 0.001 µs at 3.6e9)
  float x_m = 0, y_m = 0, z_m = 0;  // sensor frame
  float distance_m = 0;             // 0 = no return
  float azimuth_deg = 0;            // interpolated, [0, 360)
  std::uint8_t laser_id = 0;
  std::uint8_t reflectivity = 0;
  ReturnTag tag = ReturnTag::kStrongest;
};
static_assert(sizeof(Point) == 32, "scan memory budgets assume 32-byte points");
using PacketPoints = std::span<Point, kPointsPerPacket>;  // capacity is part of the type

struct DecodeOptions {
  bool keep_no_return = false;         // keep distance-0 channels (the CSV tool and tests do)
  bool merge_dual_duplicates = true;   // dual mode: one point tagged kStrongestAndLast when the
                                       // two returns are identical (distance and reflectivity)
};

struct DataPacketCounters {
  std::uint64_t accepted = 0;
  std::array<std::uint64_t, kPacketErrorCount> rejected{};  // by PacketError
  std::uint64_t points_out = 0;
  std::uint64_t no_return_dropped = 0;
  std::uint64_t dual_duplicates_merged = 0;
  std::uint64_t rejectedTotal() const;
};

struct DecodeResult {
  PacketError error = PacketError::kNone;
  std::size_t point_count = 0;  // points written to the front of the output buffer
  ReturnMode return_mode = ReturnMode::kStrongest;
  std::uint32_t timestamp_us = 0;
};

// Stateless apart from its counters; one instance per sensor stream.
class PacketDecoder {
 public:
  explicit PacketDecoder(DecodeOptions options = {}) : options_(options) {}
  // Points are written in packet order (block, then channel); on error nothing is written.
  DecodeResult decode(std::span<const std::uint8_t> bytes, PacketPoints out);
  const DataPacketCounters& counters() const { return counters_; }
  const DecodeOptions& options() const { return options_; }
  void resetCounters() { counters_ = {}; }

 private:
  DecodeOptions options_;
  DataPacketCounters counters_;
  DataPacket packet_;  // scratch, kept here rather than on a flight thread's stack
};

}  // namespace gatsbi::vlp16
