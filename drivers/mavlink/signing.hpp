#pragma once
// MAVLink 2 message signing (https://mavlink.io/en/guide/message_signing.html):
//   signature = first 48 bits of SHA-256(secret_key + header + payload + CRC + link_id + timestamp)
// The verifier keeps one last-timestamp per (sysid, compid, link id) stream in a fixed table.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "drivers/mavlink/frame.hpp"

namespace gatsbi::mavlink {

inline constexpr std::size_t kSigningKeyLen = 32;
inline constexpr std::size_t kSigningKeyHexLen = 2 * kSigningKeyLen;
inline constexpr std::size_t kMaxSigningStreams = 32;
inline constexpr std::size_t kMaxUnsignedAllowed = 8;
// A stream seen for the first time may lag the local timestamp by at most one minute.
inline constexpr std::uint64_t kMaxNewStreamLag10us = 6'000'000;
inline constexpr std::uint32_t kMsgIdRadioStatus = 109;

struct SigningKey {
  std::array<std::uint8_t, kSigningKeyLen> bytes{};
};

enum class KeyError : std::uint8_t {
  kOk,
  kWrongLength,  // neither 32 raw bytes nor 64 hex characters
  kBadHex,
  kAllZero,      // almost certainly an unset key, not a secret
};
const char* describe(KeyError error);

// Parses a key file's contents: exactly 32 raw bytes, or 64 hex digits (either case) optionally
// followed by whitespace (a trailing newline is normal for a file written by a shell).
KeyError parseSigningKey(std::span<const std::uint8_t> file_bytes, SigningKey& out);

enum class KeyFileModeError : std::uint8_t {
  kOk,
  kGroupOrOtherAccess,  // the secret must be readable by its owner only (0600 or 0400)
};
const char* describe(KeyFileModeError error);
// Takes st_mode (or just its permission bits); the caller does the stat().
KeyFileModeError checkKeyFileMode(std::uint32_t mode);

// Signing clock: 10 µs ticks since 2015-01-01T00:00:00Z (48 bits). 0 for times before the epoch.
std::uint64_t signingTimestampFromUnixUs(std::uint64_t unix_us);

// The 6-byte hash over the frame's header, payload and checksum (signed_part) plus link id and
// timestamp.
std::array<std::uint8_t, kSignatureHashLen> signatureHash(const SigningKey& key,
                                                          std::span<const std::uint8_t> signed_part,
                                                          std::uint8_t link_id, std::uint64_t timestamp_10us);

enum class SignatureCheck : std::uint8_t {
  kAccepted,          // signed, authentic, newer than anything seen on its stream
  kAcceptedUnsigned,  // unsigned, and policy lets it through
  kRejectedUnsigned,  // unsigned while signing is required
  kBadSignature,
  kReplay,            // authentic but not newer than the stream's last timestamp
  kStale,             // authentic, new stream, more than a minute behind the local timestamp
  kStreamTableFull,   // authentic, new stream, no slot left to track it
};
const char* describe(SignatureCheck check);
inline bool accepted(SignatureCheck c) {
  return c == SignatureCheck::kAccepted || c == SignatureCheck::kAcceptedUnsigned;
}

struct SigningStats {
  std::uint64_t accepted = 0;
  std::uint64_t accepted_unsigned = 0;
  std::uint64_t rejected_unsigned = 0;
  std::uint64_t bad_signature = 0;
  std::uint64_t replay = 0;
  std::uint64_t stale = 0;
  std::uint64_t stream_table_full = 0;
  std::uint64_t rejected() const { return rejected_unsigned + bad_signature + replay + stale + stream_table_full; }
};

struct VerifierConfig {
  bool require_signed = true;
  // Message ids accepted unsigned even when signing is required (RADIO_STATUS comes from radios
  // that cannot sign). Entries past unsigned_allowed_count are ignored.
  std::array<std::uint32_t, kMaxUnsignedAllowed> unsigned_allowed{kMsgIdRadioStatus};
  std::size_t unsigned_allowed_count = 1;
};

class SignatureVerifier {
 public:
  explicit SignatureVerifier(const SigningKey& key, const VerifierConfig& config = {});

  SignatureCheck check(const Frame& frame);

  // Time is injected: the local timestamp only moves forward, to the clock given here or to the
  // newest accepted incoming timestamp.
  void advanceLocalTimestamp(std::uint64_t timestamp_10us);
  std::uint64_t localTimestamp() const { return local_timestamp_10us_; }

  const SigningStats& stats() const { return stats_; }
  std::size_t streamCount() const { return stream_count_; }

 private:
  struct Stream {
    std::uint8_t sysid = 0;
    std::uint8_t compid = 0;
    std::uint8_t link_id = 0;
    std::uint64_t last_timestamp_10us = 0;
  };
  bool unsignedAllowed(std::uint32_t msgid) const;

  SigningKey key_;
  VerifierConfig config_;
  std::array<Stream, kMaxSigningStreams> streams_{};
  std::size_t stream_count_ = 0;
  std::uint64_t local_timestamp_10us_ = 0;
  SigningStats stats_{};
};

}  // namespace gatsbi::mavlink
