#include "core/log/writer.hpp"

#include <algorithm>

namespace gatsbi::log {

FlightLogWriter::FlightLogWriter(exec::Storage& storage, std::span<std::uint8_t> buffer, const LogHeaderInfo& info)
    : storage_(storage), buffer_(buffer) {
  if (const auto header = encodeHeader(info, buffer_)) {
    used_ = *header;
    ok_ = true;
    counters_.bytes_written += *header;
    counters_.high_water_bytes = used_;
  }
}

std::span<std::uint8_t> FlightLogWriter::payloadSpace() {
  const std::size_t free_bytes = buffer_.size() - used_;
  if (!ok_ || free_bytes <= kRecordOverheadBytes) return {};
  const std::size_t payload_max = std::min(free_bytes - kRecordOverheadBytes, kMaxPayloadBytes);
  return buffer_.subspan(used_ + kRecordHeadBytes, payload_max);
}

bool FlightLogWriter::reject(std::size_t framed_bytes) {
  ++counters_.records_dropped;
  counters_.bytes_dropped += framed_bytes;
  return false;
}

bool FlightLogWriter::commit(std::uint16_t type, exec::TimeUs timestamp_us, std::size_t payload_bytes) {
  const auto framed = frameRecord(buffer_.subspan(used_), type, timestamp_us, payload_bytes);
  if (!framed) return reject(recordBytes(payload_bytes));
  used_ += *framed;
  ++counters_.records_written;
  counters_.bytes_written += *framed;
  counters_.high_water_bytes = std::max(counters_.high_water_bytes, used_);
  return true;
}

bool FlightLogWriter::append(std::uint16_t type, exec::TimeUs timestamp_us, std::span<const std::uint8_t> payload) {
  const std::span<std::uint8_t> space = payloadSpace();
  if (payload.size() > space.size()) return reject(recordBytes(payload.size()));
  std::copy(payload.begin(), payload.end(), space.begin());
  return commit(type, timestamp_us, payload.size());
}

std::size_t FlightLogWriter::writeConfig(exec::TimeUs timestamp_us, std::string_view text) {
  const std::size_t parts = std::max<std::size_t>(1, (text.size() + kConfigPartBytes - 1) / kConfigPartBytes);
  // Each part: part u16, parts u16, length u16, text.
  const std::size_t needed = text.size() + parts * (6 + kRecordOverheadBytes);
  if (!ok_ || parts > 0xFFFF || buffer_.size() - used_ < needed) {
    counters_.records_dropped += parts;
    counters_.bytes_dropped += needed;
    return 0;
  }
  for (std::size_t i = 0; i < parts; ++i) {
    const ConfigRecord part{static_cast<std::uint16_t>(i), static_cast<std::uint16_t>(parts),
                            text.substr(i * kConfigPartBytes, kConfigPartBytes)};
    if (!write(timestamp_us, part)) return i;  // cannot happen: the space was checked above
  }
  return parts;
}

exec::IoStatus FlightLogWriter::flush() {
  if (used_ > 0) {
    const exec::IoResult r = storage_.append(std::span<const std::uint8_t>(buffer_.data(), used_));
    if (r.status != exec::IoStatus::kOk) {
      ++counters_.storage_errors;
      return r.status;
    }
    counters_.bytes_flushed += used_;
    used_ = 0;
    storage_dirty_ = true;
  }
  if (storage_dirty_) {
    const exec::IoStatus s = storage_.flush();
    if (s != exec::IoStatus::kOk) {
      ++counters_.storage_errors;
      return s;
    }
    storage_dirty_ = false;
  }
  ++counters_.flushes;
  return exec::IoStatus::kOk;
}

}  // namespace gatsbi::log
