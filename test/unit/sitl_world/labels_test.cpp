// The SITL label side channel: each decoded point gets the label of its own packet and channel,
// whatever order points are asked in, and nothing once its packet has been dropped.
#include <gtest/gtest.h>

#include <vector>

#include "tools/sitl/runner/labels.hpp"

namespace gatsbi::sitl {
namespace {

constexpr double kPacketSpanUs = vlp16::kBlocksPerPacket * vlp16::kBlockSpan_us;

SurfaceTag tagFor(int packet, std::size_t index) {
  switch ((packet + static_cast<int>(index)) % 3) {
    case 0: return SurfaceTag::kInfrastructure;
    case 1: return SurfaceTag::kObstacle;
    default: return SurfaceTag::kNone;
  }
}

Vlp16Packet packetAt(int n, double t0_us) {
  Vlp16Packet p;
  p.sim_time_us = t0_us + n * kPacketSpanUs;
  for (std::size_t i = 0; i < p.labels.size(); ++i) p.labels[i] = tagFor(n, i);
  return p;
}

map::PointClass expected(SurfaceTag t) {
  if (t == SurfaceTag::kInfrastructure) return map::PointClass::kInfrastructure;
  if (t == SurfaceTag::kObstacle) return map::PointClass::kObstacle;
  return map::PointClass::kUnknown;
}

// Every channel of packet n, with its firing time, in block order.
std::vector<vlp16::Point> pointsOf(int n, double t0_us) {
  std::vector<vlp16::Point> out;
  for (std::size_t b = 0; b < vlp16::kBlocksPerPacket; ++b)
    for (int s = 0; s < 2; ++s)
      for (int l = 0; l < 16; ++l) {
        vlp16::Point p;
        p.time_us = t0_us + n * kPacketSpanUs + static_cast<double>(b) * vlp16::kBlockSpan_us + s * vlp16::kFiringCycle_us +
                    l * vlp16::kLaserInterval_us;
        p.laser_id = static_cast<std::uint8_t>(l);
        out.push_back(p);
      }
  return out;
}

TEST(LabelSideChannel, GivesEachPointItsPacketsLabelInAnyOrder) {
  const double t0 = 1'000'000.0;
  LabelSideChannel labels;
  for (int n = 0; n < 5; ++n) labels.push(packetAt(n, t0));
  std::uint64_t checked = 0;
  for (int n : {2, 0, 4, 2, 1, 3, 0}) {
    const std::vector<vlp16::Point> pts = pointsOf(n, t0);
    std::vector<map::PointClass> out(pts.size());
    labels.classify(pts, out);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      ASSERT_EQ(out[i], expected(tagFor(n, i))) << "packet " << n << " channel " << i;
      ++checked;
    }
  }
  EXPECT_EQ(labels.lookedUp(), checked) << "every point found its packet";
  EXPECT_EQ(labels.misses(), checked / 3) << "the channels labelled neither structure nor obstacle";
  // Points of two packets interleaved, one by one.
  const std::vector<vlp16::Point> a = pointsOf(1, t0), b = pointsOf(3, t0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    map::PointClass out[2];
    const vlp16::Point two[2] = {a[i], b[i]};
    labels.classify(two, out);
    ASSERT_EQ(out[0], expected(tagFor(1, i)));
    ASSERT_EQ(out[1], expected(tagFor(3, i)));
  }
}

TEST(LabelSideChannel, ForgetsPacketsOlderThanItKeeps) {
  const double t0 = 1'000'000.0;
  LabelSideChannel labels;
  labels.push(packetAt(0, t0));
  const std::vector<vlp16::Point> old_points = pointsOf(0, t0);
  std::vector<map::PointClass> out(old_points.size());
  labels.classify(old_points, out);  // found (and remembered) before it is dropped
  EXPECT_EQ(out[0], expected(tagFor(0, 0)));
  // A packet more than kKeepUs later drops it: its points now find nothing before them.
  const int later = static_cast<int>(LabelSideChannel::kKeepUs / kPacketSpanUs) + 10;
  labels.push(packetAt(later, t0));
  const std::uint64_t misses_before = labels.misses();
  labels.classify(old_points, out);
  for (const map::PointClass c : out) EXPECT_EQ(c, map::PointClass::kUnknown);
  EXPECT_EQ(labels.misses() - misses_before, old_points.size());
  const std::vector<vlp16::Point> new_points = pointsOf(later, t0);
  out.resize(new_points.size());
  labels.classify(new_points, out);
  for (std::size_t i = 0; i < new_points.size(); ++i) ASSERT_EQ(out[i], expected(tagFor(later, i)));
}

}  // namespace
}  // namespace gatsbi::sitl
