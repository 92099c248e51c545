#pragma once
// Byte-stream MAVLink parser: v2 (0xFD) and v1 (0xFE) framing, X.25 CRC with CRC_EXTRA, zero-filled
// payloads, and resynchronisation on garbage. Fixed buffers; nothing is allocated while parsing.
//
// Policy (matches the reference counts in shared/data/mavlink/*.expected.json):
// - a byte outside a frame that is not a start byte is a resync byte;
// - a frame with an unknown incompat flag, or whose CRC fails, was not a frame: it is counted and the
//   bytes after its start byte are scanned again, so a false start never swallows a real frame;
// - a well-framed frame whose msgid has no CRC_EXTRA here cannot be validated; it is counted as
//   unknown_msgid and skipped whole (its length field is trusted). Rescanning it instead would turn the
//   payloads of real unknown messages into resync bytes and spurious CRC failures. On a raw stream the
//   byte after it must be a start byte (frames come back to back); if not, the "frame" was a false
//   start in garbage: its start byte counts as resync and the rest is scanned again, so noise cannot
//   swallow the real frames behind it. (A .tlog record boundary gives no such check: it is trusted.)
// - in .tlog mode each frame is preceded by an 8-byte timestamp; after a rejected frame the parser
//   hunts for the next start byte (that record's timestamp bytes count as resync) and takes up the
//   record rhythm again after the next good frame.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "drivers/mavlink/frame.hpp"
#include "drivers/mavlink/message_table.hpp"

namespace gatsbi::mavlink {

enum class RejectReason : std::uint8_t {
  kCrcFail,
  kUnknownMsgId,
  kBadIncompatFlags,
  kTruncated,  // the stream ended inside a frame
};

// Receives parser output. onFrame gets only CRC-valid frames; the reference is valid for the call.
class FrameSink {
 public:
  virtual void onFrame(const Frame& frame) = 0;
  virtual void onReject(RejectReason /*reason*/, std::uint32_t /*msgid*/) {}

 protected:
  ~FrameSink() = default;
};

struct ParserStats {
  std::uint64_t frames_accepted = 0;
  std::uint64_t v1 = 0;
  std::uint64_t v2 = 0;
  std::uint64_t signed_frames = 0;  // accepted v2 frames carrying a signature block (not yet verified)
  std::uint64_t zero_trimmed = 0;   // accepted v2 frames shorter than their definition
  std::uint64_t crc_fail = 0;
  std::uint64_t unknown_msgid = 0;
  std::uint64_t bad_incompat = 0;
  std::uint64_t truncated = 0;
  std::uint64_t resync_bytes = 0;
  std::array<std::uint64_t, kKnownMessageCount> accepted_by_index{};  // index into messageTable()

  std::uint64_t framesAccepted(std::uint32_t msgid) const;
  std::uint64_t rejected() const { return crc_fail + unknown_msgid + bad_incompat + truncated; }
};

enum class StreamFormat : std::uint8_t {
  kRaw,   // bytes as they come off a link
  kTlog,  // each frame preceded by an 8-byte big-endian µs timestamp
};

class Parser {
 public:
  explicit Parser(StreamFormat format = StreamFormat::kRaw);

  // Feeds bytes; calls sink for every frame completed or rejected. Byte-at-a-time feeding gives the
  // same results as feeding any split of the same stream.
  void feed(std::span<const std::uint8_t> bytes, FrameSink& sink);
  void feed(std::uint8_t byte, FrameSink& sink) { feed(std::span<const std::uint8_t>(&byte, 1), sink); }

  // Declares the end of the stream (end of a capture, or a link that fell silent): a frame cut short
  // is counted as truncated and the bytes after its start are scanned again.
  void endOfStream(FrameSink& sink);

  // Forgets any partial frame without counting it (e.g. after the transport reconnected).
  void reset();

  const ParserStats& stats() const { return stats_; }
  void clearStats() { stats_ = ParserStats{}; }
  // Bytes held in a partial frame or awaiting rescan.
  std::size_t pendingBytes() const { return len_ + (replay_len_ - replay_pos_); }

 private:
  // kLanding: an unknown-msgid frame is complete; the next byte decides whether it was one.
  enum class State : std::uint8_t { kTimestamp, kIdle, kHeader, kBody, kLanding };

  void step(std::uint8_t byte, FrameSink& sink);
  void drainReplay(FrameSink& sink);
  void finishFrame(FrameSink& sink);
  void commitUnknown(FrameSink& sink);
  void rejectAndRescan();
  void startOfRecord();

  StreamFormat format_;
  State state_;
  // One frame plus the landing byte.
  std::array<std::uint8_t, kMaxFrameLen + 1> buf_{};
  std::size_t len_ = 0;       // bytes of the candidate frame in buf_
  std::size_t header_len_ = 0;
  std::size_t frame_len_ = 0;  // total expected once the header is in
  std::uint32_t pending_msgid_ = 0;  // of the unknown frame awaiting its landing byte
  // Bytes of a rejected candidate (after its start byte) waiting to be scanned again, in stream order.
  std::array<std::uint8_t, kMaxFrameLen + 1> replay_{};
  std::size_t replay_pos_ = 0;
  std::size_t replay_len_ = 0;
  std::uint64_t tlog_time_us_ = 0;
  std::size_t tlog_bytes_ = 0;
  Frame frame_{};
  ParserStats stats_{};
};

}  // namespace gatsbi::mavlink
