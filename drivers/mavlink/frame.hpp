#pragma once
// One validated MAVLink frame as the parser hands it out: header fields, the payload zero-filled to
// kMaxPayloadLen (v2 senders trim trailing zeros), the signature block if any, and the raw bytes so
// that the signature can be checked over exactly what was received.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "drivers/mavlink/protocol.hpp"

namespace gatsbi::mavlink {

enum class Version : std::uint8_t { kV1 = 1, kV2 = 2 };

struct Signature {
  std::uint8_t link_id = 0;
  std::uint64_t timestamp_10us = 0;  // 48 bits, 10 µs ticks since 2015-01-01
  std::array<std::uint8_t, kSignatureHashLen> hash{};
};

struct Frame {
  Version version = Version::kV2;
  std::uint8_t incompat_flags = 0;
  std::uint8_t compat_flags = 0;
  std::uint8_t seq = 0;
  std::uint8_t sysid = 0;
  std::uint8_t compid = 0;
  std::uint32_t msgid = 0;
  std::uint8_t payload_len = 0;      // as received (possibly zero-trimmed)
  std::uint8_t full_payload_len = 0; // the definition's length with extensions
  std::uint16_t checksum = 0;
  bool is_signed = false;
  Signature signature{};
  std::uint64_t tlog_time_us = 0;    // record timestamp when parsing a .tlog, else 0
  std::array<std::uint8_t, kMaxPayloadLen> payload{};  // bytes past payload_len are zero
  std::array<std::uint8_t, kMaxFrameLen> raw{};
  std::uint16_t raw_len = 0;

  // The received payload (not zero-filled).
  std::span<const std::uint8_t> receivedPayload() const { return {payload.data(), payload_len}; }
  // The payload zero-filled to the definition's length, which is what typed decoders read.
  std::span<const std::uint8_t> fullPayload() const {
    return {payload.data(), payload_len > full_payload_len ? payload_len : full_payload_len};
  }
  std::span<const std::uint8_t> rawBytes() const { return {raw.data(), raw_len}; }
  // Header, payload and checksum: the bytes a signature covers (before link id and timestamp).
  std::span<const std::uint8_t> signedPart() const {
    const std::size_t n = is_signed && raw_len >= kSignatureLen ? raw_len - kSignatureLen : raw_len;
    return {raw.data(), n};
  }
};

}  // namespace gatsbi::mavlink
