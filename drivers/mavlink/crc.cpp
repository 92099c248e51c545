#include "drivers/mavlink/crc.hpp"

namespace gatsbi::mavlink {

std::uint16_t crcAccumulate(std::uint16_t crc, std::span<const std::uint8_t> bytes) {
  for (std::uint8_t b : bytes) crc = crcAccumulate(crc, b);
  return crc;
}

std::uint16_t crcX25(std::span<const std::uint8_t> bytes) { return crcAccumulate(kCrcInit, bytes); }

}  // namespace gatsbi::mavlink
