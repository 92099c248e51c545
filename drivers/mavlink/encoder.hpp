#pragma once
// Frame encoder: MAVLink 2 frames (optionally signed) with a running sequence number, and MAVLink 1
// frames for old peers and tests. Writes into a caller buffer; no allocation.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "drivers/mavlink/messages.hpp"
#include "drivers/mavlink/protocol.hpp"
#include "drivers/mavlink/signing.hpp"

namespace gatsbi::mavlink {

enum class EncodeError : std::uint8_t {
  kOk,
  kBufferTooSmall,
  kUnknownMsgId,    // no CRC_EXTRA for it
  kPayloadTooLong,
  kMsgIdTooLarge,   // above 255 in a v1 frame, or above 24 bits
};

struct EncoderStats {
  std::uint64_t frames = 0;
  std::uint64_t signed_frames = 0;
  std::uint64_t bytes = 0;
  std::uint64_t errors = 0;
};

class FrameEncoder {
 public:
  FrameEncoder(std::uint8_t sysid, std::uint8_t compid) : sysid_(sysid), compid_(compid) {}

  void enableSigning(const SigningKey& key, std::uint8_t link_id);
  void disableSigning() { signing_ = false; }
  bool signing() const { return signing_; }
  // Time is injected: the signing clock in 10 µs ticks since 2015. Each signed frame gets
  // max(clock, previous + 1), so timestamps stay strictly increasing even if the clock stalls.
  void setSigningClock(std::uint64_t now_10us) { clock_10us_ = now_10us & kSigningTimestampMask; }
  std::uint64_t lastSigningTimestamp() const { return last_timestamp_10us_; }

  // Encodes a v2 frame with trailing payload zeros trimmed (at least one payload byte is kept).
  // Returns the frame length in bytes, or 0 with error() telling why. The sequence number advances
  // only for frames actually written.
  std::size_t encode(std::uint32_t msgid, std::span<const std::uint8_t> payload, std::span<std::uint8_t> out);
  std::size_t encode(std::uint32_t msgid, std::uint8_t crc_extra, std::span<const std::uint8_t> payload,
                     std::span<std::uint8_t> out);
  template <Message M>
  std::size_t encode(const M& msg, std::span<std::uint8_t> out) {
    std::array<std::uint8_t, M::kMaxPayloadLen> payload{};
    if (encodePayload(msg, payload) == 0) return fail(EncodeError::kBufferTooSmall);
    return encode(M::kMsgId, M::kCrcExtra, payload, out);
  }

  // A v1 frame (never trimmed, never signed).
  std::size_t encodeV1(std::uint32_t msgid, std::span<const std::uint8_t> payload, std::span<std::uint8_t> out);

  std::uint8_t nextSequence() const { return seq_; }
  void setNextSequence(std::uint8_t seq) { seq_ = seq; }
  EncodeError error() const { return error_; }
  const EncoderStats& stats() const { return stats_; }

 private:
  std::size_t fail(EncodeError e) {
    error_ = e;
    ++stats_.errors;
    return 0;
  }

  std::uint8_t sysid_;
  std::uint8_t compid_;
  std::uint8_t seq_ = 0;
  bool signing_ = false;
  SigningKey key_{};
  std::uint8_t link_id_ = 0;
  std::uint64_t clock_10us_ = 0;
  std::uint64_t last_timestamp_10us_ = 0;
  EncodeError error_ = EncodeError::kOk;
  EncoderStats stats_{};
};

}  // namespace gatsbi::mavlink
