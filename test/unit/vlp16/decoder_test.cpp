// Data packet decoder: rejection reasons and their counters, geometry rules on built packets.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "drivers/vlp16/decoder.hpp"
#include "test/unit/vlp16/test_data.hpp"

namespace gatsbi::vlp16 {
namespace {

std::vector<std::uint8_t> realPacket() {
  auto bytes = test::readFile(test::lidarPath("einride_vlp16-go_packet.bin"));
  EXPECT_EQ(bytes.size(), kDataPacketBytes);
  return bytes;
}

void put16(std::vector<std::uint8_t>& b, std::size_t at, unsigned v) {
  b[at] = static_cast<std::uint8_t>(v & 0xFF);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
}

// A synthetic packet: block azimuths start at az0 and step by `step`, every channel at distance_raw.
std::vector<std::uint8_t> builtPacket(ReturnMode mode, unsigned az0, unsigned step, unsigned distance_raw,
                                      std::uint32_t timestamp_us = 1000) {
  std::vector<std::uint8_t> b(kDataPacketBytes, 0);
  for (unsigned block = 0; block < kBlocksPerPacket; ++block) {
    const std::size_t at = block * kBlockBytes;
    b[at] = 0xFF;
    b[at + 1] = 0xEE;
    const unsigned index = (mode == ReturnMode::kDual) ? block / 2 : block;
    put16(b, at + 2, (az0 + index * step) % 36000);
    for (unsigned c = 0; c < kChannelsPerBlock; ++c) {
      put16(b, at + 4 + 3 * c, distance_raw);
      b[at + 6 + 3 * c] = static_cast<std::uint8_t>(c);
    }
  }
  for (int i = 0; i < 4; ++i) b[1200 + i] = static_cast<std::uint8_t>(timestamp_us >> (8 * i));
  b[1204] = static_cast<std::uint8_t>(mode);
  b[1205] = kProductIdVlp16;
  return b;
}

struct RejectCase {
  const char* name;
  PacketError expected;
  void (*damage)(std::vector<std::uint8_t>&);
};

TEST(Vlp16Decoder, RejectsMalformedPacketsByReasonAndCountsThem) {
  const RejectCase cases[] = {
      {"bad flag in block 0", PacketError::kBadBlockFlag, [](std::vector<std::uint8_t>& b) { b[0] = 0xFE; }},
      {"bad flag in block 11", PacketError::kBadBlockFlag, [](std::vector<std::uint8_t>& b) { b[1101] = 0xDD; }},
      {"wrong product (VLP-32C)", PacketError::kWrongProduct, [](std::vector<std::uint8_t>& b) { b[1205] = 0x28; }},
      {"wrong product (HDL-32E)", PacketError::kWrongProduct, [](std::vector<std::uint8_t>& b) { b[1205] = 0x21; }},
      {"unknown return mode", PacketError::kUnknownReturnMode, [](std::vector<std::uint8_t>& b) { b[1204] = 0x36; }},
      {"azimuth 36000", PacketError::kAzimuthOutOfRange, [](std::vector<std::uint8_t>& b) { put16(b, 502, 36000); }},
      {"timestamp past the hour", PacketError::kTimestampOutOfRange,
       [](std::vector<std::uint8_t>& b) { b[1200] = b[1201] = b[1202] = b[1203] = 0xFF; }},
      {"one byte short", PacketError::kWrongSize, [](std::vector<std::uint8_t>& b) { b.pop_back(); }},
      {"one byte long", PacketError::kWrongSize, [](std::vector<std::uint8_t>& b) { b.push_back(0); }},
      {"position-packet size", PacketError::kWrongSize, [](std::vector<std::uint8_t>& b) { b.resize(512); }},
      {"empty", PacketError::kWrongSize, [](std::vector<std::uint8_t>& b) { b.clear(); }},
      {"dual pair azimuths differ", PacketError::kDualAzimuthMismatch, [](std::vector<std::uint8_t>& b) {
         b[1204] = 0x39;
         put16(b, 102, 1);
         put16(b, 2, 2);
       }},
  };
  PacketDecoder decoder;
  std::array<Point, kPointsPerPacket> points;
  std::array<std::uint64_t, kPacketErrorCount> expected_counts{};
  for (const RejectCase& c : cases) {
    std::vector<std::uint8_t> bytes = realPacket();
    c.damage(bytes);
    points.fill(Point{});
    points[0].reflectivity = 77;  // sentinel: nothing may be written on rejection
    const DecodeResult r = decoder.decode(bytes, points);
    EXPECT_EQ(r.error, c.expected) << c.name << ": got " << toString(r.error);
    EXPECT_EQ(r.point_count, 0u) << c.name;
    EXPECT_EQ(points[0].reflectivity, 77) << c.name;
    ++expected_counts[static_cast<std::size_t>(c.expected)];
  }
  EXPECT_EQ(decoder.counters().rejected, expected_counts);
  EXPECT_EQ(decoder.counters().rejectedTotal(), std::size(cases));
  EXPECT_EQ(decoder.counters().accepted, 0u);

  // The undamaged packet still decodes after all that.
  const auto good = realPacket();
  EXPECT_EQ(decoder.decode(good, points).error, PacketError::kNone);
  EXPECT_EQ(decoder.counters().accepted, 1u);
}

TEST(Vlp16Decoder, ErrorNamesAreDistinct) {
  for (std::size_t i = 0; i < kPacketErrorCount; ++i) {
    for (std::size_t j = i + 1; j < kPacketErrorCount; ++j) {
      EXPECT_STRNE(toString(static_cast<PacketError>(i)), toString(static_cast<PacketError>(j)));
    }
  }
}

TEST(Vlp16Decoder, LastReturnModeTagsEveryPointLast) {
  const auto bytes = builtPacket(ReturnMode::kLast, 100, 40, 1000);
  PacketDecoder decoder;
  std::array<Point, kPointsPerPacket> points;
  const DecodeResult r = decoder.decode(bytes, points);
  ASSERT_EQ(r.error, PacketError::kNone);
  ASSERT_EQ(r.point_count, kPointsPerPacket);
  for (const Point& p : points) EXPECT_EQ(p.tag, ReturnTag::kLast);
}

TEST(Vlp16Decoder, AzimuthInterpolationWrapsAtFullTurn) {
  // Blocks at 35900, 35940, 35980, 20, ...: the step across the wrap is still 40 cdeg.
  const auto bytes = builtPacket(ReturnMode::kStrongest, 35900, 40, 500);
  DataPacket packet;
  ASSERT_EQ(parseDataPacket(bytes, packet), PacketError::kNone);
  EXPECT_EQ(azimuthStep_cdeg(packet, 2), 40);
  EXPECT_EQ(azimuthStep_cdeg(packet, 11), 40);  // last block reuses the previous step
  // Block 2 (35980), channel 31: 35980 + 40 × 89.856/110.592 = 36012.5 → 12.5.
  EXPECT_NEAR(interpolatedAzimuth_cdeg(packet, 2, 31), 12.5, 1e-9);
  EXPECT_NEAR(interpolatedAzimuth_cdeg(packet, 2, 15), 35980 + 40 * 34.56 / 110.592, 1e-9);
  EXPECT_NEAR(interpolatedAzimuth_cdeg(packet, 2, 16), 0.0, 1e-9);  // 35980 + 20 = a full turn
  EXPECT_NEAR(interpolatedAzimuth_cdeg(packet, 3, 0), 20, 1e-9);
  PacketDecoder decoder;
  std::array<Point, kPointsPerPacket> points;
  ASSERT_EQ(decoder.decode(bytes, points).point_count, kPointsPerPacket);
  for (const Point& p : points) {
    EXPECT_GE(p.azimuth_deg, 0.0f);
    EXPECT_LT(p.azimuth_deg, 360.0f);
  }
}

TEST(Vlp16Decoder, FiringOffsetsFollowTheManual) {
  EXPECT_DOUBLE_EQ(firingOffset_us(ReturnMode::kStrongest, 0, 0), 0.0);
  EXPECT_NEAR(firingOffset_us(ReturnMode::kStrongest, 0, 15), 15 * 2.304, 1e-9);
  EXPECT_NEAR(firingOffset_us(ReturnMode::kStrongest, 0, 16), 55.296, 1e-9);
  EXPECT_NEAR(firingOffset_us(ReturnMode::kStrongest, 11, 31), 23 * 55.296 + 15 * 2.304, 1e-9);
  // Dual: blocks 2k and 2k+1 fire together.
  EXPECT_NEAR(firingOffset_us(ReturnMode::kDual, 1, 0), 0.0, 1e-9);
  EXPECT_NEAR(firingOffset_us(ReturnMode::kDual, 2, 0), 2 * 55.296, 1e-9);
  EXPECT_NEAR(firingOffset_us(ReturnMode::kDual, 11, 31), 11 * 55.296 + 15 * 2.304, 1e-9);
}

TEST(Vlp16Decoder, SensorFrameAxes) {
  // Azimuth 0 looks along +y, 90° along +x; laser 15 points 15° up.
  SensorXyz a = sensorXyz(10.0, 1, 0.0);  // laser 1: +1°
  EXPECT_NEAR(a.x_m, 0.0, 1e-9);
  EXPECT_NEAR(a.y_m, 10.0 * std::cos(1.0 * std::numbers::pi / 180), 1e-9);
  EXPECT_NEAR(a.z_m, 10.0 * std::sin(1.0 * std::numbers::pi / 180), 1e-9);
  SensorXyz b = sensorXyz(10.0, 15, 9000.0);
  EXPECT_NEAR(b.x_m, 10.0 * std::cos(15.0 * std::numbers::pi / 180), 1e-9);
  EXPECT_NEAR(b.y_m, 0.0, 1e-9);
  EXPECT_NEAR(b.z_m, 10.0 * std::sin(15.0 * std::numbers::pi / 180), 1e-9);
}

TEST(Vlp16Decoder, DualReturnKeepsDistinctReturnsAndMergesIdenticalOnes) {
  auto bytes = builtPacket(ReturnMode::kDual, 1000, 40, 1500);
  // Pair 0, channel 3: the strongest return (block 1) differs from the last (block 0).
  put16(bytes, 1 * kBlockBytes + 4 + 3 * 3, 900);
  // Pair 1, channel 5: same distance, different reflectivity: two returns, kept apart.
  bytes[3 * kBlockBytes + 6 + 3 * 5] = 200;
  // Pair 2, channel 7: no return at all.
  put16(bytes, 4 * kBlockBytes + 4 + 3 * 7, 0);
  put16(bytes, 5 * kBlockBytes + 4 + 3 * 7, 0);

  PacketDecoder merged;
  std::array<Point, kPointsPerPacket> points;
  DecodeResult r = merged.decode(bytes, points);
  ASSERT_EQ(r.error, PacketError::kNone);
  // 6 pairs × 32 channels; two pairs stay split, one has no return.
  EXPECT_EQ(r.point_count, 6u * 32u - 1u + 2u);
  EXPECT_EQ(merged.counters().dual_duplicates_merged, 6u * 32u - 3u);
  EXPECT_EQ(merged.counters().no_return_dropped, 2u);
  std::size_t last = 0, strongest = 0, both = 0;
  for (std::size_t i = 0; i < r.point_count; ++i) {
    switch (points[i].tag) {
      case ReturnTag::kLast: ++last; break;
      case ReturnTag::kStrongest: ++strongest; break;
      case ReturnTag::kStrongestAndLast: ++both; break;
    }
  }
  EXPECT_EQ(last, 2u);
  EXPECT_EQ(strongest, 2u);
  EXPECT_EQ(both, 6u * 32u - 3u);

  PacketDecoder all({.keep_no_return = true, .merge_dual_duplicates = false});
  r = all.decode(bytes, points);
  EXPECT_EQ(r.point_count, kPointsPerPacket);
  EXPECT_EQ(points[1 * 32 + 3].tag, ReturnTag::kStrongest);
  EXPECT_FLOAT_EQ(points[1 * 32 + 3].distance_m, 1.8f);
  EXPECT_EQ(points[0 * 32 + 3].tag, ReturnTag::kLast);
  EXPECT_FLOAT_EQ(points[0 * 32 + 3].distance_m, 3.0f);
  EXPECT_EQ(points[1 * 32 + 3].time_us, points[0 * 32 + 3].time_us);
}

}  // namespace
}  // namespace gatsbi::vlp16
