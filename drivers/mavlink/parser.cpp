#include "drivers/mavlink/parser.hpp"

#include <cstring>

#include "drivers/mavlink/crc.hpp"

namespace gatsbi::mavlink {

std::uint64_t ParserStats::framesAccepted(std::uint32_t msgid) const {
  const int i = findMessageIndex(msgid);
  return i < 0 ? 0 : accepted_by_index[static_cast<std::size_t>(i)];
}

Parser::Parser(StreamFormat format) : format_(format), state_(State::kIdle) { reset(); }

void Parser::reset() {
  len_ = 0;
  header_len_ = 0;
  frame_len_ = 0;
  replay_pos_ = 0;
  replay_len_ = 0;
  startOfRecord();
}

void Parser::startOfRecord() {
  tlog_time_us_ = 0;
  tlog_bytes_ = 0;
  state_ = format_ == StreamFormat::kTlog ? State::kTimestamp : State::kIdle;
}

void Parser::feed(std::span<const std::uint8_t> bytes, FrameSink& sink) {
  for (std::uint8_t b : bytes) {
    step(b, sink);
    if (replay_pos_ < replay_len_) drainReplay(sink);
  }
}

void Parser::drainReplay(FrameSink& sink) {
  // Each rescan drops at least the rejected start byte, so this loop ends; rejectAndRescan() may
  // rewrite the queue while we walk it, which is why the bounds are re-read every iteration.
  while (replay_pos_ < replay_len_) {
    const std::uint8_t b = replay_[replay_pos_++];
    step(b, sink);
  }
  replay_pos_ = 0;
  replay_len_ = 0;
}

void Parser::step(std::uint8_t byte, FrameSink& sink) {
  switch (state_) {
    case State::kTimestamp:
      tlog_time_us_ = (tlog_time_us_ << 8) | byte;
      if (++tlog_bytes_ == kTlogTimestampLen) state_ = State::kIdle;
      return;
    case State::kIdle:
      if (byte == kStxV2 || byte == kStxV1) {
        buf_[0] = byte;
        len_ = 1;
        header_len_ = byte == kStxV2 ? kHeaderLenV2 : kHeaderLenV1;
        state_ = State::kHeader;
      } else {
        ++stats_.resync_bytes;
      }
      return;
    case State::kHeader:
      buf_[len_++] = byte;
      if (buf_[0] == kStxV2 && len_ == 3 && (byte & ~kIncompatKnownMask) != 0) {
        ++stats_.bad_incompat;
        sink.onReject(RejectReason::kBadIncompatFlags, 0);
        rejectAndRescan();
        return;
      }
      if (len_ == header_len_) {
        const bool is_signed = buf_[0] == kStxV2 && (buf_[2] & kIncompatSigned) != 0;
        frame_len_ = header_len_ + buf_[1] + kChecksumLen + (is_signed ? kSignatureLen : 0);
        state_ = State::kBody;
      }
      return;
    case State::kBody:
      buf_[len_++] = byte;
      if (len_ == frame_len_) finishFrame(sink);
      return;
    case State::kLanding:
      if (byte == kStxV2 || byte == kStxV1) {
        commitUnknown(sink);
        step(byte, sink);  // now in kIdle: starts the next frame
      } else {
        ++stats_.resync_bytes;  // the false start byte
        buf_[len_++] = byte;
        rejectAndRescan();
      }
      return;
  }
}

void Parser::commitUnknown(FrameSink& sink) {
  ++stats_.unknown_msgid;
  len_ = 0;
  startOfRecord();
  sink.onReject(RejectReason::kUnknownMsgId, pending_msgid_);
}

void Parser::rejectAndRescan() {
  // The candidate was not a frame. Everything after its start byte goes back in front of whatever
  // still waits for rescanning. The candidate's bytes are the most recently consumed ones, so the two
  // together never exceed one frame; the guard below only protects against a logic error.
  const std::size_t rest = len_ > 0 ? len_ - 1 : 0;
  std::size_t remaining = replay_len_ - replay_pos_;
  if (rest + remaining > replay_.size()) {
    stats_.resync_bytes += rest + remaining - replay_.size();
    remaining = replay_.size() - rest;
  }
  std::memmove(replay_.data() + rest, replay_.data() + replay_pos_, remaining);
  if (rest > 0) std::memcpy(replay_.data(), buf_.data() + 1, rest);
  replay_pos_ = 0;
  replay_len_ = rest + remaining;
  len_ = 0;
  state_ = State::kIdle;
  tlog_bytes_ = 0;  // a frame found by hunting has no record timestamp of its own
}

void Parser::finishFrame(FrameSink& sink) {
  const bool v2 = buf_[0] == kStxV2;
  const std::size_t payload_len = buf_[1];
  const std::uint32_t msgid =
      v2 ? static_cast<std::uint32_t>(buf_[7]) | (static_cast<std::uint32_t>(buf_[8]) << 8) |
               (static_cast<std::uint32_t>(buf_[9]) << 16)
         : buf_[5];
  const int index = findMessageIndex(msgid);
  if (index < 0) {
    // Cannot be validated without CRC_EXTRA: skip it whole (see the policy in parser.hpp).
    pending_msgid_ = msgid;
    if (format_ == StreamFormat::kTlog) {
      commitUnknown(sink);
    } else {
      state_ = State::kLanding;
    }
    return;
  }
  const MessageInfo& info = messageTable()[static_cast<std::size_t>(index)];
  const std::size_t crc_at = header_len_ + payload_len;
  std::uint16_t crc = crcAccumulate(kCrcInit, std::span<const std::uint8_t>(buf_.data() + 1, crc_at - 1));
  crc = crcAccumulate(crc, info.crc_extra);
  const std::uint16_t received = static_cast<std::uint16_t>(buf_[crc_at] | (buf_[crc_at + 1] << 8));
  if (crc != received) {
    ++stats_.crc_fail;
    sink.onReject(RejectReason::kCrcFail, msgid);
    rejectAndRescan();
    return;
  }

  Frame& f = frame_;
  f.version = v2 ? Version::kV2 : Version::kV1;
  f.incompat_flags = v2 ? buf_[2] : 0;
  f.compat_flags = v2 ? buf_[3] : 0;
  f.seq = v2 ? buf_[4] : buf_[2];
  f.sysid = v2 ? buf_[5] : buf_[3];
  f.compid = v2 ? buf_[6] : buf_[4];
  f.msgid = msgid;
  f.payload_len = static_cast<std::uint8_t>(payload_len);
  f.full_payload_len = info.max_payload_len;
  f.checksum = received;
  f.is_signed = v2 && (f.incompat_flags & kIncompatSigned) != 0;
  f.signature = Signature{};
  if (f.is_signed) {
    const std::uint8_t* s = buf_.data() + crc_at + kChecksumLen;
    f.signature.link_id = s[0];
    std::uint64_t ts = 0;
    for (int i = 6; i >= 1; --i) ts = (ts << 8) | s[i];
    f.signature.timestamp_10us = ts;
    std::memcpy(f.signature.hash.data(), s + 7, kSignatureHashLen);
  }
  f.tlog_time_us = (format_ == StreamFormat::kTlog && tlog_bytes_ == kTlogTimestampLen) ? tlog_time_us_ : 0;
  std::memcpy(f.payload.data(), buf_.data() + header_len_, payload_len);
  std::memset(f.payload.data() + payload_len, 0, f.payload.size() - payload_len);
  std::memcpy(f.raw.data(), buf_.data(), len_);
  f.raw_len = static_cast<std::uint16_t>(len_);

  ++stats_.frames_accepted;
  ++stats_.accepted_by_index[static_cast<std::size_t>(index)];
  if (v2) {
    ++stats_.v2;
    if (f.is_signed) ++stats_.signed_frames;
    if (payload_len < info.max_payload_len) ++stats_.zero_trimmed;
  } else {
    ++stats_.v1;
  }
  len_ = 0;
  startOfRecord();
  sink.onFrame(f);
}

void Parser::endOfStream(FrameSink& sink) {
  bool first = true;
  for (;;) {
    drainReplay(sink);
    if (state_ == State::kLanding) {
      commitUnknown(sink);  // complete, and nothing follows that could contradict it
      break;
    }
    if (state_ != State::kHeader && state_ != State::kBody) break;
    if (first) {
      // One frame was cut short; partial starts found inside it are false starts, not more frames.
      ++stats_.truncated;
      sink.onReject(RejectReason::kTruncated, 0);
      first = false;
    } else {
      ++stats_.resync_bytes;
    }
    rejectAndRescan();
  }
  len_ = 0;
  startOfRecord();
}

}  // namespace gatsbi::mavlink
