#include "tools/log/log_csv.hpp"

#include <array>
#include <charconv>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/log/flight_log.hpp"

namespace gatsbi::tools {
namespace {

constexpr std::string_view kUsage = "usage: gatsbi-log FILE [--csv DIR]\n";
constexpr std::size_t kMaxDamageLines = 10;  // on stderr; damage.csv has them all

void appendCsvField(std::string& line, std::string_view text) {
  const bool quote = text.find_first_of(",\"\r\n") != std::string_view::npos;
  if (!quote) {
    line.append(text);
    return;
  }
  line.push_back('"');
  for (const char c : text) {
    if (c == '"') line.push_back('"');
    line.push_back(c);
  }
  line.push_back('"');
}

template <class T>
void appendNumber(std::string& line, T value) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  line.append(buf.data(), r.ptr);
}

void appendHex(std::string& line, std::span<const std::uint8_t> bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  for (const std::uint8_t b : bytes) {
    line.push_back(kDigits[b >> 4]);
    line.push_back(kDigits[b & 0xFu]);
  }
}

void appendValue(std::string& line, const log::FieldValue& v) {
  switch (v.kind) {
    case log::FieldKind::kUnsigned: appendNumber(line, v.u); break;
    case log::FieldKind::kSigned: appendNumber(line, v.i); break;
    case log::FieldKind::kFloat: appendNumber(line, v.f); break;
    case log::FieldKind::kSeverity: {
      const std::string_view name = log::severityName(static_cast<log::Severity>(v.u));
      if (name.empty()) {
        appendNumber(line, v.u);
      } else {
        line.append(name);
      }
      break;
    }
    case log::FieldKind::kString: appendCsvField(line, v.str); break;
    case log::FieldKind::kBytes: appendHex(line, v.bytes); break;
  }
}

// Appends ",value" for each field of a decoded record.
class CsvRowSink final : public log::FieldSink {
 public:
  explicit CsvRowSink(std::string& line) : line_(line) {}
  void field(std::string_view, const log::FieldValue& value) override {
    line_.push_back(',');
    appendValue(line_, value);
  }

 private:
  std::string& line_;
};

class CsvTable {
 public:
  bool open(const std::filesystem::path& path, std::string_view header) {
    out_.open(path, std::ios::binary | std::ios::trunc);
    if (!out_) return false;
    out_ << header << '\n';
    return static_cast<bool>(out_);
  }
  void row(const std::string& line) { out_ << line << '\n'; }
  bool close() {
    out_.close();
    return !out_.fail();
  }

 private:
  std::ofstream out_;
};

std::string headerRow(const log::RecordSchema& schema) {
  std::string h = "segment,t_us";
  for (const std::string_view c : schema.columns) {
    h.push_back(',');
    h.append(c);
  }
  return h;
}

std::string_view eventName(log::ReadEvent e) {
  return e == log::ReadEvent::kTornTail ? "torn" : "corrupt";
}

std::string countsText(const std::map<std::string, std::uint64_t>& by_type) {
  std::string s;
  for (const auto& [name, n] : by_type) {
    s.append(s.empty() ? " (" : ", ");
    s.append(name);
    s.push_back(' ');
    appendNumber(s, n);
  }
  if (!s.empty()) s.push_back(')');
  return s;
}

std::string headerError(const std::string& log_name, const log::HeaderParse& h) {
  std::string e = log_name + ": ";
  if (h.status == log::HeaderStatus::kUnsupportedVersion) {
    e += "unsupported format version ";
    appendNumber(e, h.found_version);
    e += " (this build reads version ";
    appendNumber(e, log::kFormatVersion);
    e += ")";
  } else {
    e += std::string(log::describe(h.status));
  }
  return e;
}

}  // namespace

