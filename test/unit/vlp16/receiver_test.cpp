// Vlp16Receiver and LidarRxTask over in-memory datagram links: the same scans as the direct
// decoder → assembler path, bounded work per poll, datagrams sorted by size with a counter per
// reason, the position port, budget stops, and no allocation per datagram.
#include "drivers/vlp16/receiver.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "drivers/sim/memory_transport.hpp"
#include "drivers/vlp16/capture.hpp"
#include "test/unit/vlp16/test_data.hpp"

namespace gatsbi::vlp16 {
namespace {

constexpr std::size_t kLinkSlots = 256;
constexpr std::size_t kLinkSlotBytes = 1248;

struct Recording {
  std::vector<std::uint8_t> file;
  std::vector<std::span<const std::uint8_t>> payloads;
};

Recording dualReturnRecording() {
  Recording r;
  r.file = test::readFile(test::lidarPath("nebula_vlp16_1673400471837873222.pcap"));
  CaptureReader reader;
  if (reader.open(r.file) != CaptureError::kNone) return r;
  CapturePayload p;
  while (reader.next(p) == CaptureError::kNone) r.payloads.push_back(p.bytes);
  return r;
}

class RecordingSink : public ScanSink {
 public:
  void onScan(const Scan& scan) override {
    sizes.push_back(scan.points.size());
    complete.push_back(scan.complete);
    if (!scan.points.empty()) first_times.push_back(scan.points.front().time_us);
  }
  std::vector<std::size_t> sizes;
  std::vector<bool> complete;
  std::vector<double> first_times;
};

class CountingSink : public ScanSink {
 public:
  void onScan(const Scan& scan) override {
    ++scans;
    points += scan.points.size();
  }
  std::size_t scans = 0;
  std::size_t points = 0;
};

class LastFix : public PositionSink {
 public:
  void onPosition(const PositionPacket& p) override {
    ++count;
    last = p;
  }
  int count = 0;
  PositionPacket last;
};

std::vector<std::uint8_t> positionPacket() {
  std::vector<std::uint8_t> position(kPositionPacketBytes, 0);
  const char nmea[] = "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A\r\n";
  std::copy(nmea, nmea + sizeof nmea - 1, position.begin() + kNmeaOffset);
  return position;
}

TEST(Vlp16Receiver, SameScansAsTheDirectPath) {
  const Recording rec = dualReturnRecording();
  ASSERT_EQ(rec.payloads.size(), 603u);

  // Reference: decoder straight into the assembler.
  RecordingSink direct_sink;
  {
    PacketDecoder decoder;
    ScanAssembler assembler({}, direct_sink);
    std::array<Point, kPointsPerPacket> points;
    for (const auto& p : rec.payloads) {
      const DecodeResult d = decoder.decode(p, points);
      ASSERT_EQ(d.error, PacketError::kNone);
      assembler.addPoints(std::span<const Point>(points.data(), d.point_count));
    }
    assembler.flush();
  }

  sim::MemoryDatagramPair link(kLinkSlots, kLinkSlotBytes);
  RecordingSink sink;
  Vlp16Receiver receiver({}, link.b(), nullptr, sink);
  std::size_t sent = 0;
  while (sent < rec.payloads.size()) {
    // About one 10 ms frame of dual-return data per poll.
    for (int i = 0; i < 15 && sent < rec.payloads.size(); ++i) {
      ASSERT_EQ(link.a().send(rec.payloads[sent++]).status, exec::IoStatus::kOk);
    }
    const PollResult r = receiver.poll();
    EXPECT_FALSE(r.more_pending);
  }
  receiver.flush();

  EXPECT_EQ(link.a().counters().lost_peer_full, 0u);
  EXPECT_EQ(receiver.counters().datagrams, 603u);
  EXPECT_EQ(receiver.counters().data_packets, 603u);
  EXPECT_EQ(receiver.counters().droppedTotal(), 0u);
  EXPECT_EQ(sink.sizes, direct_sink.sizes);
  EXPECT_EQ(sink.complete, direct_sink.complete);
  EXPECT_EQ(sink.first_times, direct_sink.first_times);
  EXPECT_GE(sink.sizes.size(), 3u) << "603 packets are several revolutions";
  EXPECT_EQ(receiver.counters().scans, sink.sizes.size());
  EXPECT_EQ(receiver.counters().points, receiver.decoder().counters().points_out);
}

TEST(Vlp16Receiver, NewestFiringStaysOnTheScansScaleAcrossTheTopOfTheHour) {
  // The recording restamped to cross the top of the hour 40 ms in. The packets' own stamps start again at 0 there; the scans' times and the newest
  // firing a poll reports go on past 3.6e9 together (firmware takes the sensor-to-clock offset
  // from both: on two scales it was reset twice a poll, a whole hour apart).
  const Recording rec = dualReturnRecording();
  ASSERT_GE(rec.payloads.size(), 300u);
  std::vector<std::vector<std::uint8_t>> packets;
  auto stamp = [](std::span<const std::uint8_t> p) {
    return static_cast<std::uint32_t>(p[kTimestampOffset]) | static_cast<std::uint32_t>(p[kTimestampOffset + 1]) << 8 |
           static_cast<std::uint32_t>(p[kTimestampOffset + 2]) << 16 | static_cast<std::uint32_t>(p[kTimestampOffset + 3]) << 24;
  };
  const std::uint32_t first = stamp(rec.payloads[0]);
  constexpr std::uint64_t kHour = 3'600'000'000ull;
  for (std::size_t i = 0; i < 300; ++i) {
    std::vector<std::uint8_t> p(rec.payloads[i].begin(), rec.payloads[i].end());
    if (p.size() != kDataPacketBytes) continue;
    const std::uint64_t t = (kHour - 40'000 + (stamp(rec.payloads[i]) - first)) % kHour;
    for (int b = 0; b < 4; ++b) p[kTimestampOffset + b] = static_cast<std::uint8_t>(t >> (8 * b));
    packets.push_back(std::move(p));
  }
  sim::MemoryDatagramPair link(kLinkSlots, kLinkSlotBytes);
  RecordingSink sink;
  Vlp16Receiver receiver(ReceiverConfig{}, link.b(), nullptr, sink);
  std::vector<double> newest;
  for (std::size_t sent = 0; sent < packets.size();) {
    for (int i = 0; i < 15 && sent < packets.size(); ++i) ASSERT_EQ(link.a().send(packets[sent++]).status, exec::IoStatus::kOk);
    const PollResult r = receiver.poll();
    ASSERT_TRUE(r.newest_valid);
    newest.push_back(r.newest_end_us);
  }
  receiver.flush();
  ASSERT_GE(newest.size(), 10u);
  EXPECT_LT(newest.front(), static_cast<double>(kHour));
  EXPECT_GT(newest.back(), static_cast<double>(kHour)) << "past the hour, on the scans' scale";
  for (std::size_t i = 1; i < newest.size(); ++i) {
    EXPECT_GT(newest[i], newest[i - 1]);
    EXPECT_LT(newest[i] - newest[i - 1], 50'000.0) << "no jump of an hour at poll " << i;
  }
  ASSERT_FALSE(sink.first_times.empty());
  EXPECT_GT(sink.first_times.back(), static_cast<double>(kHour));
  EXPECT_LT(std::abs(sink.first_times.back() - newest.back()), 200'000.0) << "one scale: within a revolution or two";
}

TEST(Vlp16Receiver, BoundedWorkPerPoll) {
  const Recording rec = dualReturnRecording();
  ASSERT_GE(rec.payloads.size(), 150u);
  sim::MemoryDatagramPair link(kLinkSlots, kLinkSlotBytes);
  CountingSink sink;
  ReceiverConfig config;
  config.max_data_per_poll = 100;
  Vlp16Receiver receiver(config, link.b(), nullptr, sink);
  for (std::size_t i = 0; i < 150; ++i) link.a().send(rec.payloads[i]);

  // The newest packet a poll read: its last firing (block 11, channel 31) after its timestamp,
  // never before any point of it.
  auto last_firing_us = [&](std::size_t i) {
    PacketDecoder decoder;
    std::array<Point, kPointsPerPacket> points{};
    const DecodeResult d = decoder.decode(rec.payloads[i], PacketPoints(points));
    EXPECT_EQ(d.error, PacketError::kNone);
    for (std::size_t k = 0; k < d.point_count; ++k)
      EXPECT_LE(points[k].time_us, d.timestamp_us + firingOffset_us(d.return_mode, kBlocksPerPacket - 1, kChannelsPerBlock - 1));
    return d.timestamp_us + firingOffset_us(d.return_mode, kBlocksPerPacket - 1, kChannelsPerBlock - 1);
  };
  PollResult r = receiver.poll();
  EXPECT_EQ(r.data_datagrams, 100u);
  EXPECT_TRUE(r.more_pending);
  EXPECT_TRUE(r.newest_valid);
  EXPECT_DOUBLE_EQ(r.newest_end_us, last_firing_us(99));
  EXPECT_EQ(receiver.counters().bound_reached, 1u);
  EXPECT_EQ(link.b().queued(), 50u);
  r = receiver.poll();
  EXPECT_EQ(r.data_datagrams, 50u);
  EXPECT_FALSE(r.more_pending);
  EXPECT_TRUE(r.newest_valid);
  EXPECT_DOUBLE_EQ(r.newest_end_us, last_firing_us(149));
  r = receiver.poll();
  EXPECT_EQ(r.data_datagrams, 0u);
  EXPECT_FALSE(r.newest_valid);
  EXPECT_EQ(receiver.counters().polls, 3u);
  EXPECT_EQ(receiver.counters().bound_reached, 1u);
}

TEST(Vlp16Receiver, SortsBySizeAndCountsEachReason) {
  const Recording rec = dualReturnRecording();
  ASSERT_FALSE(rec.payloads.empty());
  sim::MemoryDatagramPair data_link(kLinkSlots, kLinkSlotBytes);
  sim::MemoryDatagramPair position_link(16, kLinkSlotBytes);
  CountingSink sink;
  LastFix fixes;
  Vlp16Receiver receiver({}, data_link.b(), &position_link.b(), sink, nullptr, &fixes);

  std::vector<std::uint8_t> junk(100, 0xAB);
  std::vector<std::uint8_t> bad_flag(rec.payloads[0].begin(), rec.payloads[0].end());
  bad_flag[0] = 0x00;  // block 0 no longer starts FF EE
  std::vector<std::uint8_t> bad_position = positionPacket();
  bad_position[kPpsStatusOffset] = 7;
  const std::vector<std::uint8_t> good_position = positionPacket();

  data_link.a().send(junk);
  data_link.a().send(bad_flag);
  data_link.a().send(rec.payloads[0]);
  data_link.a().send(good_position);  // on the data port: still decoded, sorted by size
  position_link.a().send(bad_position);
  position_link.a().send(good_position);
  position_link.a().send(rec.payloads[1]);  // a data packet on the position port: decoded too

  const PollResult r = receiver.poll();
  EXPECT_EQ(r.data_datagrams, 4u);
  EXPECT_EQ(r.position_datagrams, 3u);
  const ReceiverCounters& c = receiver.counters();
  EXPECT_EQ(c.datagrams, 7u);
  EXPECT_EQ(c.data_packets, 2u);
  EXPECT_EQ(c.position_packets, 2u);
  EXPECT_EQ(c.dropped[static_cast<std::size_t>(RxDrop::kWrongSize)], 1u);
  EXPECT_EQ(c.dropped[static_cast<std::size_t>(RxDrop::kBadDataPacket)], 1u);
  EXPECT_EQ(c.dropped[static_cast<std::size_t>(RxDrop::kBadPositionPacket)], 1u);
  EXPECT_EQ(c.droppedTotal(), 3u);
  EXPECT_EQ(receiver.decoder().counters().rejected[static_cast<std::size_t>(PacketError::kBadBlockFlag)], 1u);
  EXPECT_EQ(receiver.positionDecoder().counters().rejected[static_cast<std::size_t>(PositionError::kBadPpsStatus)], 1u);
  EXPECT_EQ(fixes.count, 2);
  EXPECT_TRUE(fixes.last.has_rmc);
  EXPECT_TRUE(receiver.lastPosition().rmc.valid);
  EXPECT_NEAR(receiver.lastPosition().rmc.latitude_deg, 48.1173, 1e-4);
}

TEST(Vlp16Receiver, ClosedEndpointIsCountedNotFatal) {
  sim::MemoryDatagramPair link(4, kLinkSlotBytes);
  CountingSink sink;
  Vlp16Receiver receiver({}, link.b(), nullptr, sink);
  link.close();
  EXPECT_EQ(receiver.poll().data_datagrams, 0u);
  EXPECT_EQ(receiver.counters().io_closed, 1u);
  link.reopen();
  EXPECT_EQ(receiver.poll().data_datagrams, 0u);
  EXPECT_EQ(receiver.counters().io_closed, 1u);
}

TEST(LidarRxTask, StopsWhenTheBudgetIsSpent) {
  const Recording rec = dualReturnRecording();
  sim::MemoryDatagramPair link(kLinkSlots, kLinkSlotBytes);
  CountingSink sink;
  Vlp16Receiver receiver({}, link.b(), nullptr, sink);
  LidarRxTask task(receiver);
  for (std::size_t i = 0; i < 60; ++i) link.a().send(rec.payloads[i]);

  exec::Budget budget = exec::Budget::work(10);  // checked every kBudgetCheckInterval datagrams
  task.run(budget);
  EXPECT_EQ(task.lastPoll().data_datagrams, 2 * kBudgetCheckInterval);
  EXPECT_TRUE(task.lastPoll().more_pending);
  EXPECT_EQ(receiver.counters().budget_stops, 1u);
  EXPECT_EQ(budget.workUsed(), 2 * kBudgetCheckInterval);

  exec::Budget unlimited = exec::Budget::unlimited();
  task.run(unlimited);
  EXPECT_EQ(task.lastPoll().data_datagrams, 60 - 2 * kBudgetCheckInterval);
  EXPECT_FALSE(task.lastPoll().more_pending);
  EXPECT_EQ(receiver.counters().data_packets, 60u);
}

TEST(Vlp16Receiver, PollDoesNotAllocate) {
  const Recording rec = dualReturnRecording();
  sim::MemoryDatagramPair link(kLinkSlots, kLinkSlotBytes);
  sim::MemoryDatagramPair position_link(4, 600);
  const std::vector<std::uint8_t> position = positionPacket();
  CountingSink sink;
  Vlp16Receiver receiver({}, link.b(), &position_link.b(), sink);
  LidarRxTask task(receiver);
  const std::uint64_t before = exec::allocationCount();
  for (int round = 0; round < 3; ++round) {
    for (std::size_t i = 0; i < rec.payloads.size(); ++i) {
      link.a().send(rec.payloads[i]);
      if (i % 15 == 14) {
        position_link.a().send(position);
        exec::Budget budget = exec::Budget::unlimited();
        task.run(budget);
      }
    }
  }
  exec::Budget budget = exec::Budget::unlimited();
  task.run(budget);
  receiver.flush();
  const std::uint64_t after = exec::allocationCount();
  EXPECT_EQ(after, before) << "allocations in the receive path";
  EXPECT_EQ(receiver.counters().data_packets, 3 * rec.payloads.size());
  EXPECT_GT(receiver.counters().position_packets, 0u);
  EXPECT_EQ(sink.points, receiver.counters().points);
}

}  // namespace
}  // namespace gatsbi::vlp16
