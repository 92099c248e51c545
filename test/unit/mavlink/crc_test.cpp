#include <gtest/gtest.h>

#include <array>
#include <string_view>

#include "drivers/mavlink/crc.hpp"
#include "test/unit/mavlink/test_util.hpp"

namespace gatsbi::mavlink {
namespace {

std::span<const std::uint8_t> bytesOf(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(MavlinkCrc, CheckValueOfCrc16Mcrf4xx) {
  // The catalogued check value of CRC-16/MCRF4XX over "123456789".
  EXPECT_EQ(crcX25(bytesOf("123456789")), 0x6F91);
}

TEST(MavlinkCrc, EmptyInputIsTheInitialValue) { EXPECT_EQ(crcX25({}), kCrcInit); }

TEST(MavlinkCrc, IncrementalEqualsOneShot) {
  const std::string_view s = "The quick brown fox jumps over the lazy dog";
  std::uint16_t crc = kCrcInit;
  for (char c : s) crc = crcAccumulate(crc, static_cast<std::uint8_t>(c));
  EXPECT_EQ(crc, crcX25(bytesOf(s)));
  const auto b = bytesOf(s);
  EXPECT_EQ(crcAccumulate(crcX25(b.first(10)), b.subspan(10)), crcX25(b));
}

TEST(MavlinkCrc, ChecksAHeartbeatFromRealPx4Traffic) {
  // The PX4 capture is frames back to back; walk them to the first HEARTBEAT (msgid 0, CRC_EXTRA 50).
  const auto bytes = test::readFile(std::string(GATSBI_SHARED_DIR) + "/data/mavlink/node-mavlink_mavlink-v2-3412-packets.bin");
  std::size_t at = 0;
  while (at + 12 <= bytes.size() && (bytes[at + 7] | (bytes[at + 8] << 8) | (bytes[at + 9] << 16)) != 0) {
    ASSERT_EQ(bytes[at], 0xFD);
    at += 12 + bytes[at + 1] + ((bytes[at + 2] & 1) ? 13 : 0);
  }
  ASSERT_LT(at + 12, bytes.size());
  const std::size_t len = bytes[at + 1];
  const std::span<const std::uint8_t> covered(bytes.data() + at + 1, 9 + len);
  const std::uint16_t sent = static_cast<std::uint16_t>(bytes[at + 10 + len] | (bytes[at + 11 + len] << 8));
  EXPECT_EQ(crcAccumulate(crcX25(covered), std::uint8_t{50}), sent);
  // Any other CRC_EXTRA fails: that is what the byte is for.
  EXPECT_NE(crcAccumulate(crcX25(covered), std::uint8_t{51}), sent);
}

}  // namespace
}  // namespace gatsbi::mavlink
