// The byte layout of headers and records, and the CRC that guards them.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "core/log/codec.hpp"
#include "core/log/flight_log.hpp"
#include "test/unit/log/log_test_util.hpp"

namespace gatsbi::log {
namespace {

std::span<const std::uint8_t> bytesOf(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(LogCrc32, MatchesTheIeeeCheckValue) {
  EXPECT_EQ(crc32(bytesOf("123456789")), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
  // Incremental equals one-shot.
  std::uint32_t s = crc32Update(kCrc32Init, bytesOf("1234"));
  s = crc32Update(s, bytesOf("56789"));
  EXPECT_EQ(crc32Final(s), 0xCBF43926u);
}

TEST(LogHeader, RoundTripsAndIsLittleEndian) {
  std::vector<std::uint8_t> buf(kMaxHeaderBytes);
  const LogHeaderInfo info{"gatsbi 0.1.0 abc", -42, 0xA1B2C3D4u};
  const auto n = encodeHeader(info, buf);
  ASSERT_TRUE(n);
  EXPECT_EQ(*n, headerBytes(info));
  EXPECT_EQ(*n, kMinHeaderBytes + info.build_id.size());
  EXPECT_EQ(std::memcmp(buf.data(), "GATSBILG", 8), 0);
  EXPECT_EQ(buf[8], 1);  // version 1, little-endian
  EXPECT_EQ(buf[9], 0);
  EXPECT_EQ(loadLe<std::uint16_t>(buf.data() + 10), *n);
  EXPECT_EQ(loadLe<std::uint32_t>(buf.data() + *n - 4), crc32(std::span(buf).first(*n - 4)));

  const HeaderParse h = parseHeader(std::span(buf).first(*n));
  ASSERT_EQ(h.status, HeaderStatus::kOk);
  EXPECT_EQ(h.header.version, kFormatVersion);
  EXPECT_EQ(h.header.header_bytes, *n);
  EXPECT_EQ(h.header.created_us, -42);
  EXPECT_EQ(h.header.session_id, 0xA1B2C3D4u);
  EXPECT_EQ(h.header.build_id, "gatsbi 0.1.0 abc");
}

TEST(LogHeader, TruncatesAnOverlongBuildId) {
  const std::string id(kMaxBuildIdBytes + 50, 'x');
  std::vector<std::uint8_t> buf(kMaxHeaderBytes);
  const auto n = encodeHeader(LogHeaderInfo{id, 0, 0}, buf);
  ASSERT_TRUE(n);
  const HeaderParse h = parseHeader(std::span(buf).first(*n));
  ASSERT_EQ(h.status, HeaderStatus::kOk);
  EXPECT_EQ(h.header.build_id.size(), kMaxBuildIdBytes);
}

TEST(LogHeader, RefusesAnOutputThatIsTooSmall) {
  std::vector<std::uint8_t> buf(kMinHeaderBytes + 2);
  EXPECT_FALSE(encodeHeader(LogHeaderInfo{"abc", 0, 0}, buf));
  EXPECT_TRUE(encodeHeader(LogHeaderInfo{"ab", 0, 0}, buf));
}

TEST(LogHeader, ExtensionBytesBeforeTheCrcAreTolerated) {
  // A same-version writer may add fields after the build id; the CRC still comes last.
  std::vector<std::uint8_t> buf(kMaxHeaderBytes);
  const std::size_t n = *encodeHeader(LogHeaderInfo{"id", 5, 6}, buf);
  std::vector<std::uint8_t> ext(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n - 4));
  ext.insert(ext.end(), {9, 9, 9, 9, 9});
  storeLe<std::uint16_t>(ext.data() + 10, static_cast<std::uint16_t>(ext.size() + 4));
  const std::uint32_t crc = crc32(ext);
  ext.resize(ext.size() + 4);
  storeLe<std::uint32_t>(ext.data() + ext.size() - 4, crc);
  const HeaderParse h = parseHeader(ext);
  ASSERT_EQ(h.status, HeaderStatus::kOk);
  EXPECT_EQ(h.header.build_id, "id");
  EXPECT_EQ(h.header.header_bytes, ext.size());
}

TEST(LogHeader, ReasonsForBadHeaders) {
  std::vector<std::uint8_t> good(kMaxHeaderBytes);
  good.resize(*encodeHeader(LogHeaderInfo{"build", 1, 2}, good));

  EXPECT_EQ(parseHeader({}).status, HeaderStatus::kEmpty);

  auto magic = good;
  magic[3] = 'X';
  EXPECT_EQ(parseHeader(magic).status, HeaderStatus::kBadMagic);
  EXPECT_EQ(parseHeader(bytesOf("hello, this is not a flight log")).status, HeaderStatus::kBadMagic);
  EXPECT_EQ(parseHeader(bytesOf("GAT!")).status, HeaderStatus::kBadMagic);

  // A newer version is named as such even though its CRC is valid (or not).
  auto version = good;
  storeLe<std::uint16_t>(version.data() + 8, 2);
  HeaderParse h = parseHeader(version);
  EXPECT_EQ(h.status, HeaderStatus::kUnsupportedVersion);
  EXPECT_EQ(h.found_version, 2);
  storeLe<std::uint32_t>(version.data() + version.size() - 4, crc32(std::span(version).first(version.size() - 4)));
  EXPECT_EQ(parseHeader(version).status, HeaderStatus::kUnsupportedVersion);

  auto length = good;
  storeLe<std::uint16_t>(length.data() + 10, 5);
  EXPECT_EQ(parseHeader(length).status, HeaderStatus::kBadLength);
  storeLe<std::uint16_t>(length.data() + 10, static_cast<std::uint16_t>(kMaxHeaderBytes + 1));
  EXPECT_EQ(parseHeader(length).status, HeaderStatus::kBadLength);

  for (std::size_t i = 12; i < good.size(); ++i) {
    auto crc = good;
    crc[i] ^= 0x10;
    EXPECT_EQ(parseHeader(crc).status, HeaderStatus::kBadCrc) << "byte " << i;
  }

  // A build id length that claims more bytes than the header has, with a valid CRC.
  auto id_len = good;
  storeLe<std::uint16_t>(id_len.data() + 24, 200);
  storeLe<std::uint32_t>(id_len.data() + id_len.size() - 4, crc32(std::span(id_len).first(id_len.size() - 4)));
  EXPECT_EQ(parseHeader(id_len).status, HeaderStatus::kBadLength);
}

TEST(LogHeader, EveryTruncationIsReportedAsTruncated) {
  std::vector<std::uint8_t> good(kMaxHeaderBytes);
  good.resize(*encodeHeader(LogHeaderInfo{"build", 1, 2}, good));
  for (std::size_t n = 1; n < good.size(); ++n) {
    EXPECT_EQ(parseHeader(std::span(good).first(n)).status, HeaderStatus::kTruncated) << n;
  }
}

TEST(LogRecordFrame, LayoutAndRoundTrip) {
  std::vector<std::uint8_t> buf(64);
  const std::uint8_t payload[] = {1, 2, 3, 4, 5};
  const auto n = encodeRecord(buf, 0x1234, -7, payload);
  ASSERT_TRUE(n);
  EXPECT_EQ(*n, recordBytes(5));
  EXPECT_EQ(buf[0], 0xA5);
  EXPECT_EQ(buf[1], 0x5A);
  EXPECT_EQ(loadLe<std::uint16_t>(buf.data() + 2), 0x1234);
  EXPECT_EQ(loadLe<std::int64_t>(buf.data() + 4), -7);
  EXPECT_EQ(loadLe<std::uint32_t>(buf.data() + 12), 5u);
  EXPECT_EQ(loadLe<std::uint32_t>(buf.data() + 21), crc32(std::span(buf).subspan(2, 19)));

  const RecordParse r = parseRecord(std::span(buf).first(*n));
  ASSERT_EQ(r.status, FrameStatus::kOk);
  EXPECT_EQ(r.bytes, *n);
  EXPECT_EQ(r.record.type, 0x1234);
  EXPECT_EQ(r.record.timestamp_us, -7);
  ASSERT_EQ(r.record.payload.size(), 5u);
  EXPECT_EQ(r.record.payload[4], 5);
}

TEST(LogRecordFrame, StatusOfDamagedFrames) {
  std::vector<std::uint8_t> buf(64);
  const std::uint8_t payload[] = {9, 8, 7};
  const std::size_t n = *encodeRecord(buf, 1, 2, payload);
  buf.resize(n);

  for (std::size_t k = 1; k < n; ++k) {
    EXPECT_EQ(parseRecord(std::span(buf).first(k)).status, FrameStatus::kIncomplete) << k;
  }
  auto sync = buf;
  sync[1] = 0;
  EXPECT_EQ(parseRecord(sync).status, FrameStatus::kBadSync);
  sync = buf;
  sync[0] = 0;
  EXPECT_EQ(parseRecord(std::span(sync).first(1)).status, FrameStatus::kBadSync);

  auto len = buf;
  storeLe<std::uint32_t>(len.data() + 12, static_cast<std::uint32_t>(kMaxPayloadBytes + 1));
  EXPECT_EQ(parseRecord(len).status, FrameStatus::kBadLength);

  for (std::size_t i = 2; i < n; ++i) {
    auto bad = buf;
    bad[i] ^= 0x01;
    const FrameStatus s = parseRecord(bad).status;
    EXPECT_TRUE(s == FrameStatus::kBadCrc || s == FrameStatus::kIncomplete || s == FrameStatus::kBadLength)
        << "byte " << i;
  }
}

TEST(LogRecordFrame, RejectsPayloadsAboveTheLimitAndOutputsTooSmall) {
  std::vector<std::uint8_t> big(kMaxPayloadBytes + 1);
  std::vector<std::uint8_t> out(kMaxRecordBytes + 8);
  EXPECT_FALSE(encodeRecord(out, 1, 0, big));
  EXPECT_TRUE(encodeRecord(out, 1, 0, std::span(big).first(kMaxPayloadBytes)));
  std::vector<std::uint8_t> small(recordBytes(3) - 1);
  const std::uint8_t p[] = {1, 2, 3};
  EXPECT_FALSE(encodeRecord(small, 1, 0, p));
}

}  // namespace
}  // namespace gatsbi::log
