#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/parser.hpp"
#include "test/unit/mavlink/test_util.hpp"

namespace gatsbi::mavlink {
namespace {

Heartbeat knownHeartbeat() {
  Heartbeat hb;
  hb.custom_mode = 0x12345678;
  hb.type = 2;
  hb.autopilot = 12;
  hb.base_mode = 0x81;
  hb.system_status = 4;
  hb.mavlink_version = 3;
  return hb;
}

TEST(MavlinkEncoder, SignedFrameMatchesAnIndependentImplementation) {
  // Built with Python's hashlib and a separate CRC: key 00..1f, link 7, timestamp 0x123456789A.
  const std::vector<std::uint8_t> expected = {
      0xFD, 0x09, 0x01, 0x00, 0x00, 0x01, 0x01, 0x00, 0x00, 0x00, 0x78, 0x56, 0x34, 0x12, 0x02, 0x0C, 0x81,
      0x04, 0x03, 0xFD, 0xF6, 0x07, 0x9A, 0x78, 0x56, 0x34, 0x12, 0x00, 0x16, 0x78, 0x97, 0xE1, 0x85, 0x4A};
  SigningKey key;
  for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = static_cast<std::uint8_t>(i);
  FrameEncoder enc(1, 1);
  enc.enableSigning(key, 7);
  enc.setSigningClock(0x123456789AULL);
  std::array<std::uint8_t, kMaxFrameLen> out{};
  const std::size_t n = enc.encode(knownHeartbeat(), out);
  ASSERT_EQ(n, expected.size());
  EXPECT_TRUE(std::equal(expected.begin(), expected.end(), out.begin()));
  EXPECT_EQ(enc.lastSigningTimestamp(), 0x123456789AULL);
}

TEST(MavlinkEncoder, V1FrameMatchesAnIndependentImplementation) {
  const std::vector<std::uint8_t> expected = {0xFE, 0x09, 0x05, 0x01, 0x01, 0x00, 0x78, 0x56, 0x34,
                                              0x12, 0x02, 0x0C, 0x81, 0x04, 0x03, 0xD3, 0x40};
  FrameEncoder enc(1, 1);
  enc.setNextSequence(5);
  std::array<std::uint8_t, Heartbeat::kMaxPayloadLen> payload{};
  ASSERT_EQ(encodePayload(knownHeartbeat(), payload), payload.size());
  std::array<std::uint8_t, kMaxFrameLen> out{};
  const std::size_t n = enc.encodeV1(Heartbeat::kMsgId, payload, out);
  ASSERT_EQ(n, expected.size());
  EXPECT_TRUE(std::equal(expected.begin(), expected.end(), out.begin()));
  EXPECT_EQ(enc.encodeV1(300, payload, out), 0u);
  EXPECT_EQ(enc.error(), EncodeError::kMsgIdTooLarge);
}

TEST(MavlinkEncoder, SequenceNumbersCountAndWrap) {
  FrameEncoder enc(1, 1);
  test::RecordingSink sink;
  Parser p;
  std::array<std::uint8_t, kMaxFrameLen> out{};
  for (int i = 0; i < 300; ++i) {
    const std::size_t n = enc.encode(Heartbeat{}, out);
    ASSERT_GT(n, 0u);
    p.feed(std::span<const std::uint8_t>(out.data(), n), sink);
  }
  ASSERT_EQ(sink.out.frames.size(), 300u);
  for (int i = 0; i < 300; ++i) EXPECT_EQ(sink.out.frames[i].seq, i % 256);
  EXPECT_EQ(enc.stats().frames, 300u);
}

TEST(MavlinkEncoder, TrimsTrailingZerosButKeepsOneByte) {
  FrameEncoder enc(1, 1);
  std::array<std::uint8_t, kMaxFrameLen> out{};
  const std::array<std::uint8_t, 9> zeros{};
  ASSERT_EQ(enc.encode(0, zeros, out), kHeaderLenV2 + 1 + kChecksumLen);
  EXPECT_EQ(out[1], 1);
  const std::array<std::uint8_t, 9> tail_zeros = {1, 2, 3, 0, 0, 0, 0, 0, 0};
  ASSERT_EQ(enc.encode(0, tail_zeros, out), kHeaderLenV2 + 3 + kChecksumLen);
  const std::array<std::uint8_t, 9> inner_zero = {1, 0, 0, 0, 0, 0, 0, 0, 3};
  ASSERT_EQ(enc.encode(0, inner_zero, out), kHeaderLenV2 + 9 + kChecksumLen);
}

TEST(MavlinkEncoder, SigningTimestampsStrictlyIncreaseEvenIfTheClockStalls) {
  FrameEncoder enc(1, 1);
  enc.enableSigning(SigningKey{{5}}, 0);
  std::array<std::uint8_t, kMaxFrameLen> out{};
  enc.setSigningClock(1000);
  enc.encode(Heartbeat{}, out);
  EXPECT_EQ(enc.lastSigningTimestamp(), 1000u);
  enc.encode(Heartbeat{}, out);
  EXPECT_EQ(enc.lastSigningTimestamp(), 1001u);
  enc.setSigningClock(500);  // clock stepped back
  enc.encode(Heartbeat{}, out);
  EXPECT_EQ(enc.lastSigningTimestamp(), 1002u);
  enc.setSigningClock(5000);
  enc.encode(Heartbeat{}, out);
  EXPECT_EQ(enc.lastSigningTimestamp(), 5000u);
}

TEST(MavlinkEncoder, RefusesWhatItCannotWrite) {
  FrameEncoder enc(1, 1);
  std::array<std::uint8_t, 10> small{};
  EXPECT_EQ(enc.encode(Heartbeat{}, small), 0u);
  EXPECT_EQ(enc.error(), EncodeError::kBufferTooSmall);
  EXPECT_EQ(enc.nextSequence(), 0);  // nothing sent, nothing counted
  std::array<std::uint8_t, kMaxFrameLen> out{};
  const std::array<std::uint8_t, 3> payload = {1, 2, 3};
  EXPECT_EQ(enc.encode(0x00ABCDEF, payload, out), 0u);
  EXPECT_EQ(enc.error(), EncodeError::kUnknownMsgId);
  EXPECT_EQ(enc.encode(0x01000000, 7, payload, out), 0u);
  EXPECT_EQ(enc.error(), EncodeError::kMsgIdTooLarge);
  std::vector<std::uint8_t> too_long(256, 1);
  EXPECT_EQ(enc.encode(0, too_long, out), 0u);
  EXPECT_EQ(enc.error(), EncodeError::kPayloadTooLong);
  EXPECT_EQ(enc.stats().errors, 4u);
  // With an explicit CRC_EXTRA an id outside our table can still be sent.
  EXPECT_GT(enc.encode(0x00ABCDEF, 7, payload, out), 0u);
}

}  // namespace
}  // namespace gatsbi::mavlink
