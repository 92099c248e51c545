// libFuzzer harness: VLP-16 position packet decoder and the NMEA RMC parser.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>

#include "drivers/vlp16/position.hpp"

namespace {
namespace v = gatsbi::vlp16;

void check(bool ok) {
  if (!ok) std::abort();
}

void checkFix(const v::RmcFix& fix) {
  if (fix.has_position) {
    check(fix.latitude_deg >= -90.0 && fix.latitude_deg <= 90.0);
    check(fix.longitude_deg >= -180.0 && fix.longitude_deg <= 180.0);
  }
  if (fix.has_time) check(fix.hour < 24 && fix.minute < 60 && fix.second < 62.0);
  if (fix.has_date) check(fix.month >= 1 && fix.month <= 12 && fix.day >= 1 && fix.day <= 31);
  if (fix.has_speed) check(std::isfinite(fix.speed_mps) && fix.speed_mps >= 0.0);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> input(data, size);
  v::PositionDecoder decoder;
  v::PositionPacket packet;

  // 1. As a whole position packet (and, for long inputs such as captures, every 512-byte slice).
  if (decoder.decode(input, packet) == v::PositionError::kNone && packet.has_rmc) checkFix(packet.rmc);
  for (std::size_t at = 0; at + v::kPositionPacketBytes <= size && at < 64 * v::kPositionPacketBytes;
       at += v::kPositionPacketBytes) {
    if (decoder.decode(input.subspan(at, v::kPositionPacketBytes), packet) == v::PositionError::kNone && packet.has_rmc) {
      checkFix(packet.rmc);
    }
  }

  // 2. As the NMEA field of an otherwise valid packet.
  std::array<std::uint8_t, v::kPositionPacketBytes> built{};
  std::copy_n(data, std::min(size, v::kNmeaMaxBytes), built.begin() + v::kNmeaOffset);
  if (decoder.decode(built, packet) == v::PositionError::kNone && packet.has_rmc) checkFix(packet.rmc);

  // 3. As a sentence on its own.
  v::RmcFix fix;
  const std::string_view text(reinterpret_cast<const char*>(data), std::min<std::size_t>(size, 4096));
  if (v::parseRmc(text, fix) == v::NmeaError::kNone) checkFix(fix);

  const auto& c = decoder.counters();
  check(c.accepted + c.rejectedTotal() >= 2);
  return 0;
}
