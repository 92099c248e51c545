#pragma once
// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320, init and final xor 0xFFFFFFFF): the
// checksum of every flight-log header and record. Table driven; the table is built at compile time.
#include <cstddef>
#include <cstdint>
#include <span>

namespace gatsbi::log {

inline constexpr std::uint32_t kCrc32Init = 0xFFFFFFFFu;

// Feeds bytes into a running (pre-final-xor) CRC state; start from kCrc32Init.
std::uint32_t crc32Update(std::uint32_t state, std::span<const std::uint8_t> bytes);

inline std::uint32_t crc32Final(std::uint32_t state) { return state ^ 0xFFFFFFFFu; }

// One-shot CRC of a byte span ("123456789" gives 0xCBF43926).
inline std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  return crc32Final(crc32Update(kCrc32Init, bytes));
}

}  // namespace gatsbi::log
