#include "drivers/mavlink/signing.hpp"

#include <algorithm>

#include "drivers/mavlink/sha256.hpp"

namespace gatsbi::mavlink {
namespace {

int hexValue(std::uint8_t c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool isSpace(std::uint8_t c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

}  // namespace

const char* describe(KeyError error) {
  switch (error) {
    case KeyError::kOk: return "ok";
    case KeyError::kWrongLength: return "key must be 32 raw bytes or 64 hex characters";
    case KeyError::kBadHex: return "key has a character that is not a hex digit";
    case KeyError::kAllZero: return "key is all zeros";
  }
  return "unknown";
}

const char* describe(KeyFileModeError error) {
  switch (error) {
    case KeyFileModeError::kOk: return "ok";
    case KeyFileModeError::kGroupOrOtherAccess: return "key file is accessible by group or others (use chmod 600)";
  }
  return "unknown";
}

const char* describe(SignatureCheck check) {
  switch (check) {
    case SignatureCheck::kAccepted: return "accepted";
    case SignatureCheck::kAcceptedUnsigned: return "accepted_unsigned";
    case SignatureCheck::kRejectedUnsigned: return "rejected_unsigned";
    case SignatureCheck::kBadSignature: return "bad_signature";
    case SignatureCheck::kReplay: return "replay";
    case SignatureCheck::kStale: return "stale";
    case SignatureCheck::kStreamTableFull: return "stream_table_full";
  }
  return "unknown";
}

KeyError parseSigningKey(std::span<const std::uint8_t> file_bytes, SigningKey& out) {
  SigningKey key{};
  if (file_bytes.size() == kSigningKeyLen) {
    std::copy(file_bytes.begin(), file_bytes.end(), key.bytes.begin());
  } else {
    std::size_t n = file_bytes.size();
    while (n > 0 && isSpace(file_bytes[n - 1])) --n;
    if (n != kSigningKeyHexLen) return KeyError::kWrongLength;
    for (std::size_t i = 0; i < kSigningKeyLen; ++i) {
      const int hi = hexValue(file_bytes[2 * i]);
      const int lo = hexValue(file_bytes[2 * i + 1]);
      if (hi < 0 || lo < 0) return KeyError::kBadHex;
      key.bytes[i] = static_cast<std::uint8_t>((hi << 4) | lo);
    }
  }
  if (std::all_of(key.bytes.begin(), key.bytes.end(), [](std::uint8_t b) { return b == 0; })) {
    return KeyError::kAllZero;
  }
  out = key;
  return KeyError::kOk;
}

KeyFileModeError checkKeyFileMode(std::uint32_t mode) {
  constexpr std::uint32_t kGroupOtherBits = 0077;
  return (mode & kGroupOtherBits) != 0 ? KeyFileModeError::kGroupOrOtherAccess : KeyFileModeError::kOk;
}

std::uint64_t signingTimestampFromUnixUs(std::uint64_t unix_us) {
  constexpr std::uint64_t kEpochUs = kSigningEpochUnixS * 1'000'000ULL;
  if (unix_us < kEpochUs) return 0;
  return ((unix_us - kEpochUs) / kSigningTickUs) & kSigningTimestampMask;
}

std::array<std::uint8_t, kSignatureHashLen> signatureHash(const SigningKey& key,
                                                          std::span<const std::uint8_t> signed_part,
                                                          std::uint8_t link_id, std::uint64_t timestamp_10us) {
  std::array<std::uint8_t, 7> tail{};
  tail[0] = link_id;
  for (int i = 0; i < 6; ++i) tail[1 + i] = static_cast<std::uint8_t>(timestamp_10us >> (8 * i));
  Sha256 h;
  h.update(key.bytes);
  h.update(signed_part);
  h.update(tail);
  const Sha256Digest d = h.finish();
  std::array<std::uint8_t, kSignatureHashLen> out{};
  std::copy_n(d.begin(), kSignatureHashLen, out.begin());
  return out;
}

SignatureVerifier::SignatureVerifier(const SigningKey& key, const VerifierConfig& config)
    : key_(key), config_(config) {
  config_.unsigned_allowed_count = std::min(config_.unsigned_allowed_count, config_.unsigned_allowed.size());
}

void SignatureVerifier::advanceLocalTimestamp(std::uint64_t timestamp_10us) {
  local_timestamp_10us_ = std::max(local_timestamp_10us_, timestamp_10us & kSigningTimestampMask);
}

bool SignatureVerifier::unsignedAllowed(std::uint32_t msgid) const {
  for (std::size_t i = 0; i < config_.unsigned_allowed_count; ++i) {
    if (config_.unsigned_allowed[i] == msgid) return true;
  }
  return false;
}

SignatureCheck SignatureVerifier::check(const Frame& frame) {
  if (!frame.is_signed) {
    if (!config_.require_signed || unsignedAllowed(frame.msgid)) {
      ++stats_.accepted_unsigned;
      return SignatureCheck::kAcceptedUnsigned;
    }
    ++stats_.rejected_unsigned;
    return SignatureCheck::kRejectedUnsigned;
  }
  const Signature& sig = frame.signature;
  const auto expected = signatureHash(key_, frame.signedPart(), sig.link_id, sig.timestamp_10us);
  // Compare without an early exit so the time taken does not tell how many bytes matched.
  std::uint8_t diff = 0;
  for (std::size_t i = 0; i < kSignatureHashLen; ++i) diff = static_cast<std::uint8_t>(diff | (expected[i] ^ sig.hash[i]));
  if (diff != 0) {
    ++stats_.bad_signature;
    return SignatureCheck::kBadSignature;
  }
  // Authentic: now the timestamp rules. A stream is only created or advanced by an authentic frame,
  // so forged frames cannot push a stream's clock ahead.
  Stream* stream = nullptr;
  for (std::size_t i = 0; i < stream_count_; ++i) {
    Stream& s = streams_[i];
    if (s.sysid == frame.sysid && s.compid == frame.compid && s.link_id == sig.link_id) {
      stream = &s;
      break;
    }
  }
  if (stream != nullptr) {
    if (sig.timestamp_10us <= stream->last_timestamp_10us) {
      ++stats_.replay;
      return SignatureCheck::kReplay;
    }
  } else {
    if (sig.timestamp_10us + kMaxNewStreamLag10us < local_timestamp_10us_) {
      ++stats_.stale;
      return SignatureCheck::kStale;
    }
    if (stream_count_ == streams_.size()) {
      ++stats_.stream_table_full;
      return SignatureCheck::kStreamTableFull;
    }
    stream = &streams_[stream_count_++];
    stream->sysid = frame.sysid;
    stream->compid = frame.compid;
    stream->link_id = sig.link_id;
  }
  stream->last_timestamp_10us = sig.timestamp_10us;
  advanceLocalTimestamp(sig.timestamp_10us);
  ++stats_.accepted;
  return SignatureCheck::kAccepted;
}

}  // namespace gatsbi::mavlink
