#include "drivers/mavlink/encoder.hpp"

#include <algorithm>
#include <cstring>

#include "drivers/mavlink/crc.hpp"
#include "drivers/mavlink/message_table.hpp"

namespace gatsbi::mavlink {

void FrameEncoder::enableSigning(const SigningKey& key, std::uint8_t link_id) {
  key_ = key;
  link_id_ = link_id;
  signing_ = true;
}

std::size_t FrameEncoder::encode(std::uint32_t msgid, std::span<const std::uint8_t> payload,
                                 std::span<std::uint8_t> out) {
  const MessageInfo* info = findMessage(msgid);
  if (info == nullptr) return fail(EncodeError::kUnknownMsgId);
  return encode(msgid, info->crc_extra, payload, out);
}

std::size_t FrameEncoder::encode(std::uint32_t msgid, std::uint8_t crc_extra, std::span<const std::uint8_t> payload,
                                 std::span<std::uint8_t> out) {
  if (msgid > kMaxMsgIdV2) return fail(EncodeError::kMsgIdTooLarge);
  if (payload.size() > kMaxPayloadLen) return fail(EncodeError::kPayloadTooLong);
  std::size_t len = payload.size();
  while (len > 1 && payload[len - 1] == 0) --len;  // MAVLink 2 zero-trimming; the first byte stays
  const std::size_t total = kHeaderLenV2 + len + kChecksumLen + (signing_ ? kSignatureLen : 0);
  if (out.size() < total) return fail(EncodeError::kBufferTooSmall);

  std::uint8_t* p = out.data();
  p[0] = kStxV2;
  p[1] = static_cast<std::uint8_t>(len);
  p[2] = signing_ ? kIncompatSigned : 0;
  p[3] = 0;
  p[4] = seq_;
  p[5] = sysid_;
  p[6] = compid_;
  p[7] = static_cast<std::uint8_t>(msgid);
  p[8] = static_cast<std::uint8_t>(msgid >> 8);
  p[9] = static_cast<std::uint8_t>(msgid >> 16);
  if (len > 0) std::memcpy(p + kHeaderLenV2, payload.data(), len);
  std::uint16_t crc = crcAccumulate(kCrcInit, std::span<const std::uint8_t>(p + 1, kHeaderLenV2 - 1 + len));
  crc = crcAccumulate(crc, crc_extra);
  const std::size_t crc_at = kHeaderLenV2 + len;
  p[crc_at] = static_cast<std::uint8_t>(crc);
  p[crc_at + 1] = static_cast<std::uint8_t>(crc >> 8);
  if (signing_) {
    // Saturate rather than wrap at 2^48 ticks (year 2104): a wrapped stamp would look like a replay
    // to every receiver, a saturated one only once the clock is truly exhausted.
    const std::uint64_t ts = std::min(std::max(clock_10us_, last_timestamp_10us_ + 1), kSigningTimestampMask);
    last_timestamp_10us_ = ts;
    std::uint8_t* s = p + crc_at + kChecksumLen;
    s[0] = link_id_;
    for (int i = 0; i < 6; ++i) s[1 + i] = static_cast<std::uint8_t>(ts >> (8 * i));
    const auto hash = signatureHash(key_, std::span<const std::uint8_t>(p, crc_at + kChecksumLen), link_id_, ts);
    std::memcpy(s + 7, hash.data(), hash.size());
    ++stats_.signed_frames;
  }
  ++seq_;
  ++stats_.frames;
  stats_.bytes += total;
  error_ = EncodeError::kOk;
  return total;
}

std::size_t FrameEncoder::encodeV1(std::uint32_t msgid, std::span<const std::uint8_t> payload,
                                   std::span<std::uint8_t> out) {
  if (msgid > kMaxMsgIdV1) return fail(EncodeError::kMsgIdTooLarge);
  const MessageInfo* info = findMessage(msgid);
  if (info == nullptr) return fail(EncodeError::kUnknownMsgId);
  if (payload.size() > kMaxPayloadLen) return fail(EncodeError::kPayloadTooLong);
  const std::size_t len = payload.size();
  const std::size_t total = kHeaderLenV1 + len + kChecksumLen;
  if (out.size() < total) return fail(EncodeError::kBufferTooSmall);
  std::uint8_t* p = out.data();
  p[0] = kStxV1;
  p[1] = static_cast<std::uint8_t>(len);
  p[2] = seq_;
  p[3] = sysid_;
  p[4] = compid_;
  p[5] = static_cast<std::uint8_t>(msgid);
  if (len > 0) std::memcpy(p + kHeaderLenV1, payload.data(), len);
  std::uint16_t crc = crcAccumulate(kCrcInit, std::span<const std::uint8_t>(p + 1, kHeaderLenV1 - 1 + len));
  crc = crcAccumulate(crc, info->crc_extra);
  p[kHeaderLenV1 + len] = static_cast<std::uint8_t>(crc);
  p[kHeaderLenV1 + len + 1] = static_cast<std::uint8_t>(crc >> 8);
  ++seq_;
  ++stats_.frames;
  stats_.bytes += total;
  error_ = EncodeError::kOk;
  return total;
}

}  // namespace gatsbi::mavlink
