#pragma once
// Wire constants of MAVLink 1 and 2 (https://mavlink.io/en/guide/serialization.html).
#include <cstddef>
#include <cstdint>

namespace gatsbi::mavlink {

inline constexpr std::uint8_t kStxV1 = 0xFE;
inline constexpr std::uint8_t kStxV2 = 0xFD;

// Header bytes including the start byte.
inline constexpr std::size_t kHeaderLenV1 = 6;   // stx len seq sysid compid msgid
inline constexpr std::size_t kHeaderLenV2 = 10;  // stx len incompat compat seq sysid compid msgid[3]
inline constexpr std::size_t kChecksumLen = 2;
inline constexpr std::size_t kSignatureLen = 13;  // link id, 48-bit timestamp, 48-bit signature
inline constexpr std::size_t kSignatureHashLen = 6;
inline constexpr std::size_t kMaxPayloadLen = 255;
inline constexpr std::size_t kMaxFrameLenV1 = kHeaderLenV1 + kMaxPayloadLen + kChecksumLen;
inline constexpr std::size_t kMaxFrameLen = kHeaderLenV2 + kMaxPayloadLen + kChecksumLen + kSignatureLen;  // 280

// Incompatibility flags: a frame carrying a flag we do not know must be dropped, because the flag
// may change how the rest of the frame is laid out.
inline constexpr std::uint8_t kIncompatSigned = 0x01;
inline constexpr std::uint8_t kIncompatKnownMask = kIncompatSigned;

// v1 carries an 8-bit message id, v2 a 24-bit one.
inline constexpr std::uint32_t kMaxMsgIdV1 = 0xFF;
inline constexpr std::uint32_t kMaxMsgIdV2 = 0xFFFFFF;

// Signing timestamps count 10 µs ticks since 2015-01-01T00:00:00Z.
inline constexpr std::uint64_t kSigningEpochUnixS = 1420070400ULL;
inline constexpr std::uint64_t kSigningTickUs = 10;
inline constexpr std::uint64_t kSigningTimestampMask = (1ULL << 48) - 1;

// A .tlog record starts with a big-endian µs Unix timestamp, then one frame.
inline constexpr std::size_t kTlogTimestampLen = 8;

}  // namespace gatsbi::mavlink
