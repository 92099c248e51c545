#include "core/log/format.hpp"

#include <algorithm>
#include <cstring>

#include "core/log/codec.hpp"
#include "core/log/crc32.hpp"

namespace gatsbi::log {

std::string_view describe(HeaderStatus status) {
  switch (status) {
    case HeaderStatus::kOk: return "ok";
    case HeaderStatus::kEmpty: return "empty file (no header)";
    case HeaderStatus::kTruncated: return "file ends inside the header";
    case HeaderStatus::kBadMagic: return "not a GATSBI flight log (bad magic)";
    case HeaderStatus::kUnsupportedVersion: return "unsupported format version";
    case HeaderStatus::kBadLength: return "header length out of range";
    case HeaderStatus::kBadCrc: return "header checksum mismatch";
  }
  return "unknown header status";
}

std::string_view describe(FrameStatus status) {
  switch (status) {
    case FrameStatus::kOk: return "ok";
    case FrameStatus::kIncomplete: return "incomplete record";
    case FrameStatus::kBadSync: return "no sync word";
    case FrameStatus::kBadLength: return "payload length out of range";
    case FrameStatus::kBadCrc: return "record checksum mismatch";
    case FrameStatus::kBadHeader: return "invalid segment header";
  }
  return "unknown frame status";
}

std::size_t headerBytes(const LogHeaderInfo& info) {
  return kMinHeaderBytes + std::min(info.build_id.size(), kMaxBuildIdBytes);
}

std::optional<std::size_t> encodeHeader(const LogHeaderInfo& info, std::span<std::uint8_t> out) {
  const std::size_t total = headerBytes(info);
  if (out.size() < total) return std::nullopt;
  const std::string_view build_id = info.build_id.substr(0, std::min(info.build_id.size(), kMaxBuildIdBytes));
  ByteWriter w(out.first(total));
  w.putBytes(kMagic);
  w.putInt<std::uint16_t>(kFormatVersion);
  w.putInt<std::uint16_t>(static_cast<std::uint16_t>(total));
  w.putInt<std::int64_t>(info.created_us);
  w.putInt<std::uint32_t>(info.session_id);
  w.putInt<std::uint16_t>(static_cast<std::uint16_t>(build_id.size()));
  w.putChars(build_id);
  w.putInt<std::uint32_t>(crc32(out.first(total - kHeaderCrcBytes)));
  if (!w.ok() || w.size() != total) return std::nullopt;
  return total;
}

bool startsWithMagic(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= kMagic.size() && std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) == 0;
}

HeaderParse parseHeader(std::span<const std::uint8_t> bytes) {
  HeaderParse result;
  if (bytes.empty()) {
    result.status = HeaderStatus::kEmpty;
    return result;
  }
  const std::size_t magic_seen = std::min(bytes.size(), kMagic.size());
  if (std::memcmp(bytes.data(), kMagic.data(), magic_seen) != 0) {
    result.status = HeaderStatus::kBadMagic;
    return result;
  }
  if (bytes.size() < 10) {
    result.status = HeaderStatus::kTruncated;
    return result;
  }
  // The version comes before the length and the CRC: another version may lay its header out
  // differently, and "wrong version" is the reason a person needs to see.
  result.found_version = loadLe<std::uint16_t>(bytes.data() + 8);
  if (result.found_version != kFormatVersion) {
    result.status = HeaderStatus::kUnsupportedVersion;
    return result;
  }
  if (bytes.size() < 12) {
    result.status = HeaderStatus::kTruncated;
    return result;
  }
  const std::size_t total = loadLe<std::uint16_t>(bytes.data() + 10);
  if (total < kMinHeaderBytes || total > kMaxHeaderBytes) {
    result.status = HeaderStatus::kBadLength;
    return result;
  }
  if (bytes.size() < total) {
    result.status = HeaderStatus::kTruncated;
    return result;
  }
  const std::uint32_t stored_crc = loadLe<std::uint32_t>(bytes.data() + total - kHeaderCrcBytes);
  if (crc32(bytes.first(total - kHeaderCrcBytes)) != stored_crc) {
    result.status = HeaderStatus::kBadCrc;
    return result;
  }
  ByteReader r(bytes.subspan(12, total - kHeaderCrcBytes - 12));
  LogHeader h;
  h.version = result.found_version;
  h.header_bytes = static_cast<std::uint16_t>(total);
  h.created_us = r.getInt<std::int64_t>();
  h.session_id = r.getInt<std::uint32_t>();
  const std::size_t id_len = r.getInt<std::uint16_t>();
  h.build_id = r.getChars(id_len);
  if (!r.ok()) {
    result.status = HeaderStatus::kBadLength;
    return result;
  }
  result.status = HeaderStatus::kOk;
  result.header = h;
  return result;
}

