// Position packets and the $GPRMC parser.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "drivers/vlp16/position.hpp"

namespace gatsbi::vlp16 {
namespace {

// The textbook sentence, with its published checksum.
constexpr const char* kTextbookRmc = "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A";

std::string withChecksum(const std::string& body) {  // body without '$' and '*hh'
  unsigned sum = 0;
  for (char c : body) sum ^= static_cast<unsigned char>(c);
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X", sum);
  return "$" + body + tail;
}

std::vector<std::uint8_t> positionPacket(const std::string& nmea, std::uint32_t timestamp_us = 123456789,
                                         std::uint8_t pps = 2) {
  std::vector<std::uint8_t> b(kPositionPacketBytes, 0);
  for (int i = 0; i < 4; ++i) b[kPositionTimestampOffset + i] = static_cast<std::uint8_t>(timestamp_us >> (8 * i));
  b[kPpsStatusOffset] = pps;
  std::memcpy(b.data() + kNmeaOffset, nmea.data(), std::min(nmea.size(), kNmeaMaxBytes));
  return b;
}

TEST(Vlp16Nmea, ParsesTheTextbookSentence) {
  RmcFix fix;
  ASSERT_EQ(parseRmc(kTextbookRmc, fix), NmeaError::kNone);
  EXPECT_EQ(fix.talker[0], 'G');
  EXPECT_EQ(fix.talker[1], 'P');
  EXPECT_TRUE(fix.valid);
  EXPECT_TRUE(fix.has_time);
  EXPECT_EQ(fix.hour, 12);
  EXPECT_EQ(fix.minute, 35);
  EXPECT_DOUBLE_EQ(fix.second, 19.0);
  ASSERT_TRUE(fix.has_position);
  EXPECT_NEAR(fix.latitude_deg, 48.0 + 7.038 / 60.0, 1e-12);
  EXPECT_NEAR(fix.longitude_deg, 11.0 + 31.0 / 60.0, 1e-12);
  ASSERT_TRUE(fix.has_speed);
  EXPECT_NEAR(fix.speed_mps, 22.4 * 1852.0 / 3600.0, 1e-12);
  ASSERT_TRUE(fix.has_course);
  EXPECT_NEAR(fix.course_deg, 84.4, 1e-12);
  ASSERT_TRUE(fix.has_date);
  EXPECT_EQ(fix.day, 23);
  EXPECT_EQ(fix.month, 3);
  EXPECT_EQ(fix.year, 2094);  // two-digit year, read as 20yy
  EXPECT_EQ(fix.mode, '\0');
}

TEST(Vlp16Nmea, ParsesSouthWestFractionalSecondsModeAndLineEnd) {
  const std::string s =
      withChecksum("GNRMC,235959.50,A,3355.1234,S,15112.5000,W,0.0,,311224,,,D") + "\r\n";
  RmcFix fix;
  ASSERT_EQ(parseRmc(s, fix), NmeaError::kNone);
  EXPECT_EQ(fix.talker[1], 'N');
  EXPECT_DOUBLE_EQ(fix.second, 59.5);
  EXPECT_NEAR(fix.latitude_deg, -(33.0 + 55.1234 / 60.0), 1e-12);
  EXPECT_NEAR(fix.longitude_deg, -(151.0 + 12.5 / 60.0), 1e-12);
  EXPECT_FALSE(fix.has_course);
  EXPECT_EQ(fix.year, 2024);
  EXPECT_EQ(fix.mode, 'D');
}

TEST(Vlp16Nmea, AcceptsANoFixSentenceWithEmptyFields) {
  RmcFix fix;
  ASSERT_EQ(parseRmc(withChecksum("GPRMC,,V,,,,,,,,,,N"), fix), NmeaError::kNone);
  EXPECT_FALSE(fix.valid);
  EXPECT_FALSE(fix.has_time);
  EXPECT_FALSE(fix.has_position);
  EXPECT_FALSE(fix.has_date);
}

TEST(Vlp16Nmea, RejectsMalformedSentencesByReason) {
  struct Case {
    std::string sentence;
    NmeaError expected;
  };
  std::string flipped = kTextbookRmc;
  flipped[10] = '8';  // one digit of the time changed, checksum kept
  const Case cases[] = {
      {flipped, NmeaError::kChecksumMismatch},
      {"$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6B", NmeaError::kChecksumMismatch},
      {"$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W", NmeaError::kMissingChecksum},
      {"$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6", NmeaError::kBadChecksumDigits},
      {"$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6G", NmeaError::kBadChecksumDigits},
      {"$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A1", NmeaError::kBadChecksumDigits},
      {"GPRMC,123519,A*00", NmeaError::kNoStart},
      {"", NmeaError::kNoStart},
      {std::string("$GPRMC,\x01*00"), NmeaError::kBadCharacter},
      {withChecksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"), NmeaError::kNotRmc},
      {withChecksum("GPRMC,123519,A,4807.038,N"), NmeaError::kTooFewFields},
      {withChecksum("GPRMC,126519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"), NmeaError::kBadTime},
      {withChecksum("GPRMC,12351,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"), NmeaError::kBadTime},
      {withChecksum("GPRMC,123519,X,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"), NmeaError::kBadStatus},
      {withChecksum("GPRMC,123519,A,4867.038,N,01131.000,E,022.4,084.4,230394,003.1,W"), NmeaError::kBadLatitude},
      {withChecksum("GPRMC,123519,A,4807.038,Q,01131.000,E,022.4,084.4,230394,003.1,W"), NmeaError::kBadLatitude},
      {withChecksum("GPRMC,123519,A,9107.038,N,01131.000,E,022.4,084.4,230394,003.1,W"), NmeaError::kBadLatitude},
      {withChecksum("GPRMC,123519,A,4807.038,N,,,022.4,084.4,230394,003.1,W"), NmeaError::kBadLongitude},
      {withChecksum("GPRMC,123519,A,4807.038,N,18131.000,E,022.4,084.4,230394,003.1,W"), NmeaError::kBadLongitude},
      {withChecksum("GPRMC,123519,A,4807.038,N,01131.000,E,-22.4,084.4,230394,003.1,W"), NmeaError::kBadSpeed},
      {withChecksum("GPRMC,123519,A,4807.038,N,01131.000,E,nan,084.4,230394,003.1,W"), NmeaError::kBadSpeed},
      {withChecksum("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,1e3,230394,003.1,W"), NmeaError::kBadCourse},
      {withChecksum("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,231394,003.1,W"), NmeaError::kBadDate},
      {withChecksum("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,2303945,003.1,W"), NmeaError::kBadDate},
  };
  for (const Case& c : cases) {
    RmcFix fix;
    EXPECT_EQ(parseRmc(c.sentence, fix), c.expected) << c.sentence << " -> " << toString(parseRmc(c.sentence, fix));
  }
}

TEST(Vlp16Position, DecodesTimestampPpsAndRmc) {
  PositionDecoder decoder;
  PositionPacket packet;
  const auto bytes = positionPacket(std::string(kTextbookRmc) + "\r\n", 2666163099u, 2);
  ASSERT_EQ(decoder.decode(bytes, packet), PositionError::kNone);
  EXPECT_EQ(packet.timestamp_us, 2666163099u);
  EXPECT_EQ(packet.pps_status, PpsStatus::kLocked);
  EXPECT_TRUE(packet.has_nmea);
  ASSERT_TRUE(packet.has_rmc);
  EXPECT_NEAR(packet.rmc.latitude_deg, 48.1173, 1e-4);
  EXPECT_EQ(decoder.counters().accepted, 1u);
}

TEST(Vlp16Position, NoGpsAttachedIsAcceptedWithoutNmea) {
  PositionDecoder decoder;
  PositionPacket packet;
  ASSERT_EQ(decoder.decode(positionPacket("", 5, 0), packet), PositionError::kNone);
  EXPECT_FALSE(packet.has_nmea);
  EXPECT_FALSE(packet.has_rmc);
  EXPECT_EQ(packet.pps_status, PpsStatus::kAbsent);
  EXPECT_EQ(decoder.counters().no_nmea, 1u);
}

TEST(Vlp16Position, OtherSentenceIsCountedNotRejected) {
  PositionDecoder decoder;
  PositionPacket packet;
  const auto bytes = positionPacket(withChecksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"));
  ASSERT_EQ(decoder.decode(bytes, packet), PositionError::kNone);
  EXPECT_TRUE(packet.has_nmea);
  EXPECT_FALSE(packet.has_rmc);
  EXPECT_EQ(decoder.counters().not_rmc, 1u);
}

TEST(Vlp16Position, RejectsMalformedPacketsAndCountsReasons) {
  PositionDecoder decoder;
  PositionPacket packet;
  std::string bad_checksum = kTextbookRmc;
  bad_checksum.back() = 'B';
  EXPECT_EQ(decoder.decode(positionPacket(bad_checksum), packet), PositionError::kBadNmea);
  EXPECT_EQ(decoder.lastNmeaError(), NmeaError::kChecksumMismatch);
  EXPECT_EQ(decoder.decode(positionPacket("garbage"), packet), PositionError::kBadNmea);
  EXPECT_EQ(decoder.lastNmeaError(), NmeaError::kNoStart);
  auto short_packet = positionPacket(kTextbookRmc);
  short_packet.resize(511);
  EXPECT_EQ(decoder.decode(short_packet, packet), PositionError::kWrongSize);
  EXPECT_EQ(decoder.decode(std::vector<std::uint8_t>(1206, 0), packet), PositionError::kWrongSize);
  EXPECT_EQ(decoder.decode(positionPacket(kTextbookRmc, 3'600'000'000u), packet), PositionError::kTimestampOutOfRange);
  EXPECT_EQ(decoder.decode(positionPacket(kTextbookRmc, 1, 4), packet), PositionError::kBadPpsStatus);
  // An NMEA field filled to the end of the packet without a terminator is still bounded.
  auto unterminated = positionPacket(std::string(kNmeaMaxBytes, 'A'));
  unterminated[kNmeaOffset] = '$';
  EXPECT_EQ(decoder.decode(unterminated, packet), PositionError::kBadNmea);
  EXPECT_EQ(decoder.lastNmeaError(), NmeaError::kMissingChecksum);

  const PositionCounters& c = decoder.counters();
  EXPECT_EQ(c.accepted, 0u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(PositionError::kBadNmea)], 3u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(PositionError::kWrongSize)], 2u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(PositionError::kTimestampOutOfRange)], 1u);
  EXPECT_EQ(c.rejected[static_cast<std::size_t>(PositionError::kBadPpsStatus)], 1u);
  EXPECT_EQ(c.nmea_rejected[static_cast<std::size_t>(NmeaError::kChecksumMismatch)], 1u);
  EXPECT_EQ(c.nmea_rejected[static_cast<std::size_t>(NmeaError::kNoStart)], 1u);
  EXPECT_EQ(c.nmea_rejected[static_cast<std::size_t>(NmeaError::kMissingChecksum)], 1u);
  EXPECT_EQ(c.rejectedTotal(), 7u);
}

}  // namespace
}  // namespace gatsbi::vlp16
