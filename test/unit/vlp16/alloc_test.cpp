// Steady state allocates nothing: decoding data and position packets, reading a pcap in memory
// and assembling scans (whose storage is claimed at construction).
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "drivers/vlp16/capture.hpp"
#include "drivers/vlp16/decoder.hpp"
#include "drivers/vlp16/position.hpp"
#include "drivers/vlp16/scan.hpp"
#include "test/unit/vlp16/test_data.hpp"

namespace gatsbi::vlp16 {
namespace {

class CountingSink : public ScanSink {
 public:
  void onScan(const Scan& scan) override { points += scan.points.size(); }
  std::size_t points = 0;
};

class StillPose : public PoseSource {
 public:
  bool sensorPoseAt(double, RigidTransform& pose) const override {
    pose = RigidTransform{};
    return true;
  }
};

TEST(Vlp16Alloc, DecodingReadingAndAssemblingDoNotAllocate) {
  const auto pcap = test::readFile(test::lidarPath("nebula_vlp16_1673400471837873222.pcap"));
  const auto raw = test::readFile(test::lidarPath("einride_vlp16-go_recording.bin"));
  std::vector<std::uint8_t> position(kPositionPacketBytes, 0);
  const char nmea[] = "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A\r\n";
  std::copy(nmea, nmea + sizeof nmea - 1, position.begin() + kNmeaOffset);

  PacketDecoder decoder;
  PositionDecoder positions;
  PositionPacket fix;
  CountingSink sink;
  StillPose pose;
  ScanAssembler assembler({}, sink, &pose);
  CaptureReader reader;
  CapturePayload payload;
  std::array<Point, kPointsPerPacket> points;

  const std::uint64_t before = exec::allocationCount();
  std::size_t packets = 0;
  for (const auto* file : {&pcap, &raw}) {
    ASSERT_EQ(reader.open(*file), CaptureError::kNone);
    while (reader.next(payload) == CaptureError::kNone) {
      const DecodeResult r = decoder.decode(payload.bytes, points);
      ASSERT_EQ(r.error, PacketError::kNone);
      assembler.addPoints(std::span<const Point>(points.data(), r.point_count));
      ASSERT_EQ(positions.decode(position, fix), PositionError::kNone);
      ++packets;
    }
  }
  assembler.flush();
  const std::uint64_t after = exec::allocationCount();
  EXPECT_EQ(after, before) << "allocations in the per-packet path";
  EXPECT_EQ(packets, 1603u);
  EXPECT_EQ(sink.points, decoder.counters().points_out);
  EXPECT_GT(sink.points, 0u);
}

}  // namespace
}  // namespace gatsbi::vlp16
