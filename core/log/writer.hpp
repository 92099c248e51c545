#pragma once
// FlightLogWriter: records go into a buffer the owner hands over at construction; flush() appends
// what is buffered to Storage and makes it durable. A scheduler task calls flush() at a fixed rate
// (log.flush_rate_hz), so a power cut loses at most one flush period of records.
//
// Memory: the buffer is the only memory; nothing is allocated, ever. When the buffer cannot take a
// record, the record is rejected and counted (records_dropped); buffered data is never discarded.
// If Storage fails, the buffered bytes stay and the next flush() tries again.
// Not thread-safe: one owner (the executive's log task) writes and flushes.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "core/exec/clock.hpp"
#include "core/exec/io.hpp"
#include "core/log/format.hpp"
#include "core/log/records.hpp"

namespace gatsbi::log {

struct WriterCounters {
  std::uint64_t records_written = 0;  // accepted into the buffer
  std::uint64_t bytes_written = 0;    // accepted into the buffer, framing and header included
  std::uint64_t records_dropped = 0;  // rejected: buffer full, payload too long, or no header fits
  std::uint64_t bytes_dropped = 0;    // framed size of the rejected records, when known
  std::uint64_t flushes = 0;          // flush() calls that appended and synced everything buffered
  std::uint64_t storage_errors = 0;   // failed Storage::append or Storage::flush calls
  std::uint64_t bytes_flushed = 0;    // handed to Storage::append successfully
  std::size_t high_water_bytes = 0;   // most bytes ever buffered at once
};

class FlightLogWriter {
 public:
  // The header of a new segment goes into the buffer first, so the first flush() writes it.
  // buffer must outlive the writer; it needs at least headerBytes(info) bytes (see ok()).
  FlightLogWriter(exec::Storage& storage, std::span<std::uint8_t> buffer, const LogHeaderInfo& info);
  FlightLogWriter(const FlightLogWriter&) = delete;
  FlightLogWriter& operator=(const FlightLogWriter&) = delete;

  // False when the buffer could not even hold the header; every record is then dropped.
  bool ok() const { return ok_; }

  // Buffers one record with a raw type and payload. False (and counted as dropped) if it does not fit.
  bool append(std::uint16_t type, exec::TimeUs timestamp_us, std::span<const std::uint8_t> payload);
  bool append(RecordType type, exec::TimeUs timestamp_us, std::span<const std::uint8_t> payload) {
    return append(static_cast<std::uint16_t>(type), timestamp_us, payload);
  }

  // Buffers one typed record, encoding it straight into the buffer.
  template <class R>
  bool write(exec::TimeUs timestamp_us, const R& record) {
    const std::span<std::uint8_t> space = payloadSpace();
    const auto payload_bytes = encodePayload(record, space);
    if (!payload_bytes) return reject(recordBytes(payloadBytes(record)));
    return commit(static_cast<std::uint16_t>(R::kType), timestamp_us, *payload_bytes);
  }

  bool writeText(exec::TimeUs timestamp_us, Severity severity, std::string_view message) {
    return write(timestamp_us, TextRecord{severity, message});
  }

  // Buffers the configuration text as ConfigRecord parts of at most kConfigPartBytes each; all
  // parts or none. Returns the number of parts buffered (0 when dropped).
  std::size_t writeConfig(exec::TimeUs timestamp_us, std::string_view text);
  static constexpr std::size_t kConfigPartBytes = 16 * 1024;

  // Appends everything buffered to Storage, then Storage::flush(). On failure the bytes stay
  // buffered for the next call and the status is returned (and counted).
  exec::IoStatus flush();

  const WriterCounters& counters() const { return counters_; }
  std::size_t pendingBytes() const { return used_; }
  std::size_t capacityBytes() const { return buffer_.size(); }

  // A buffer size for a peak log rate and a flush rate: two flush periods of data (one late flush
  // is absorbed) plus room for the header and one largest record.
  static constexpr std::size_t bufferBytesFor(std::size_t peak_bytes_per_s, std::size_t flush_rate_hz) {
    const std::size_t per_flush = flush_rate_hz == 0 ? peak_bytes_per_s : (peak_bytes_per_s + flush_rate_hz - 1) / flush_rate_hz;
    return 2 * per_flush + kMaxHeaderBytes + kMaxRecordBytes;
  }

 private:
  std::span<std::uint8_t> payloadSpace();
  bool commit(std::uint16_t type, exec::TimeUs timestamp_us, std::size_t payload_bytes);
  bool reject(std::size_t framed_bytes);

  exec::Storage& storage_;
  std::span<std::uint8_t> buffer_;
  std::size_t used_ = 0;
  bool storage_dirty_ = false;  // appended since the last successful Storage::flush
  bool ok_ = false;
  WriterCounters counters_;
};

}  // namespace gatsbi::log
