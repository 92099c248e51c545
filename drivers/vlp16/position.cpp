#include "drivers/vlp16/position.hpp"

#include "drivers/vlp16/bytes.hpp"
#include "drivers/vlp16/decoder.hpp"

namespace gatsbi::vlp16 {
namespace {
constexpr double kKnotToMps = 1852.0 / 3600.0;

bool isDigit(char c) { return c >= '0' && c <= '9'; }

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Unsigned decimal "ddd[.ddd]"; no sign, exponent, inf or nan (from_chars would take those).
bool parseDecimal(std::string_view s, double& out) {
  if (s.empty()) return false;
  double value = 0;
  double scale = 1;
  bool seen_point = false;
  bool seen_digit = false;
  for (char c : s) {
    if (c == '.') {
      if (seen_point) return false;
      seen_point = true;
    } else if (isDigit(c)) {
      seen_digit = true;
      if (seen_point) {
        scale /= 10.0;
        value += (c - '0') * scale;
      } else {
        value = value * 10.0 + (c - '0');
      }
    } else {
      return false;
    }
  }
  if (!seen_digit) return false;
  out = value;
  return true;
}

bool parseTwoDigits(std::string_view s, std::size_t at, int& out) {
  if (at + 2 > s.size() || !isDigit(s[at]) || !isDigit(s[at + 1])) return false;
  out = (s[at] - '0') * 10 + (s[at + 1] - '0');
  return true;
}

// ddmm.mmmm (latitude, 2 degree digits) or dddmm.mmmm (longitude, 3).
bool parseAngle(std::string_view value, std::string_view hemisphere, std::size_t degree_digits, char positive,
                char negative, double max_deg, double& out_deg) {
  if (value.size() < degree_digits + 2 || hemisphere.size() != 1) return false;
  double degrees = 0;
  for (std::size_t i = 0; i < degree_digits; ++i) {
    if (!isDigit(value[i])) return false;
    degrees = degrees * 10 + (value[i] - '0');
  }
  if (!isDigit(value[degree_digits])) return false;  // minutes need their integer digits
  double minutes = 0;
  if (!parseDecimal(value.substr(degree_digits), minutes) || minutes >= 60.0) return false;
  const double total = degrees + minutes / 60.0;
  if (total > max_deg) return false;
  if (hemisphere[0] == positive) {
    out_deg = total;
  } else if (hemisphere[0] == negative) {
    out_deg = -total;
  } else {
    return false;
  }
  return true;
}

bool parseTime(std::string_view s, RmcFix& out) {
  int hh = 0, mm = 0, ss = 0;
  if (s.size() < 6 || !parseTwoDigits(s, 0, hh) || !parseTwoDigits(s, 2, mm) || !parseTwoDigits(s, 4, ss)) return false;
  double fraction = 0;
  if (s.size() > 6) {
    if (s[6] != '.' || !parseDecimal(s.substr(6), fraction)) return false;
  }
  if (hh > 23 || mm > 59 || ss > 60) return false;  // 60: leap second
  out.has_time = true;
  out.hour = static_cast<std::uint8_t>(hh);
  out.minute = static_cast<std::uint8_t>(mm);
  out.second = ss + fraction;
  return true;
}

bool parseDate(std::string_view s, RmcFix& out) {
  int dd = 0, mo = 0, yy = 0;
  if (s.size() != 6 || !parseTwoDigits(s, 0, dd) || !parseTwoDigits(s, 2, mo) || !parseTwoDigits(s, 4, yy)) return false;
  if (dd < 1 || dd > 31 || mo < 1 || mo > 12) return false;
  out.has_date = true;
  out.day = static_cast<std::uint8_t>(dd);
  out.month = static_cast<std::uint8_t>(mo);
  out.year = static_cast<std::uint16_t>(2000 + yy);
  return true;
}
}  // namespace

const char* toString(NmeaError error) {
  switch (error) {
    case NmeaError::kNone: return "none";
    case NmeaError::kNoStart: return "no_start";
    case NmeaError::kBadCharacter: return "bad_character";
    case NmeaError::kMissingChecksum: return "missing_checksum";
    case NmeaError::kBadChecksumDigits: return "bad_checksum_digits";
    case NmeaError::kChecksumMismatch: return "checksum_mismatch";
    case NmeaError::kNotRmc: return "not_rmc";
    case NmeaError::kTooFewFields: return "too_few_fields";
    case NmeaError::kBadTime: return "bad_time";
    case NmeaError::kBadStatus: return "bad_status";
    case NmeaError::kBadLatitude: return "bad_latitude";
    case NmeaError::kBadLongitude: return "bad_longitude";
    case NmeaError::kBadSpeed: return "bad_speed";
    case NmeaError::kBadCourse: return "bad_course";
    case NmeaError::kBadDate: return "bad_date";
  }
  return "unknown";
}

const char* toString(PositionError error) {
  switch (error) {
    case PositionError::kNone: return "none";
    case PositionError::kWrongSize: return "wrong_size";
    case PositionError::kTimestampOutOfRange: return "timestamp_out_of_range";
    case PositionError::kBadPpsStatus: return "bad_pps_status";
    case PositionError::kBadNmea: return "bad_nmea";
  }
  return "unknown";
}

NmeaError parseRmc(std::string_view sentence, RmcFix& out) {
  out = RmcFix{};
  while (!sentence.empty() && (sentence.back() == '\n' || sentence.back() == '\r')) sentence.remove_suffix(1);
  if (sentence.empty() || sentence[0] != '$') return NmeaError::kNoStart;
  for (char c : sentence) {
    if (c < 0x20 || c > 0x7e) return NmeaError::kBadCharacter;
  }
  const std::size_t star = sentence.find('*');
  if (star == std::string_view::npos) return NmeaError::kMissingChecksum;
  if (sentence.size() != star + 3) return NmeaError::kBadChecksumDigits;
  const int hi = hexValue(sentence[star + 1]);
  const int lo = hexValue(sentence[star + 2]);
  if (hi < 0 || lo < 0) return NmeaError::kBadChecksumDigits;
  unsigned sum = 0;
  for (std::size_t i = 1; i < star; ++i) sum ^= static_cast<unsigned char>(sentence[i]);
  if (sum != static_cast<unsigned>(hi * 16 + lo)) return NmeaError::kChecksumMismatch;

  // Split "$TTRMC,f1,...,fn" into at most kNmeaMaxFields views (field 0 is the address).
  const std::string_view body = sentence.substr(1, star - 1);
  std::array<std::string_view, kNmeaMaxFields> f{};
  std::size_t count = 0;
  std::size_t begin = 0;
  while (count < kNmeaMaxFields) {
    const std::size_t comma = body.find(',', begin);
    f[count++] = body.substr(begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin);
    if (comma == std::string_view::npos) break;
    begin = comma + 1;
  }
  if (f[0].size() != 5 || f[0].substr(2) != "RMC") return NmeaError::kNotRmc;
  out.talker = {f[0][0], f[0][1]};
  if (count < 12) return NmeaError::kTooFewFields;  // NMEA 2.0 has 11 data fields; 2.3 adds mode

  if (!f[1].empty() && !parseTime(f[1], out)) return NmeaError::kBadTime;
  if (f[2] == "A") {
    out.valid = true;
  } else if (f[2] != "V") {
    return NmeaError::kBadStatus;
  }
  const bool has_lat = !f[3].empty() || !f[4].empty();
  const bool has_lon = !f[5].empty() || !f[6].empty();
  if (has_lat != has_lon) return has_lat ? NmeaError::kBadLongitude : NmeaError::kBadLatitude;
  if (has_lat) {
    if (!parseAngle(f[3], f[4], 2, 'N', 'S', 90.0, out.latitude_deg)) return NmeaError::kBadLatitude;
    if (!parseAngle(f[5], f[6], 3, 'E', 'W', 180.0, out.longitude_deg)) return NmeaError::kBadLongitude;
    out.has_position = true;
  }
  if (!f[7].empty()) {
    double knots = 0;
    if (!parseDecimal(f[7], knots)) return NmeaError::kBadSpeed;
    out.has_speed = true;
    out.speed_mps = knots * kKnotToMps;
  }
  if (!f[8].empty()) {
    if (!parseDecimal(f[8], out.course_deg) || out.course_deg > 360.0) return NmeaError::kBadCourse;
    out.has_course = true;
  }
  if (!f[9].empty() && !parseDate(f[9], out)) return NmeaError::kBadDate;
  // f[10], f[11]: magnetic variation, not used.
  if (count > 12 && f[12].size() == 1) out.mode = f[12][0];
  return NmeaError::kNone;
}

std::uint64_t PositionCounters::rejectedTotal() const {
  std::uint64_t total = 0;
  for (std::uint64_t n : rejected) total += n;
  return total;
}

PositionError PositionDecoder::reject(PositionError error) {
  ++counters_.rejected[static_cast<std::size_t>(error)];
  return error;
}

PositionError PositionDecoder::decode(std::span<const std::uint8_t> bytes, PositionPacket& out) {
  out = PositionPacket{};
  last_nmea_error_ = NmeaError::kNone;
  if (bytes.size() != kPositionPacketBytes) return reject(PositionError::kWrongSize);
  out.timestamp_us = bytes::le32(bytes.data() + kPositionTimestampOffset);
  if (out.timestamp_us >= kMicrosecondsPerHour) return reject(PositionError::kTimestampOutOfRange);
  const std::uint8_t pps = bytes[kPpsStatusOffset];
  if (pps > static_cast<std::uint8_t>(PpsStatus::kError)) return reject(PositionError::kBadPpsStatus);
  out.pps_status = static_cast<PpsStatus>(pps);

  const auto* nmea = reinterpret_cast<const char*>(bytes.data() + kNmeaOffset);
  std::size_t length = 0;
  while (length < kNmeaMaxBytes && nmea[length] != '\0') ++length;
  if (length == 0) {
    ++counters_.no_nmea;
    ++counters_.accepted;
    return PositionError::kNone;
  }
  // The field may carry one sentence followed by CR LF; anything after the line end is padding.
  std::string_view sentence(nmea, length);
  const std::size_t line_end = sentence.find_first_of("\r\n");
  if (line_end != std::string_view::npos) sentence = sentence.substr(0, line_end);
  out.has_nmea = true;
  const NmeaError nmea_error = parseRmc(sentence, out.rmc);
  if (nmea_error == NmeaError::kNotRmc) {
    out.rmc = RmcFix{};
    ++counters_.not_rmc;
    ++counters_.accepted;
    return PositionError::kNone;
  }
  if (nmea_error != NmeaError::kNone) {
    last_nmea_error_ = nmea_error;
    ++counters_.nmea_rejected[static_cast<std::size_t>(nmea_error)];
    return reject(PositionError::kBadNmea);
  }
  out.has_rmc = true;
  ++counters_.accepted;
  return PositionError::kNone;
}

}  // namespace gatsbi::vlp16