LogCsvResult convertLogToCsv(std::span<const std::uint8_t> bytes, const std::string& log_name,
                             const std::filesystem::path& csv_dir) {
  LogCsvResult result;
  log::FlightLogReader reader(bytes);
  if (!reader.ok()) {
    result.error = headerError(log_name, reader.header());
    return result;
  }

  const bool write_csv = !csv_dir.empty();
  const auto schemas = log::recordSchemas();
  std::vector<CsvTable> tables(schemas.size());
  CsvTable headers;
  CsvTable unknown;
  CsvTable damage;
  if (write_csv) {
    std::error_code ec;
    std::filesystem::create_directories(csv_dir, ec);
    if (ec) {
      result.error = "cannot create " + csv_dir.string() + ": " + ec.message();
      return result;
    }
    bool opened = headers.open(csv_dir / "headers.csv", "segment,offset,version,created_us,session_id,build_id") &&
                  unknown.open(csv_dir / "unknown.csv", "segment,t_us,type,payload_bytes,payload_hex,reason") &&
                  damage.open(csv_dir / "damage.csv", "event,offset,bytes,reason");
    for (std::size_t i = 0; opened && i < schemas.size(); ++i) {
      opened = tables[i].open(csv_dir / (std::string(schemas[i].name) + ".csv"), headerRow(schemas[i]));
    }
    if (!opened) {
      result.error = "cannot write CSV files in " + csv_dir.string() + ": " + std::strerror(errno);
      return result;
    }
  }

  std::map<std::string, std::uint64_t> by_type;
  std::uint64_t segment = 0;
  std::string line;
  std::string damage_text;
  std::size_t damage_lines = 0;
  std::size_t tail_torn_bytes = 0;
  auto headerLine = [&](std::size_t offset, const log::LogHeader& h) {
    line.clear();
    appendNumber(line, segment);
    line.push_back(',');
    appendNumber(line, offset);
    line.push_back(',');
    appendNumber(line, h.version);
    line.push_back(',');
    appendNumber(line, h.created_us);
    line.push_back(',');
    appendNumber(line, h.session_id);
    line.push_back(',');
    appendCsvField(line, h.build_id);
    if (write_csv) headers.row(line);
  };
  headerLine(0, reader.header().header);

  for (log::ReadItem item = reader.next(); item.event != log::ReadEvent::kEnd; item = reader.next()) {
    switch (item.event) {
      case log::ReadEvent::kSegment:
        ++segment;
        headerLine(item.offset, item.header);
        break;
      case log::ReadEvent::kCorrupt:
      case log::ReadEvent::kTornTail: {
        line.clear();
        line.append(eventName(item.event));
        line.push_back(',');
        appendNumber(line, item.offset);
        line.push_back(',');
        appendNumber(line, item.bytes);
        line.push_back(',');
        appendCsvField(line, log::describe(item.reason));
        if (write_csv) damage.row(line);
        if (item.event == log::ReadEvent::kTornTail && item.offset + item.bytes == bytes.size()) {
          tail_torn_bytes = item.bytes;
        }
        if (item.event == log::ReadEvent::kCorrupt && damage_lines++ < kMaxDamageLines) {
          damage_text += log_name + ": corrupt at offset " + std::to_string(item.offset) + " (" +
                         std::string(log::describe(item.reason)) + "), skipped " + std::to_string(item.bytes) +
                         " bytes\n";
        }
        break;
      }
      case log::ReadEvent::kRecord: {
        const log::RecordView& r = item.record;
        const log::RecordSchema* schema = log::findSchema(r.type);
        line.clear();
        appendNumber(line, segment);
        line.push_back(',');
        appendNumber(line, r.timestamp_us);
        CsvRowSink sink(line);
        if (schema != nullptr && schema->decode(r.payload, sink)) {
          ++by_type[std::string(schema->name)];
          if (write_csv) tables[static_cast<std::size_t>(schema - schemas.data())].row(line);
          break;
        }
        line.clear();
        appendNumber(line, segment);
        line.push_back(',');
        appendNumber(line, r.timestamp_us);
        line.push_back(',');
        appendNumber(line, r.type);
        line.push_back(',');
        appendNumber(line, r.payload.size());
        line.push_back(',');
        appendHex(line, r.payload);
        line.append(schema == nullptr ? ",unknown type" : ",malformed payload");
        if (schema == nullptr) {
          ++result.unknown_records;
          ++by_type["unknown"];
        } else {
          ++result.malformed_records;
          ++by_type["malformed"];
        }
        if (write_csv) unknown.row(line);
        break;
      }
      case log::ReadEvent::kEnd: break;
    }
  }

  if (write_csv) {
    bool closed = headers.close() & unknown.close() & damage.close();
    for (CsvTable& t : tables) closed = t.close() && closed;
    if (!closed) {
      result.error = "error writing CSV files in " + csv_dir.string();
      return result;
    }
  }

  const log::ReaderStats& s = reader.stats();
  result.stats = s;
  std::string sum = log_name + ": ";
  appendNumber(sum, s.records);
  sum += " records read in ";
  appendNumber(sum, s.segments);
  sum += s.segments == 1 ? " segment" : " segments";
  sum += countsText(by_type);
  if (s.tail_torn) {
    sum += "; tail torn (";
    appendNumber(sum, tail_torn_bytes);
    sum += " bytes at offset ";
    appendNumber(sum, bytes.size() - tail_torn_bytes);
    sum += ")";
  } else {
    sum += "; tail clean";
  }
  if (const std::uint64_t earlier = s.torn_tails - (s.tail_torn ? 1 : 0); earlier > 0) {
    sum += "; ";
    appendNumber(sum, earlier);
    sum += earlier == 1 ? " earlier segment ends torn" : " earlier segments end torn";
  }
  sum += "; ";
  appendNumber(sum, s.corrupt_regions);
  sum += " corrupt regions";
  if (s.corrupt_regions > 0) {
    sum += " (";
    appendNumber(sum, s.corrupt_bytes);
    sum += " bytes skipped, first at offset ";
    appendNumber(sum, s.first_corrupt_offset);
    sum += ")";
  }
  result.summary = sum;
  result.warnings = damage_text;
  result.exit_code = s.corrupt_regions > 0 ? kExitDamaged : kExitClean;
  return result;
}

int runGatsbiLog(int argc, const char* const* argv, std::FILE* out, std::FILE* err) {
  std::string file;
  std::string csv_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--csv" && i + 1 < argc) {
      csv_dir = argv[++i];
    } else if (a == "--help" || a == "-h") {
      std::fputs(kUsage.data(), out);
      return kExitClean;
    } else if (!a.starts_with("--") && file.empty()) {
      file = a;
    } else {
      std::fprintf(err, "gatsbi-log: unexpected argument '%s'\n%s", argv[i], kUsage.data());
      return kExitUnreadable;
    }
  }
  if (file.empty()) {
    std::fputs(kUsage.data(), err);
    return kExitUnreadable;
  }
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    std::fprintf(err, "gatsbi-log: %s: is a directory\n", file.c_str());
    return kExitUnreadable;
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::fprintf(err, "gatsbi-log: cannot open %s: %s\n", file.c_str(), std::strerror(errno));
    return kExitUnreadable;
  }
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    std::fprintf(err, "gatsbi-log: error reading %s\n", file.c_str());
    return kExitUnreadable;
  }
  const LogCsvResult r = convertLogToCsv(bytes, file, csv_dir);
  if (r.exit_code == kExitUnreadable) {
    std::fprintf(err, "gatsbi-log: %s\n", r.error.c_str());
    return r.exit_code;
  }
  std::fputs(r.warnings.c_str(), err);
  std::fprintf(out, "%s\n", r.summary.c_str());
  return r.exit_code;
}

}  // namespace gatsbi::tools
