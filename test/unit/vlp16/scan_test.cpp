// Scan assembly (revolution cuts, unwrapped time, capacity) and deskew.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "drivers/vlp16/capture.hpp"
#include "drivers/vlp16/decoder.hpp"
#include "drivers/vlp16/scan.hpp"
#include "test/unit/vlp16/test_data.hpp"

namespace gatsbi::vlp16 {
namespace {

struct RecordedScan {
  std::vector<Point> points;
  Scan info;
};

class RecordingSink : public ScanSink {
 public:
  void onScan(const Scan& scan) override {
    RecordedScan r;
    r.points.assign(scan.points.begin(), scan.points.end());
    r.info = scan;
    r.info.points = {};
    scans.push_back(std::move(r));
  }
  std::vector<RecordedScan> scans;
};

// Feeds every data packet of a capture through a decoder into the assembler.
std::size_t feedCapture(const char* name, PacketDecoder& decoder, ScanAssembler& assembler) {
  const auto file = test::readFile(test::lidarPath(name));
  CaptureReader reader;
  CapturePayload payload;
  EXPECT_EQ(reader.open(file), CaptureError::kNone);
  std::array<Point, kPointsPerPacket> points;
  std::size_t fed = 0;
  while (reader.next(payload) == CaptureError::kNone) {
    const DecodeResult r = decoder.decode(payload.bytes, points);
    EXPECT_EQ(r.error, PacketError::kNone);
    assembler.addPoints(std::span<const Point>(points.data(), r.point_count));
    fed += r.point_count;
  }
  assembler.flush();
  return fed;
}

// Block azimuth wraps seen in a capture, counted from the raw bytes.
std::size_t countBlockWraps(const char* name) {
  const auto file = test::readFile(test::lidarPath(name));
  CaptureReader reader;
  CapturePayload payload;
  reader.open(file);
  std::size_t wraps = 0;
  int previous = -1;
  while (reader.next(payload) == CaptureError::kNone) {
    for (std::size_t b = 0; b < kBlocksPerPacket; ++b) {
      const int az = payload.bytes[b * kBlockBytes + 2] | (payload.bytes[b * kBlockBytes + 3] << 8);
      if (previous >= 0 && az < previous - 18000) ++wraps;
      previous = az;
    }
  }
  return wraps;
}

void checkRealScans(const char* capture, bool dual) {
  RecordingSink sink;
  ScanAssembler assembler({}, sink);
  PacketDecoder decoder;
  const std::size_t fed = feedCapture(capture, decoder, assembler);
  const std::size_t wraps = countBlockWraps(capture);
  ASSERT_GE(wraps, 2u) << capture;
  // The first scan starts mid-turn and the flushed one ends mid-turn.
  ASSERT_EQ(sink.scans.size(), wraps + 1);
  std::size_t total = 0;
  for (std::size_t s = 0; s < sink.scans.size(); ++s) {
    const RecordedScan& scan = sink.scans[s];
    total += scan.points.size();
    EXPECT_EQ(scan.info.sequence, s);
    EXPECT_EQ(scan.info.complete, s != 0 && s + 1 != sink.scans.size());
    EXPECT_EQ(scan.info.dropped_points, 0u);
    EXPECT_FALSE(scan.info.deskewed);
    if (!scan.info.complete) continue;
    // A whole turn: starts just after 0°, ends just before 360°, times advance.
    EXPECT_LT(scan.points.front().azimuth_deg, 1.0f);
    EXPECT_GT(scan.points.back().azimuth_deg, 359.0f);
    const double span_us = scan.info.end_time_us - scan.info.start_time_us;
    EXPECT_GT(span_us, 40'000.0);   // ≤ 20 Hz
    EXPECT_LT(span_us, 210'000.0);  // ≥ 5 Hz
    for (std::size_t i = 1; i < scan.points.size(); ++i) {
      const Point& a = scan.points[i - 1];
      const Point& b = scan.points[i];
      if (dual) {
        // Block pairs: the strongest-return block repeats the pair's times and azimuths.
        // Across the cut, the pair's strongest block can follow its last block (359.9° after 0.1°).
        ASSERT_GT(b.time_us, a.time_us - 111.0);
        double step_deg = b.azimuth_deg - a.azimuth_deg;
        if (step_deg > 180.0) step_deg -= 360.0;
        ASSERT_GT(step_deg, -1.0) << "point " << i << " of scan " << s;
      } else {
        ASSERT_GT(b.time_us, a.time_us);
        ASSERT_GE(b.azimuth_deg, a.azimuth_deg);
      }
    }
  }
  EXPECT_EQ(total, fed);
  EXPECT_EQ(assembler.counters().points_in, fed);
  EXPECT_EQ(assembler.counters().complete_scans, wraps - 1);
  EXPECT_EQ(assembler.pendingPoints(), 0u);
}

TEST(Vlp16Scan, CutsTheSingleReturnRecordingIntoTurns) { checkRealScans("einride_vlp16-go_recording.bin", false); }

TEST(Vlp16Scan, CutsTheDualReturnCaptureIntoTurns) { checkRealScans("nebula_vlp16_1673400471837873222.pcap", true); }

// Synthetic stream: `count` points, azimuth advancing `step_deg`, time `dt_us` apart.
std::vector<Point> sweep(double start_deg, double step_deg, std::size_t count, double t0_us, double dt_us) {
  std::vector<Point> points(count);
  for (std::size_t i = 0; i < count; ++i) {
    points[i].azimuth_deg = static_cast<float>(std::fmod(start_deg + step_deg * i, 360.0));
    points[i].time_us = std::fmod(t0_us + dt_us * i, static_cast<double>(kMicrosecondsPerHour));
    points[i].distance_m = 1.0f;
    points[i].y_m = 1.0f;
  }
  return points;
}

TEST(Vlp16Scan, TimeIsContinuousAcrossTheTopOfTheHour) {
  RecordingSink sink;
  ScanAssembler assembler({}, sink);
  // 2.5 turns, crossing the top of the hour in the middle of the second turn.
  const auto points = sweep(10.0, 0.5, 1800, kMicrosecondsPerHour - 100'000.0, 100.0);
  assembler.addPoints(points);
  assembler.flush();
  ASSERT_EQ(sink.scans.size(), 3u);
  EXPECT_EQ(assembler.counters().hour_wraps, 1u);
  double previous = -1;
  for (const auto& scan : sink.scans) {
    for (const Point& p : scan.points) {
      EXPECT_GT(p.time_us, previous);
      previous = p.time_us;
    }
  }
  EXPECT_GT(previous, static_cast<double>(kMicrosecondsPerHour));
}

TEST(Vlp16Scan, CutAzimuthIsConfigurable) {
  RecordingSink sink;
  ScanAssembler assembler({.cut_azimuth_deg = 180.0}, sink);
  assembler.addPoints(sweep(0.0, 1.0, 1000, 0.0, 10.0));
  assembler.flush();
  ASSERT_EQ(sink.scans.size(), 4u);  // points 0–179, 180–539, 540–899, 900–999
  EXPECT_EQ(sink.scans[0].points.size(), 180u);
  EXPECT_EQ(sink.scans[1].points.size(), 360u);
  EXPECT_FLOAT_EQ(sink.scans[1].points.front().azimuth_deg, 180.0f);
  EXPECT_FLOAT_EQ(sink.scans[1].points.back().azimuth_deg, 179.0f);
  EXPECT_EQ(sink.scans[3].points.size(), 100u);
  EXPECT_FALSE(sink.scans[0].info.complete);
  EXPECT_TRUE(sink.scans[1].info.complete);
  EXPECT_TRUE(sink.scans[2].info.complete);
  EXPECT_FALSE(sink.scans[3].info.complete);
}

TEST(Vlp16Scan, OverCapacityPointsAreDroppedAndCounted) {
  RecordingSink sink;
  ScanAssembler assembler({.capacity_points = 100}, sink);
  assembler.addPoints(sweep(0.0, 1.0, 500, 0.0, 10.0));  // turn 0–359 (360 points), then 140
  assembler.flush();
  ASSERT_EQ(sink.scans.size(), 2u);
  EXPECT_EQ(sink.scans[0].points.size(), 100u);
  EXPECT_EQ(sink.scans[0].info.dropped_points, 260u);
  EXPECT_EQ(sink.scans[1].points.size(), 100u);
  EXPECT_EQ(sink.scans[1].info.dropped_points, 40u);
  EXPECT_EQ(assembler.counters().points_dropped, 300u);
}

TEST(Vlp16Scan, DualReturnPairStraddlingTheCutGivesOneCut) {
  // Pairs at 35900, 35940, 35980, 20, 60, 100 cdeg: the pair at 35980 crosses 0° inside block 4,
  // and block 5 (its strongest return) then starts again just below 360°.
  std::vector<std::uint8_t> bytes(kDataPacketBytes, 0);
  for (unsigned block = 0; block < kBlocksPerPacket; ++block) {
    std::uint8_t* b = bytes.data() + block * kBlockBytes;
    const unsigned az = (35900 + 40 * (block / 2)) % 36000;
    b[0] = 0xFF;
    b[1] = 0xEE;
    b[2] = static_cast<std::uint8_t>(az & 0xFF);
    b[3] = static_cast<std::uint8_t>(az >> 8);
    for (unsigned c = 0; c < kChannelsPerBlock; ++c) {
      b[4 + 3 * c] = static_cast<std::uint8_t>(100 + block);  // distinct returns: nothing merges
      b[5 + 3 * c] = 1;
      b[6 + 3 * c] = 10;
    }
  }
  bytes[1204] = 0x39;
  bytes[1205] = kProductIdVlp16;
  PacketDecoder decoder;
  std::array<Point, kPointsPerPacket> points;
  const DecodeResult r = decoder.decode(bytes, points);
  ASSERT_EQ(r.error, PacketError::kNone);
  ASSERT_EQ(r.point_count, kPointsPerPacket);
  RecordingSink sink;
  ScanAssembler assembler({}, sink);
  assembler.addPoints(std::span<const Point>(points.data(), r.point_count));
  assembler.flush();
  ASSERT_EQ(sink.scans.size(), 2u);
  // 35980 + 40 × t/110.592 reaches 36000 at t = 55.296 µs: block 4's second firing sequence.
  EXPECT_EQ(sink.scans[0].points.size(), 4u * 32u + 16u);
  EXPECT_EQ(sink.scans[1].points.size(), 16u + 32u + 6u * 32u);  // block 5 stays whole
  EXPECT_EQ(assembler.counters().complete_scans, 0u);
}

// Sensor moving at constant velocity and yaw rate: pose(t) = Rz(ω t) with translation v t.
class ConstantMotion : public PoseSource {
 public:
  ConstantMotion(std::array<double, 3> velocity_mps, double yaw_rate_radps, double valid_until_us = 1e18)
      : velocity_mps_(velocity_mps), yaw_rate_radps_(yaw_rate_radps), valid_until_us_(valid_until_us) {}
  bool sensorPoseAt(double time_us, RigidTransform& pose) const override {
    if (time_us > valid_until_us_) return false;
    ++calls;
    const double t_s = time_us * 1e-6;
    const double yaw = yaw_rate_radps_ * t_s;
    pose.rotation = {std::cos(yaw), -std::sin(yaw), 0, std::sin(yaw), std::cos(yaw), 0, 0, 0, 1};
    pose.translation_m = {velocity_mps_[0] * t_s, velocity_mps_[1] * t_s, velocity_mps_[2] * t_s};
    return true;
  }
  mutable int calls = 0;

 private:
  std::array<double, 3> velocity_mps_;
  double yaw_rate_radps_;
  double valid_until_us_;
};

TEST(Vlp16Deskew, MovingSensorSeesAStaticWallFlatAfterDeskew) {
  // The wall is the plane y = 5 in the fixed frame. The sensor moves along +y at 10 m/s and
  // turns at 1 rad/s; measure the wall at several times and check deskew puts every point back
  // on the wall as seen from the sensor pose at the reference time.
  const ConstantMotion motion({0.0, 10.0, 0.0}, 1.0);
  const double reference_us = 100'000.0;
  RigidTransform at_reference;
  ASSERT_TRUE(motion.sensorPoseAt(reference_us, at_reference));
  std::vector<Point> points;
  std::vector<std::array<double, 3>> truth_in_reference;
  for (int i = 0; i < 50; ++i) {
    const double t_us = i * 2000.0;
    const std::array<double, 3> wall_fixed = {-2.0 + 0.1 * i, 5.0, 0.3};
    RigidTransform pose;
    motion.sensorPoseAt(t_us, pose);
    const auto in_sensor = pose.inverse().apply(wall_fixed);
    Point p;
    p.time_us = t_us;
    p.x_m = static_cast<float>(in_sensor[0]);
    p.y_m = static_cast<float>(in_sensor[1]);
    p.z_m = static_cast<float>(in_sensor[2]);
    points.push_back(p);
    truth_in_reference.push_back(at_reference.inverse().apply(wall_fixed));
  }
  const DeskewResult r = deskew(points, reference_us, motion);
  EXPECT_EQ(r.corrected, points.size());
  EXPECT_EQ(r.missing_pose, 0u);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(points[i].x_m, truth_in_reference[i][0], 1e-5);
    EXPECT_NEAR(points[i].y_m, truth_in_reference[i][1], 1e-5);
    EXPECT_NEAR(points[i].z_m, truth_in_reference[i][2], 1e-5);
  }
  // Without correction the first point would be 1 m off (10 m/s × 0.1 s).
  RigidTransform first_pose;
  motion.sensorPoseAt(0.0, first_pose);
  const auto raw_first = first_pose.inverse().apply({-2.0, 5.0, 0.3});
  EXPECT_GT(std::hypot(raw_first[0] - truth_in_reference[0][0], raw_first[1] - truth_in_reference[0][1]), 0.9);
}

TEST(Vlp16Deskew, MissingPosesLeavePointsAsMeasuredAndAreCounted) {
  const ConstantMotion motion({1.0, 0.0, 0.0}, 0.0, 50.0);
  std::vector<Point> points(4);
  for (int i = 0; i < 4; ++i) {
    points[i].time_us = 30.0 * i;  // 0, 30 have poses; 60, 90 do not
    points[i].x_m = 1.0f;
  }
  DeskewResult r = deskew(points, 40.0, motion);
  EXPECT_EQ(r.corrected, 2u);
  EXPECT_EQ(r.missing_pose, 2u);
  EXPECT_FLOAT_EQ(points[3].x_m, 1.0f);
  EXPECT_FLOAT_EQ(points[0].x_m, static_cast<float>(1.0 - 40e-6));
  r = deskew(points, 1000.0, motion);  // no pose at the reference time
  EXPECT_TRUE(r.reference_pose_missing);
  EXPECT_EQ(r.corrected, 0u);
}

TEST(Vlp16Deskew, AssemblerDeskewsEachScanToItsLastFiring) {
  const ConstantMotion motion({0.0, 0.0, 2.0}, 0.0);
  RecordingSink sink;
  ScanAssembler assembler({}, sink, &motion);
  auto points = sweep(0.0, 1.0, 720, 0.0, 100.0);  // two turns, 36 ms each
  assembler.addPoints(points);
  assembler.flush();
  ASSERT_EQ(sink.scans.size(), 2u);
  for (const auto& scan : sink.scans) {
    EXPECT_TRUE(scan.info.deskewed);
    EXPECT_EQ(scan.info.deskew_missing_pose, 0u);
    EXPECT_DOUBLE_EQ(scan.info.end_time_us, scan.points.back().time_us);
    // z was 0 when measured; the sensor rose 2 m/s since, so earlier points sit lower.
    const Point& first = scan.points.front();
    EXPECT_NEAR(first.z_m, -2.0 * (scan.info.end_time_us - first.time_us) * 1e-6, 1e-6);
    EXPECT_NEAR(scan.points.back().z_m, 0.0, 1e-9);
  }
}

TEST(Vlp16Deskew, BinnedPosesAreLookedUpOncePerIntervalAndStayWithinHalfAnInterval) {
  // 10 m/s along y, 1 rad/s yaw: points of one firing sequence (16 lasers 2.304 µs apart) share
  // the pose at the middle of their 55.296 µs interval.
  const ConstantMotion motion({0.0, 10.0, 0.0}, 1.0);
  const double interval_us = kFiringCycle_us;
  std::vector<Point> exact, binned;
  for (int seq = 0; seq < 20; ++seq) {
    for (int l = 0; l < 16; ++l) {
      Point p;
      p.time_us = seq * kFiringCycle_us + l * kLaserInterval_us + 1e-3;  // inside interval seq
      p.x_m = 3.0f;
      p.y_m = 4.0f;
      p.z_m = 0.5f;
      exact.push_back(p);
    }
  }
  binned = exact;
  const double reference_us = exact.back().time_us;
  motion.calls = 0;
  deskew(exact, reference_us, motion);
  const int exact_lookups = static_cast<int>(motion.calls);
  motion.calls = 0;
  const DeskewResult r = deskew(binned, reference_us, motion, interval_us);
  EXPECT_EQ(r.corrected, binned.size());
  EXPECT_EQ(exact_lookups, 1 + 320);
  EXPECT_EQ(static_cast<int>(motion.calls), 1 + 20);
  // The time error is at most T/2 = 27.6 µs: 0.28 mm of travel plus 27.6 µrad × 5 m of turn.
  double worst = 0.0;
  for (std::size_t i = 0; i < exact.size(); ++i) {
    worst = std::max(worst, static_cast<double>(std::hypot(exact[i].x_m - binned[i].x_m, exact[i].y_m - binned[i].y_m, exact[i].z_m - binned[i].z_m)));
  }
  EXPECT_LT(worst, 0.5e-3);
  EXPECT_GT(worst, 1e-5);  // really binned, not the exact poses
  // Within each interval, the points sit as if all fired at its middle.
  RigidTransform mid, ref;
  ASSERT_TRUE(motion.sensorPoseAt(0.5 * interval_us, mid));
  ASSERT_TRUE(motion.sensorPoseAt(reference_us, ref));
  const auto q = mid.then(ref.inverse()).apply({3.0, 4.0, 0.5});
  EXPECT_NEAR(binned[0].x_m, q[0], 1e-5);
  EXPECT_NEAR(binned[15].y_m, q[1], 1e-5);
}

TEST(Vlp16Deskew, TransformAlgebra) {
  RigidTransform a;
  const double c = std::cos(0.3), s = std::sin(0.3);
  a.rotation = {c, -s, 0, s, c, 0, 0, 0, 1};
  a.translation_m = {1, 2, 3};
  const auto identity = a.then(a.inverse());
  const auto p = identity.apply({0.5, -0.25, 4.0});
  EXPECT_NEAR(p[0], 0.5, 1e-12);
  EXPECT_NEAR(p[1], -0.25, 1e-12);
  EXPECT_NEAR(p[2], 4.0, 1e-12);
  const auto q = a.then(a).apply({1, 0, 0});
  const auto r = a.apply(a.apply({1, 0, 0}));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(q[i], r[i], 1e-12);
}

}  // namespace
}  // namespace gatsbi::vlp16
