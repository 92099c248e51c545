#pragma once
// VLP-16 position packet (UDP payload, 512 bytes, port 8308 by default) and the NMEA $--RMC
// sentence it forwards from the GPS receiver. Bytes in, values out; no allocation.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace gatsbi::vlp16 {

inline constexpr std::size_t kPositionPacketBytes = 512;
inline constexpr std::size_t kPositionTimestampOffset = 198;  // uint32 LE, µs past the hour
inline constexpr std::size_t kPpsStatusOffset = 202;
inline constexpr std::size_t kNmeaOffset = 206;  // NUL-padded sentence to the end of the packet
inline constexpr std::size_t kNmeaMaxBytes = kPositionPacketBytes - kNmeaOffset;
inline constexpr std::size_t kNmeaMaxFields = 20;

enum class PpsStatus : std::uint8_t { kAbsent = 0, kSynchronizing = 1, kLocked = 2, kError = 3 };

// Why an NMEA sentence was rejected. Values index PositionCounters::nmea_rejected.
enum class NmeaError : std::uint8_t {
  kNone = 0,
  kNoStart,           // does not begin with '$'
  kBadCharacter,      // non-printable byte inside the sentence
  kMissingChecksum,   // no "*hh" before the end
  kBadChecksumDigits, // "*" not followed by two hex digits (and nothing else)
  kChecksumMismatch,  // XOR of the bytes between '$' and '*' differs
  kNotRmc,            // valid sentence of another type (counted, not an error for the packet)
  kTooFewFields,
  kBadTime,
  kBadStatus,
  kBadLatitude,
  kBadLongitude,
  kBadSpeed,
  kBadCourse,
  kBadDate,
};
inline constexpr std::size_t kNmeaErrorCount = 15;
const char* toString(NmeaError error);

// Fields of $GPRMC / $GNRMC. Empty optional fields leave their has_ flag false.
struct RmcFix {
  std::array<char, 2> talker{};  // "GP", "GN", ...
  bool valid = false;            // status 'A'; 'V' means the receiver says "do not use"
  bool has_time = false;         // receivers without a fix may send an empty time field
  std::uint8_t hour = 0, minute = 0;
  double second = 0;
  bool has_date = false;
  std::uint16_t year = 0;  // 2000 + yy
  std::uint8_t month = 0, day = 0;
  bool has_position = false;
  double latitude_deg = 0;   // north positive
  double longitude_deg = 0;  // east positive
  bool has_speed = false;
  double speed_mps = 0;
  bool has_course = false;
  double course_deg = 0;  // true, clockwise from north
  char mode = '\0';       // NMEA 2.3 mode indicator (A, D, E, N, ...), '\0' if absent
};

// Parses one sentence, with or without the trailing CR LF.
NmeaError parseRmc(std::string_view sentence, RmcFix& out);

// Why a position packet was rejected. Values index PositionCounters::rejected.
enum class PositionError : std::uint8_t {
  kNone = 0,
  kWrongSize,
  kTimestampOutOfRange,
  kBadPpsStatus,
  kBadNmea,  // see PositionCounters::nmea_rejected for the reason
};
inline constexpr std::size_t kPositionErrorCount = 5;
const char* toString(PositionError error);

struct PositionPacket {
  std::uint32_t timestamp_us = 0;
  PpsStatus pps_status = PpsStatus::kAbsent;
  bool has_nmea = false;  // false: the sensor has no GPS attached (NMEA field empty)
  bool has_rmc = false;   // false with has_nmea: a valid sentence that is not RMC
  RmcFix rmc;
};

struct PositionCounters {
  std::uint64_t accepted = 0;
  std::array<std::uint64_t, kPositionErrorCount> rejected{};
  std::array<std::uint64_t, kNmeaErrorCount> nmea_rejected{};
  std::uint64_t no_nmea = 0;
  std::uint64_t not_rmc = 0;
  std::uint64_t rejectedTotal() const;
};

class PositionDecoder {
 public:
  PositionError decode(std::span<const std::uint8_t> bytes, PositionPacket& out);
  const PositionCounters& counters() const { return counters_; }
  NmeaError lastNmeaError() const { return last_nmea_error_; }
  void resetCounters() { counters_ = {}; }

 private:
  PositionError reject(PositionError error);
  PositionCounters counters_;
  NmeaError last_nmea_error_ = NmeaError::kNone;
};

}  // namespace gatsbi::vlp16
