#pragma once
// The flight-log file format, version 1. Everything is little-endian.
//
//   file    := segment+
//   segment := header record*            (a restarted executive appends a new header)
//   header  := magic "GATSBILG" | version u16 | header_bytes u16 | created_us i64 | session_id u32
//              | build_id_len u16 | build_id bytes | (extension bytes) | crc32 u32
//              crc32 covers every header byte before it; header_bytes counts all of them.
//   record  := sync u16 (0x5AA5) | type u16 | timestamp_us i64 | payload_len u32 | payload | crc32 u32
//              crc32 covers type, timestamp, length and payload (not the sync word).
//
// See README.md for why, and for how the reader treats torn and corrupt bytes.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "core/exec/clock.hpp"

namespace gatsbi::log {

inline constexpr std::array<std::uint8_t, 8> kMagic = {'G', 'A', 'T', 'S', 'B', 'I', 'L', 'G'};
inline constexpr std::uint16_t kFormatVersion = 1;

inline constexpr std::size_t kHeaderFixedBytes = 26;  // magic .. build_id_len
inline constexpr std::size_t kHeaderCrcBytes = 4;
inline constexpr std::size_t kMinHeaderBytes = kHeaderFixedBytes + kHeaderCrcBytes;
inline constexpr std::size_t kMaxHeaderBytes = 1024;
inline constexpr std::size_t kMaxBuildIdBytes = 256;  // longer build ids are truncated

inline constexpr std::uint16_t kSyncWord = 0x5AA5;  // on disk: A5 5A
inline constexpr std::size_t kRecordHeadBytes = 16;  // sync, type, timestamp, length
inline constexpr std::size_t kRecordCrcBytes = 4;
inline constexpr std::size_t kRecordOverheadBytes = kRecordHeadBytes + kRecordCrcBytes;
// Bounds a record so that a corrupt length field cannot make the reader swallow the file.
inline constexpr std::size_t kMaxPayloadBytes = 64 * 1024;
inline constexpr std::size_t kMaxRecordBytes = kMaxPayloadBytes + kRecordOverheadBytes;

// What the writer puts into the header of the segment it starts.
struct LogHeaderInfo {
  std::string_view build_id;   // e.g. "gatsbi 0.1.0 3f2c1ab x86_64-linux"
  exec::TimeUs created_us = 0;  // on the writer's clock; the log code never reads a clock
  std::uint32_t session_id = 0;  // e.g. a boot counter, so segments of one file can be told apart
};

// A parsed header. build_id points into the bytes that were parsed.
struct LogHeader {
  std::uint16_t version = 0;
  std::uint16_t header_bytes = 0;
  exec::TimeUs created_us = 0;
  std::uint32_t session_id = 0;
  std::string_view build_id;
};

enum class HeaderStatus : std::uint8_t {
  kOk = 0,
  kEmpty,               // no bytes at all
  kTruncated,           // the bytes end inside the header
  kBadMagic,            // not a flight log
  kUnsupportedVersion,  // a flight log of another format version (see found_version)
  kBadLength,           // header_bytes or build_id_len out of range
  kBadCrc,              // header checksum mismatch
};

std::string_view describe(HeaderStatus status);

struct HeaderParse {
  HeaderStatus status = HeaderStatus::kEmpty;
  LogHeader header;                 // valid when status == kOk
  std::uint16_t found_version = 0;  // the version field, when at least 10 bytes were there
};

// Size of the header encodeHeader() produces for info.
std::size_t headerBytes(const LogHeaderInfo& info);
// Writes a header into out; returns its size, or nothing if out is too small.
std::optional<std::size_t> encodeHeader(const LogHeaderInfo& info, std::span<std::uint8_t> out);
// Parses a header at the start of bytes.
HeaderParse parseHeader(std::span<const std::uint8_t> bytes);
// True when bytes begins with the magic (all 8 bytes present).
bool startsWithMagic(std::span<const std::uint8_t> bytes);

// One record as it lies in the byte span. The payload points into the span.
struct RecordView {
  std::uint16_t type = 0;
  exec::TimeUs timestamp_us = 0;
  std::span<const std::uint8_t> payload;
};

enum class FrameStatus : std::uint8_t {
  kOk = 0,
  kIncomplete,  // a consistent prefix of a record (or header): the bytes end too early
  kBadSync,     // no sync word where a record should start
  kBadLength,   // payload length above kMaxPayloadBytes
  kBadCrc,      // checksum mismatch
  kBadHeader,   // a segment header that does not validate
};

std::string_view describe(FrameStatus status);

struct RecordParse {
  FrameStatus status = FrameStatus::kIncomplete;
  RecordView record;      // valid when status == kOk
  std::size_t bytes = 0;  // record size when kOk
};

// Parses one record at the start of bytes; never reads outside the span.
RecordParse parseRecord(std::span<const std::uint8_t> bytes);

// Record size on disk for a payload of payload_bytes.
constexpr std::size_t recordBytes(std::size_t payload_bytes) { return payload_bytes + kRecordOverheadBytes; }

// Completes a record whose payload_bytes of payload already sit at out[kRecordHeadBytes...]:
// writes sync, type, timestamp, length and CRC. Returns the record size, or nothing if it does not
// fit in out or the payload is too long.
std::optional<std::size_t> frameRecord(std::span<std::uint8_t> out, std::uint16_t type, exec::TimeUs timestamp_us,
                                       std::size_t payload_bytes);
// Copies payload into out and frames it.
std::optional<std::size_t> encodeRecord(std::span<std::uint8_t> out, std::uint16_t type, exec::TimeUs timestamp_us,
                                        std::span<const std::uint8_t> payload);

}  // namespace gatsbi::log
