// Every point of every packet of the shared captures against the reference decodes in
// shared/data/lidar/expected/, and the dual-return capture against the same rules.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "drivers/vlp16/capture.hpp"
#include "drivers/vlp16/decoder.hpp"
#include "test/unit/vlp16/test_data.hpp"

namespace gatsbi::vlp16 {
namespace {
using test::lidarPath;
using test::ReferenceRow;

constexpr double kAzimuthTolerance_deg = 0.01;
constexpr double kTimeTolerance_us = 0.001;
constexpr double kXyzTolerance_m = 0.001;

// Payloads of the 1206-byte datagrams of a capture, in order.
std::vector<std::span<const std::uint8_t>> dataPayloads(const std::vector<std::uint8_t>& file) {
  std::vector<std::span<const std::uint8_t>> out;
  CaptureReader reader;
  CapturePayload payload;
  CaptureError status = reader.open(file);
  while (status == CaptureError::kNone) {
    status = reader.next(payload);
    if (status == CaptureError::kNone && payload.bytes.size() == kDataPacketBytes) out.push_back(payload.bytes);
  }
  EXPECT_EQ(status, CaptureError::kEndOfCapture);
  return out;
}

double azimuthDifference_deg(double a_deg, double b_deg) {
  double d = std::fabs(a_deg - b_deg);
  return std::min(d, 360.0 - d);
}

// Decodes every packet with nothing dropped and compares point by point; returns points compared.
std::size_t compareWithReference(const std::string& capture, const std::string& reference, std::size_t max_packets = ~std::size_t{0}) {
  const std::vector<std::uint8_t> file = test::readFile(lidarPath(capture));
  EXPECT_FALSE(file.empty()) << capture;
  std::vector<ReferenceRow> rows;
  EXPECT_TRUE(test::parseReference(test::readText(lidarPath(reference)), rows)) << reference;
  EXPECT_FALSE(rows.empty());

  const auto payloads = dataPayloads(file);
  const std::size_t packets = std::min(payloads.size(), max_packets);
  EXPECT_EQ(rows.size(), packets * kPointsPerPacket) << "reference rows vs packets in " << capture;

  PacketDecoder decoder({.keep_no_return = true, .merge_dual_duplicates = false});
  std::array<Point, kPointsPerPacket> points;
  DataPacket raw;
  std::size_t compared = 0;
  for (std::size_t k = 0; k < packets; ++k) {
    const DecodeResult result = decoder.decode(payloads[k], points);
    EXPECT_EQ(result.error, PacketError::kNone) << "packet " << k;
    EXPECT_EQ(result.point_count, kPointsPerPacket);
    EXPECT_EQ(parseDataPacket(payloads[k], raw), PacketError::kNone);
    for (std::size_t i = 0; i < result.point_count; ++i) {
      const std::size_t row_index = k * kPointsPerPacket + i;
      if (row_index >= rows.size()) return compared;
      const ReferenceRow& r = rows[row_index];
      const unsigned block = static_cast<unsigned>(i / kChannelsPerBlock);
      const unsigned chan = static_cast<unsigned>(i % kChannelsPerBlock);
      const Point& p = points[i];
      SCOPED_TRACE(capture + " pkt " + std::to_string(k) + " block " + std::to_string(block) + " chan " + std::to_string(chan));
      EXPECT_EQ(r.pkt, k);
      EXPECT_EQ(r.block, block);
      EXPECT_EQ(r.chan, chan);
      EXPECT_EQ(p.laser_id, r.laser_id);
      EXPECT_EQ(kVerticalAngle_deg[p.laser_id], r.vert_deg);
      EXPECT_EQ(raw.blocks[block].distance_2mm[chan], r.raw_dist);
      EXPECT_EQ(p.distance_m, static_cast<float>(r.raw_dist * kDistanceUnit_m));
      EXPECT_EQ(std::lround(p.distance_m / kDistanceUnit_m), static_cast<long>(r.raw_dist));
      EXPECT_EQ(p.reflectivity, r.reflectivity);
      EXPECT_EQ(raw.blocks[block].azimuth_cdeg, r.az_block_cdeg);
      EXPECT_LE(azimuthDifference_deg(p.azimuth_deg, r.az_interp_cdeg / 100.0), kAzimuthTolerance_deg);
      EXPECT_NEAR(firingOffset_us(raw.return_mode, block, chan), r.t_offset_us, kTimeTolerance_us);
      EXPECT_NEAR(p.time_us, r.t_toh_us, kTimeTolerance_us);
      EXPECT_NEAR(p.x_m, r.x, kXyzTolerance_m);
      EXPECT_NEAR(p.y_m, r.y, kXyzTolerance_m);
      EXPECT_NEAR(p.z_m, r.z, kXyzTolerance_m);
      ++compared;
      if (::testing::Test::HasFailure()) return compared;  // one broken rule, not 30 000 lines
    }
  }
  return compared;
}

TEST(Vlp16Reference, EinrideSinglePacketMatchesEveryPoint) {
  const std::size_t n = compareWithReference("einride_vlp16-go_packet.bin", "expected/einride_vlp16-go_packet.ref_all_returns.csv");
  EXPECT_EQ(n, 384u);
  RecordProperty("points_compared", static_cast<int>(n));
}

TEST(Vlp16Reference, EinrideRecordingFirstPacketMatchesReference) {
  // The recording's first payload is the single-packet file; the same reference applies.
  const std::size_t n = compareWithReference("einride_vlp16-go_recording.bin",
                                             "expected/einride_vlp16-go_packet.ref_all_returns.csv", 1);
  EXPECT_EQ(n, 384u);
}

TEST(Vlp16Reference, RustLidarUtilsPcapMatchesEveryPoint) {
  const std::size_t n = compareWithReference("rust-lidar-utils_velodyne_example_2019.pcap",
                                             "expected/rust-lidar-utils_velodyne_example_2019.ref_all_returns.csv.gz");
  EXPECT_EQ(n, 84u * 384u);
  RecordProperty("points_compared", static_cast<int>(n));
}

TEST(Vlp16Reference, EinrideRecordingDecodesWithoutRejections) {
  const std::vector<std::uint8_t> file = test::readFile(lidarPath("einride_vlp16-go_recording.bin"));
  const auto payloads = dataPayloads(file);
  ASSERT_EQ(payloads.size(), 1000u);
  PacketDecoder decoder;
  std::array<Point, kPointsPerPacket> points;
  for (const auto& payload : payloads) {
    const DecodeResult r = decoder.decode(payload, points);
    ASSERT_EQ(r.error, PacketError::kNone);
    ASSERT_EQ(r.return_mode, ReturnMode::kStrongest);
    for (std::size_t i = 0; i < r.point_count; ++i) {
      ASSERT_GT(points[i].distance_m, 0.0f);  // no-return channels are dropped by default
      ASSERT_EQ(points[i].tag, ReturnTag::kStrongest);
    }
  }
  EXPECT_EQ(decoder.counters().accepted, 1000u);
  EXPECT_EQ(decoder.counters().rejectedTotal(), 0u);
  EXPECT_EQ(decoder.counters().points_out + decoder.counters().no_return_dropped, 1000u * 384u);
}

// ---- Dual return: the nebula capture has no reference CSV; check it against the rules ----

constexpr const char* kDualBin = "nebula_vlp16_1673400471837873222.bin";
constexpr const char* kDualPcap = "nebula_vlp16_1673400471837873222.pcap";

TEST(Vlp16DualReturn, PcapAndRawDumpCarryTheSamePayloads) {
  const auto bin = test::readFile(lidarPath(kDualBin));
  const auto pcap = test::readFile(lidarPath(kDualPcap));
  const auto a = dataPayloads(bin);
  const auto b = dataPayloads(pcap);
  ASSERT_EQ(a.size(), 603u);
  ASSERT_EQ(b.size(), 603u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_TRUE(std::equal(a[i].begin(), a[i].end(), b[i].begin(), b[i].end())) << "payload " << i;
  }
}

// Re-derives every field from the raw bytes with the README's rules, independently of the decoder.
TEST(Vlp16DualReturn, EveryPointFollowsTheDualReturnRules) {
  const auto file = test::readFile(lidarPath(kDualBin));
  const auto payloads = dataPayloads(file);
  ASSERT_EQ(payloads.size(), 603u);
  PacketDecoder decoder({.keep_no_return = true, .merge_dual_duplicates = false});
  std::array<Point, kPointsPerPacket> points;
  std::size_t checked = 0;
  for (std::size_t k = 0; k < payloads.size(); ++k) {
    const std::uint8_t* b = payloads[k].data();
    ASSERT_EQ(b[1204], 0x39);
    ASSERT_EQ(b[1205], 0x22);
    const DecodeResult r = decoder.decode(payloads[k], points);
    ASSERT_EQ(r.error, PacketError::kNone) << "packet " << k;
    ASSERT_EQ(r.return_mode, ReturnMode::kDual);
    ASSERT_EQ(r.point_count, kPointsPerPacket);
    const double timestamp_us = b[1200] | (b[1201] << 8) | (b[1202] << 16) | (static_cast<std::uint32_t>(b[1203]) << 24);
    auto azimuth = [&](int block) { return b[block * 100 + 2] | (b[block * 100 + 3] << 8); };
    for (int block = 0; block < 12; ++block) {
      const int pair = block / 2;
      const int first = pair < 5 ? 2 * pair : 8;  // the last pair reuses the previous step
      int step = azimuth(first + 2) - azimuth(first);
      if (step < 0) step += 36000;
      for (int chan = 0; chan < 32; ++chan) {
        const Point& p = points[block * 32 + chan];
        const unsigned distance_raw = b[block * 100 + 4 + 3 * chan] | (b[block * 100 + 5 + 3 * chan] << 8);
        const double within_us = 55.296 * (chan / 16) + 2.304 * (chan % 16);
        const double time_us = timestamp_us + 110.592 * pair + within_us;
        double az_cdeg = azimuth(2 * pair) + step * within_us / 110.592;
        if (az_cdeg >= 36000) az_cdeg -= 36000;
        const double distance_m = distance_raw * 0.002;
        const double omega = kVerticalAngle_deg[chan % 16] * std::numbers::pi / 180.0;
        const double alpha = az_cdeg * std::numbers::pi / 18000.0;
        ASSERT_EQ(p.laser_id, chan % 16);
        ASSERT_EQ(p.reflectivity, b[block * 100 + 6 + 3 * chan]);
        ASSERT_EQ(p.distance_m, static_cast<float>(distance_m));
        ASSERT_NEAR(p.time_us, time_us, kTimeTolerance_us);
        ASSERT_LE(azimuthDifference_deg(p.azimuth_deg, az_cdeg / 100.0), kAzimuthTolerance_deg);
        ASSERT_NEAR(p.x_m, distance_m * std::cos(omega) * std::sin(alpha), kXyzTolerance_m);
        ASSERT_NEAR(p.y_m, distance_m * std::cos(omega) * std::cos(alpha), kXyzTolerance_m);
        ASSERT_NEAR(p.z_m, distance_m * std::sin(omega), kXyzTolerance_m);
        ASSERT_EQ(p.tag, block % 2 == 0 ? ReturnTag::kLast : ReturnTag::kStrongest);
        if (block % 2 == 1) {  // the pair shares azimuth and timing
          const Point& partner = points[(block - 1) * 32 + chan];
          ASSERT_EQ(p.time_us, partner.time_us);
          ASSERT_EQ(p.azimuth_deg, partner.azimuth_deg);
        }
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 603u * 384u);
  RecordProperty("points_checked", static_cast<int>(checked));
}

TEST(Vlp16DualReturn, MapStreamMergesIdenticalReturnsAndDropsNoReturns) {
  const auto file = test::readFile(lidarPath(kDualBin));
  const auto payloads = dataPayloads(file);
  PacketDecoder decoder;  // defaults: the stream handed to the map
  std::array<Point, kPointsPerPacket> points;
  std::uint64_t expected_points = 0, expected_merged = 0, expected_zero = 0, merged_seen = 0;
  for (const auto& payload : payloads) {
    const std::uint8_t* b = payload.data();
    for (int pair = 0; pair < 6; ++pair) {
      for (int chan = 0; chan < 32; ++chan) {
        const std::uint8_t* last = b + (2 * pair) * 100 + 4 + 3 * chan;
        const std::uint8_t* strongest = b + (2 * pair + 1) * 100 + 4 + 3 * chan;
        const unsigned d_last = last[0] | (last[1] << 8);
        const unsigned d_strongest = strongest[0] | (strongest[1] << 8);
        const bool same = d_last == d_strongest && last[2] == strongest[2];
        expected_zero += (d_last == 0) + (d_strongest == 0);
        if (same && d_last != 0) {
          ++expected_merged;
          ++expected_points;
        } else {
          expected_points += (d_last != 0) + (d_strongest != 0);
        }
      }
    }
    const DecodeResult r = decoder.decode(payload, points);
    ASSERT_EQ(r.error, PacketError::kNone);
    for (std::size_t i = 0; i < r.point_count; ++i) {
      ASSERT_GT(points[i].distance_m, 0.0f);
      if (points[i].tag == ReturnTag::kStrongestAndLast) ++merged_seen;
    }
  }
  EXPECT_GT(expected_merged, 0u);
  EXPECT_EQ(decoder.counters().points_out, expected_points);
  EXPECT_EQ(decoder.counters().dual_duplicates_merged, expected_merged);
  EXPECT_EQ(merged_seen, expected_merged);
  EXPECT_EQ(decoder.counters().no_return_dropped, expected_zero);
}

}  // namespace
}  // namespace gatsbi::vlp16
