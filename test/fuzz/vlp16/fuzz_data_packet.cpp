// libFuzzer harness: VLP-16 data packet decoder and scan assembly.
// The input is tried as one packet and as a run of 1206-byte packets (so real captures replay).
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "drivers/vlp16/decoder.hpp"
#include "drivers/vlp16/scan.hpp"

namespace {
namespace v = gatsbi::vlp16;

class NullSink : public v::ScanSink {
 public:
  void onScan(const v::Scan& scan) override {
    if (scan.points.size() > v::kPointsPerPacket * 8) std::abort();  // capacity below
  }
};

void check(bool ok) {
  if (!ok) std::abort();
}

void checkPoints(const v::DecodeResult& r, const std::array<v::Point, v::kPointsPerPacket>& points) {
  check(r.point_count <= v::kPointsPerPacket);
  if (r.error != v::PacketError::kNone) check(r.point_count == 0);
  for (std::size_t i = 0; i < r.point_count; ++i) {
    const v::Point& p = points[i];
    check(p.azimuth_deg >= 0.0f && p.azimuth_deg < 360.0f);
    check(p.laser_id < v::kLaserCount);
    check(std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.z_m));
    check(p.distance_m >= 0.0f && p.distance_m < 131.1f);  // 65535 × 2 mm
    check(p.time_us >= 0.0 && p.time_us < v::kMicrosecondsPerHour + 2000.0);
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  NullSink sink;
  v::ScanAssembler assembler({.capacity_points = v::kPointsPerPacket * 8}, sink);
  std::array<v::Point, v::kPointsPerPacket> points;
  v::PacketDecoder everything({.keep_no_return = true, .merge_dual_duplicates = false});
  v::PacketDecoder map_stream;
  const std::span<const std::uint8_t> input(data, size);

  v::DecodeResult r = everything.decode(input, points);
  checkPoints(r, points);
  check((r.error == v::PacketError::kNone) == (size == v::kDataPacketBytes && r.point_count == v::kPointsPerPacket));

  for (std::size_t at = 0; at + v::kDataPacketBytes <= size; at += v::kDataPacketBytes) {
    const auto packet = input.subspan(at, v::kDataPacketBytes);
    r = everything.decode(packet, points);
    checkPoints(r, points);
    r = map_stream.decode(packet, points);
    checkPoints(r, points);
    assembler.addPoints(std::span<const v::Point>(points.data(), r.point_count));
  }
  assembler.flush();
  const auto& c = everything.counters();
  check(c.accepted + c.rejectedTotal() == 1 + size / v::kDataPacketBytes);
  return 0;
}
