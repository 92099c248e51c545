#pragma once
// X.25 CRC-16 (CRC-16/MCRF4XX: poly 0x1021 reflected, init 0xFFFF, no final xor), as MAVLink uses it.
#include <cstdint>
#include <span>

namespace gatsbi::mavlink {

inline constexpr std::uint16_t kCrcInit = 0xFFFF;

constexpr std::uint16_t crcAccumulate(std::uint16_t crc, std::uint8_t byte) {
  std::uint8_t tmp = static_cast<std::uint8_t>(byte ^ static_cast<std::uint8_t>(crc & 0xFF));
  tmp = static_cast<std::uint8_t>(tmp ^ static_cast<std::uint8_t>(tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (static_cast<std::uint16_t>(tmp) << 8) ^
                                    (static_cast<std::uint16_t>(tmp) << 3) ^ (tmp >> 4));
}

std::uint16_t crcAccumulate(std::uint16_t crc, std::span<const std::uint8_t> bytes);

// CRC of bytes from kCrcInit.
std::uint16_t crcX25(std::span<const std::uint8_t> bytes);

}  // namespace gatsbi::mavlink
