#pragma once
// Helpers shared by the flight-log tests: a Storage in memory with injectable failures, and a
// builder for logs with known record boundaries.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/exec/io.hpp"
#include "core/log/flight_log.hpp"

namespace gatsbi::log::test {

class MemoryStorage final : public exec::Storage {
 public:
  exec::IoResult append(std::span<const std::uint8_t> b) override {
    ++append_calls;
    if (fail_appends > 0) {
      --fail_appends;
      return {fail_status, 0};
    }
    bytes.insert(bytes.end(), b.begin(), b.end());
    return {exec::IoStatus::kOk, b.size()};
  }
  exec::IoStatus flush() override {
    ++flush_calls;
    if (fail_flushes > 0) {
      --fail_flushes;
      return exec::IoStatus::kError;
    }
    durable_bytes = bytes.size();
    return exec::IoStatus::kOk;
  }

  std::vector<std::uint8_t> bytes;
  std::size_t durable_bytes = 0;
  int fail_appends = 0;
  int fail_flushes = 0;
  exec::IoStatus fail_status = exec::IoStatus::kError;
  int append_calls = 0;
  int flush_calls = 0;
};

// A log of text records with messages of varying length; offsets[i] is where record i starts,
// and offsets.back() the end of the last record.
struct BuiltLog {
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> offsets;
  std::vector<std::string> messages;
  std::size_t header_bytes = 0;
};

inline std::string messageFor(int i) {
  std::string m = "record " + std::to_string(i) + " ";
  m.append(static_cast<std::size_t>((i * 7) % 23), static_cast<char>('a' + i % 26));
  return m;
}

inline BuiltLog buildLog(int records, std::string_view build_id = "test-build", std::uint32_t session = 7) {
  MemoryStorage storage;
  std::vector<std::uint8_t> buffer(64 * 1024);
  FlightLogWriter writer(storage, buffer, LogHeaderInfo{build_id, 1000, session});
  BuiltLog log;
  log.header_bytes = writer.pendingBytes();
  std::size_t offset = log.header_bytes;
  for (int i = 0; i < records; ++i) {
    log.offsets.push_back(offset);
    log.messages.push_back(messageFor(i));
    const std::size_t before = writer.pendingBytes();
    writer.writeText(1000 + i, Severity::kInfo, log.messages.back());
    offset += writer.pendingBytes() - before;
  }
  log.offsets.push_back(offset);
  writer.flush();
  log.bytes = storage.bytes;
  return log;
}

inline std::span<const std::uint8_t> asSpan(const std::vector<std::uint8_t>& v) { return {v.data(), v.size()}; }

// Every item the reader produces, up to and including kEnd.
inline std::vector<ReadItem> readAll(std::span<const std::uint8_t> bytes) {
  FlightLogReader reader(bytes);
  std::vector<ReadItem> items;
  for (std::size_t guard = 0; guard <= bytes.size() + 1; ++guard) {
    items.push_back(reader.next());
    if (items.back().event == ReadEvent::kEnd) break;
  }
  return items;
}

}  // namespace gatsbi::log::test