RecordParse parseRecord(std::span<const std::uint8_t> bytes) {
  RecordParse result;
  const std::uint8_t sync0 = static_cast<std::uint8_t>(kSyncWord & 0xFFu);
  const std::uint8_t sync1 = static_cast<std::uint8_t>(kSyncWord >> 8);
  if (bytes.empty()) {
    result.status = FrameStatus::kIncomplete;
    return result;
  }
  if (bytes[0] != sync0 || (bytes.size() >= 2 && bytes[1] != sync1)) {
    result.status = FrameStatus::kBadSync;
    return result;
  }
  if (bytes.size() < kRecordHeadBytes) {
    result.status = FrameStatus::kIncomplete;
    return result;
  }
  const std::uint32_t length = loadLe<std::uint32_t>(bytes.data() + 12);
  if (length > kMaxPayloadBytes) {
    result.status = FrameStatus::kBadLength;
    return result;
  }
  const std::size_t total = recordBytes(length);
  if (bytes.size() < total) {
    result.status = FrameStatus::kIncomplete;
    return result;
  }
  const std::uint32_t stored_crc = loadLe<std::uint32_t>(bytes.data() + kRecordHeadBytes + length);
  if (crc32(bytes.subspan(2, kRecordHeadBytes - 2 + length)) != stored_crc) {
    result.status = FrameStatus::kBadCrc;
    return result;
  }
  result.status = FrameStatus::kOk;
  result.record.type = loadLe<std::uint16_t>(bytes.data() + 2);
  result.record.timestamp_us = loadLe<std::int64_t>(bytes.data() + 4);
  result.record.payload = bytes.subspan(kRecordHeadBytes, length);
  result.bytes = total;
  return result;
}

std::optional<std::size_t> frameRecord(std::span<std::uint8_t> out, std::uint16_t type, exec::TimeUs timestamp_us,
                                       std::size_t payload_bytes) {
  if (payload_bytes > kMaxPayloadBytes) return std::nullopt;
  const std::size_t total = recordBytes(payload_bytes);
  if (out.size() < total) return std::nullopt;
  std::uint8_t* p = out.data();
  storeLe<std::uint16_t>(p, kSyncWord);
  storeLe<std::uint16_t>(p + 2, type);
  storeLe<std::int64_t>(p + 4, timestamp_us);
  storeLe<std::uint32_t>(p + 12, static_cast<std::uint32_t>(payload_bytes));
  storeLe<std::uint32_t>(p + kRecordHeadBytes + payload_bytes,
                         crc32(out.subspan(2, kRecordHeadBytes - 2 + payload_bytes)));
  return total;
}

std::optional<std::size_t> encodeRecord(std::span<std::uint8_t> out, std::uint16_t type, exec::TimeUs timestamp_us,
                                        std::span<const std::uint8_t> payload) {
  if (payload.size() > kMaxPayloadBytes || out.size() < recordBytes(payload.size())) return std::nullopt;
  if (!payload.empty()) std::memmove(out.data() + kRecordHeadBytes, payload.data(), payload.size());
  return frameRecord(out, type, timestamp_us, payload.size());
}

}  // namespace gatsbi::log
