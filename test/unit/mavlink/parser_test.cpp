#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/messages.hpp"
#include "drivers/mavlink/parser.hpp"
#include "test/unit/mavlink/alloc_counter.hpp"
#include "test/unit/mavlink/test_util.hpp"

namespace gatsbi::mavlink {
namespace {

using test::concat;
using test::rawV2Frame;
using test::Recorded;
using test::RecordingSink;

std::vector<std::uint8_t> heartbeatFrame(std::uint8_t seq = 0, std::uint32_t custom_mode = 0x12345678) {
  FrameEncoder enc(1, 1);
  enc.setNextSequence(seq);
  Heartbeat hb;
  hb.type = 2;
  hb.autopilot = 12;
  hb.base_mode = 0x81;
  hb.custom_mode = custom_mode;
  hb.system_status = 4;
  std::vector<std::uint8_t> out(kMaxFrameLen);
  out.resize(enc.encode(hb, out));
  return out;
}

std::vector<std::uint8_t> attitudeFrame(float yawspeed) {
  FrameEncoder enc(1, 1);
  Attitude a;
  a.time_boot_ms = 1234;
  a.roll_rad = 0.1f;
  a.pitch_rad = -0.2f;
  a.yaw_rad = 3.0f;
  a.rollspeed_rad_s = 0.01f;
  a.pitchspeed_rad_s = 0.02f;
  a.yawspeed_rad_s = yawspeed;
  std::vector<std::uint8_t> out(kMaxFrameLen);
  out.resize(enc.encode(a, out));
  return out;
}

Recorded parseAll(const std::vector<std::uint8_t>& bytes, Parser& parser, bool end = true) {
  RecordingSink sink;
  parser.feed(bytes, sink);
  if (end) parser.endOfStream(sink);
  return sink.out;
}

TEST(MavlinkParser, AcceptsOneV2Frame) {
  Parser p;
  const auto r = parseAll(heartbeatFrame(7), p);
  ASSERT_EQ(r.frames.size(), 1u);
  const Frame& f = r.frames[0];
  EXPECT_EQ(f.version, Version::kV2);
  EXPECT_EQ(f.msgid, 0u);
  EXPECT_EQ(f.seq, 7);
  EXPECT_EQ(f.sysid, 1);
  EXPECT_EQ(f.compid, 1);
  EXPECT_FALSE(f.is_signed);
  Heartbeat hb;
  ASSERT_TRUE(decode(f, hb));
  EXPECT_EQ(hb.custom_mode, 0x12345678u);
  EXPECT_EQ(hb.autopilot, 12);
  EXPECT_EQ(p.stats().v2, 1u);
  EXPECT_EQ(p.stats().framesAccepted(0), 1u);
  EXPECT_EQ(p.stats().resync_bytes, 0u);
  EXPECT_EQ(p.stats().rejected(), 0u);
}

TEST(MavlinkParser, AcceptsV1Frames) {
  // HEARTBEAT as MAVLink 1, built independently (Python) with CRC_EXTRA 50.
  const std::vector<std::uint8_t> v1 = {0xFE, 0x09, 0x05, 0x01, 0x01, 0x00, 0x78, 0x56, 0x34,
                                        0x12, 0x02, 0x0C, 0x81, 0x04, 0x03, 0xD3, 0x40};
  Parser p;
  const auto r = parseAll(concat({v1, heartbeatFrame(), v1}), p);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[0].version, Version::kV1);
  EXPECT_EQ(r.frames[0].seq, 5);
  EXPECT_EQ(r.frames[1].version, Version::kV2);
  Heartbeat hb;
  ASSERT_TRUE(decode(r.frames[0], hb));
  EXPECT_EQ(hb.custom_mode, 0x12345678u);
  EXPECT_EQ(hb.system_status, 4);
  EXPECT_EQ(p.stats().v1, 2u);
  EXPECT_EQ(p.stats().v2, 1u);
  // A v1 frame with one bit flipped fails its CRC.
  auto bad = v1;
  bad[8] ^= 0x10;
  Parser q;
  EXPECT_TRUE(parseAll(bad, q).frames.empty());
  EXPECT_EQ(q.stats().crc_fail, 1u);
}

TEST(MavlinkParser, ZeroTrimmedPayloadIsZeroFilled) {
  const auto bytes = attitudeFrame(0.0f);  // yawspeed, the last field, is zero: trimmed
  ASSERT_LT(bytes.size(), 10u + 28u + 2u);
  Parser p;
  const auto r = parseAll(bytes, p);
  ASSERT_EQ(r.frames.size(), 1u);
  const Frame& f = r.frames[0];
  EXPECT_EQ(f.payload_len, 24);
  EXPECT_EQ(f.full_payload_len, 28);
  EXPECT_EQ(f.fullPayload().size(), 28u);
  for (std::size_t i = f.payload_len; i < f.payload.size(); ++i) ASSERT_EQ(f.payload[i], 0) << i;
  Attitude a;
  ASSERT_TRUE(decode(f, a));
  EXPECT_FLOAT_EQ(a.yaw_rad, 3.0f);
  EXPECT_EQ(a.yawspeed_rad_s, 0.0f);
  EXPECT_EQ(p.stats().zero_trimmed, 1u);
}

TEST(MavlinkParser, PayloadOfAPreviousLongerFrameDoesNotLeak) {
  Parser p;
  const auto r = parseAll(concat({attitudeFrame(0.5f), attitudeFrame(0.0f)}), p);
  ASSERT_EQ(r.frames.size(), 2u);
  Attitude a;
  ASSERT_TRUE(decode(r.frames[1], a));
  EXPECT_EQ(a.yawspeed_rad_s, 0.0f);
}

TEST(MavlinkParser, CountsGarbageBetweenFramesAsResync) {
  const std::vector<std::uint8_t> garbage = {0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66};
  Parser p;
  const auto r = parseAll(concat({garbage, heartbeatFrame(0), garbage, garbage, heartbeatFrame(1), garbage}), p);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[1].seq, 1);
  EXPECT_EQ(p.stats().resync_bytes, 4 * garbage.size());
  EXPECT_EQ(p.stats().rejected(), 0u);
}

TEST(MavlinkParser, AFalseStartDoesNotSwallowTheFrameBehindIt) {
  // 0xFD then a header claiming 20 payload bytes of HEARTBEAT: the candidate covers the real frame
  // that follows, fails its CRC, and the rescan finds the real frame inside it.
  const std::vector<std::uint8_t> false_start = {0xFD, 20, 0x00, 0x00, 0x09, 0x01, 0x01, 0x00, 0x00, 0x00};
  const std::vector<std::uint8_t> filler(20, 0x5A);
  Parser p;
  const auto r = parseAll(concat({false_start, heartbeatFrame(3), filler, heartbeatFrame(4)}), p);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[0].seq, 3);
  EXPECT_EQ(r.frames[1].seq, 4);
  EXPECT_EQ(p.stats().crc_fail, 1u);
  // The false start's 9 header bytes and the filler were hunted over.
  EXPECT_EQ(p.stats().resync_bytes, 9u + filler.size());
}

TEST(MavlinkParser, DropsFramesWithUnknownIncompatFlags) {
  const auto future = rawV2Frame(0, 50, {1, 2, 3, 4, 5, 6, 7, 8, 9}, /*incompat=*/0x02);
  Parser p;
  const auto r = parseAll(concat({future, heartbeatFrame(1)}), p);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].seq, 1);
  EXPECT_EQ(p.stats().bad_incompat, 1u);
  ASSERT_FALSE(r.rejects.empty());
  EXPECT_EQ(r.rejects[0].first, RejectReason::kBadIncompatFlags);
  EXPECT_EQ(p.stats().resync_bytes, future.size() - 1);
}

TEST(MavlinkParser, SkipsAFrameWithUnknownMsgIdWhole) {
  // Unknown ids cannot be CRC-checked; the frame is trusted for its length and skipped, so a
  // frame-like pattern inside its payload is not picked up.
  const auto inner = heartbeatFrame(9);
  const auto unknown = rawV2Frame(0x123456, 0xAB, inner);
  Parser p;
  const auto r = parseAll(concat({unknown, heartbeatFrame(1)}), p);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].seq, 1);
  EXPECT_EQ(p.stats().unknown_msgid, 1u);
  EXPECT_EQ(p.stats().resync_bytes, 0u);
  ASSERT_EQ(r.rejects.size(), 1u);
  EXPECT_EQ(r.rejects[0].first, RejectReason::kUnknownMsgId);
  EXPECT_EQ(r.rejects[0].second, 0x123456u);
}

TEST(MavlinkParser, AnUnknownMsgIdFollowedByNoiseWasAFalseStart) {
  // Real frames come back to back, so an unknown-id "frame" not followed by a start byte was noise
  // that happened to look like a header: it must not swallow the frame hidden behind it.
  const std::vector<std::uint8_t> false_start = {0xFE, 30, 0x00, 0x01, 0x01, 0xC8};  // v1, msgid 200: unknown
  const std::vector<std::uint8_t> filler(20, 0x33);
  Parser p;
  const auto r = parseAll(concat({false_start, heartbeatFrame(8), filler}), p);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].seq, 8);
  EXPECT_EQ(p.stats().unknown_msgid, 0u);
  EXPECT_EQ(p.stats().resync_bytes, false_start.size() + filler.size());
  // The same unknown frame followed by a start byte, or by the end of the stream, is a frame.
  const auto unknown = rawV2Frame(0x00BEEF, 0, {1, 2, 3});
  Parser q;
  EXPECT_EQ(parseAll(concat({unknown, heartbeatFrame(), unknown}), q).frames.size(), 1u);
  EXPECT_EQ(q.stats().unknown_msgid, 2u);
  EXPECT_EQ(q.stats().resync_bytes, 0u);
}

TEST(MavlinkParser, TruncatedFrameAtEndOfStream) {
  const auto hb = heartbeatFrame(2);
  const std::vector<std::uint8_t> half(hb.begin(), hb.begin() + 12);
  Parser p;
  RecordingSink sink;
  p.feed(concat({heartbeatFrame(1), half}), sink);
  EXPECT_EQ(sink.out.frames.size(), 1u);
  EXPECT_EQ(p.pendingBytes(), half.size());
  p.endOfStream(sink);
  EXPECT_EQ(sink.out.frames.size(), 1u);
  EXPECT_EQ(p.stats().truncated, 1u);
  EXPECT_EQ(p.pendingBytes(), 0u);
}

TEST(MavlinkParser, FrameCutShortMidStreamLosesOnlyItself) {
  const auto a = heartbeatFrame(1);
  const std::vector<std::uint8_t> cut(a.begin(), a.begin() + 15);
  Parser p;
  const auto r = parseAll(concat({cut, heartbeatFrame(2), heartbeatFrame(3), heartbeatFrame(4)}), p);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[0].seq, 2);
  EXPECT_EQ(r.frames[2].seq, 4);
  EXPECT_EQ(p.stats().crc_fail, 1u);
}

TEST(MavlinkParser, EndOfStreamRecoversFramesHiddenInALongFalseStart) {
  // A false start claiming 255 bytes, then two real frames, then the stream ends: the frames are
  // held back until endOfStream() says no more bytes will come.
  const std::vector<std::uint8_t> false_start = {0xFD, 255, 0x00, 0x00, 0x00, 0x01, 0x01, 0x1E, 0x00, 0x00};
  Parser p;
  RecordingSink sink;
  p.feed(concat({false_start, heartbeatFrame(5), heartbeatFrame(6)}), sink);
  EXPECT_TRUE(sink.out.frames.empty());
  p.endOfStream(sink);
  ASSERT_EQ(sink.out.frames.size(), 2u);
  EXPECT_EQ(sink.out.frames[0].seq, 5);
  EXPECT_EQ(sink.out.frames[1].seq, 6);
  EXPECT_EQ(p.stats().truncated, 1u);
}

TEST(MavlinkParser, ParsesSignatureBlock) {
  FrameEncoder enc(3, 4);
  SigningKey key;
  key.bytes.fill(0x42);
  enc.enableSigning(key, 9);
  enc.setSigningClock(0x0000ABCDEF012345ULL);
  std::vector<std::uint8_t> out(kMaxFrameLen);
  out.resize(enc.encode(Heartbeat{}, out));
  Parser p;
  const auto r = parseAll(out, p);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_TRUE(r.frames[0].is_signed);
  EXPECT_EQ(r.frames[0].signature.link_id, 9);
  EXPECT_EQ(r.frames[0].signature.timestamp_10us, 0x0000ABCDEF012345ULL);
  EXPECT_EQ(r.frames[0].signedPart().size(), out.size() - kSignatureLen);
  EXPECT_EQ(p.stats().signed_frames, 1u);
}

TEST(MavlinkParser, LargestFrameFits) {
  FrameEncoder enc(1, 1);
  enc.enableSigning(SigningKey{{1}}, 0);
  std::vector<std::uint8_t> payload(kMaxPayloadLen, 0x77);
  std::vector<std::uint8_t> out(kMaxFrameLen);
  ASSERT_EQ(enc.encode(253, payload, out), kMaxFrameLen);
  Parser p;
  const auto r = parseAll(out, p);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].payload_len, 255);
  EXPECT_EQ(r.frames[0].raw_len, kMaxFrameLen);
}

TEST(MavlinkParser, TlogTimestampsAreNotParsedAsFrames) {
  // Timestamps full of start bytes: in .tlog mode they are record headers, never frame starts.
  std::vector<std::uint8_t> bytes;
  const std::uint64_t stamps[] = {0xFDFEFDFEFDFEFDFEULL, 0x0005FD00FE00FD01ULL, 0x00000000000000FDULL};
  for (int i = 0; i < 3; ++i) {
    for (int b = 7; b >= 0; --b) bytes.push_back(static_cast<std::uint8_t>(stamps[i] >> (8 * b)));
    const auto f = heartbeatFrame(static_cast<std::uint8_t>(i));
    bytes.insert(bytes.end(), f.begin(), f.end());
  }
  Parser p(StreamFormat::kTlog);
  const auto r = parseAll(bytes, p);
  ASSERT_EQ(r.frames.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(r.frames[i].seq, i);
    EXPECT_EQ(r.frames[i].tlog_time_us, stamps[i]);
  }
  EXPECT_EQ(p.stats().resync_bytes, 0u);
  EXPECT_EQ(p.stats().rejected(), 0u);

  // The same bytes read as a raw stream trip over the timestamps.
  Parser raw;
  parseAll(bytes, raw);
  EXPECT_GT(raw.stats().rejected() + raw.stats().resync_bytes, 0u);
}

TEST(MavlinkParser, TlogResynchronisesAfterACorruptRecord) {
  std::vector<std::uint8_t> bytes;
  std::size_t corrupt_len = 0;
  for (int i = 0; i < 4; ++i) {
    for (int b = 0; b < 8; ++b) bytes.push_back(static_cast<std::uint8_t>(0x10 + b));
    auto f = heartbeatFrame(static_cast<std::uint8_t>(i));
    if (i == 1) {
      f[12] ^= 0xFF;  // payload damaged: the CRC fails
      corrupt_len = f.size();
    }
    bytes.insert(bytes.end(), f.begin(), f.end());
  }
  Parser p(StreamFormat::kTlog);
  const auto r = parseAll(bytes, p);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[1].seq, 2);
  EXPECT_EQ(r.frames[2].seq, 3);
  EXPECT_EQ(r.frames[1].tlog_time_us, 0u);  // found by hunting: its record header was skipped
  EXPECT_NE(r.frames[2].tlog_time_us, 0u);  // back in step
  EXPECT_EQ(p.stats().crc_fail, 1u);
  // After the failed start byte: the rest of that frame and the next record's timestamp.
  EXPECT_EQ(p.stats().resync_bytes, corrupt_len - 1 + 8);
}

TEST(MavlinkParser, ResetDropsAPartialFrameWithoutCounting) {
  const auto hb = heartbeatFrame();
  Parser p;
  RecordingSink sink;
  p.feed(std::span<const std::uint8_t>(hb).first(10), sink);
  EXPECT_EQ(p.pendingBytes(), 10u);
  p.reset();
  EXPECT_EQ(p.pendingBytes(), 0u);
  p.feed(hb, sink);
  EXPECT_EQ(sink.out.frames.size(), 1u);
  EXPECT_EQ(p.stats().rejected(), 0u);
}

std::vector<std::uint8_t> messyStream() {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::uint8_t> s;
  const std::vector<std::uint8_t> v1 = {0xFE, 0x09, 0x05, 0x01, 0x01, 0x00, 0x78, 0x56, 0x34,
                                        0x12, 0x02, 0x0C, 0x81, 0x04, 0x03, 0xD3, 0x40};
  for (int i = 0; i < 200; ++i) {
    switch (i % 7) {
      case 0: s = concat({s, heartbeatFrame(static_cast<std::uint8_t>(i))}); break;
      case 1: s = concat({s, attitudeFrame(static_cast<float>(i % 3))}); break;
      case 2: s = concat({s, v1}); break;
      case 3: s = concat({s, rawV2Frame(0x00ABCD, 1, {1, 2, 3})}); break;
      case 4: {
        auto f = heartbeatFrame();
        f[11] ^= 1;
        s = concat({s, f});
        break;
      }
      case 5:
        for (int k = 0; k < 13; ++k) s.push_back(static_cast<std::uint8_t>(byte(rng)));
        break;
      case 6: {
        auto f = attitudeFrame(1.0f);
        s.insert(s.end(), f.begin(), f.begin() + 7);
        break;
      }
    }
  }
  return s;
}

TEST(MavlinkParser, ByteAtATimeAndAnyChunkingGiveTheSameResult) {
  const auto stream = messyStream();
  Parser whole;
  const auto expected = parseAll(stream, whole);
  ASSERT_GT(expected.frames.size(), 50u);
  ASSERT_GT(whole.stats().crc_fail, 0u);

  Parser bytewise;
  RecordingSink sink;
  for (std::uint8_t b : stream) bytewise.feed(b, sink);
  bytewise.endOfStream(sink);
  std::mt19937 rng(99);
  Parser chunked;
  RecordingSink sink2;
  for (std::size_t i = 0; i < stream.size();) {
    const std::size_t n = std::min<std::size_t>(stream.size() - i, 1 + rng() % 40);
    chunked.feed(std::span<const std::uint8_t>(stream).subspan(i, n), sink2);
    i += n;
  }
  chunked.endOfStream(sink2);
  for (const Recorded* r : {&sink.out, &sink2.out}) {
    ASSERT_EQ(r->frames.size(), expected.frames.size());
    for (std::size_t i = 0; i < r->frames.size(); ++i) {
      EXPECT_EQ(r->frames[i].rawBytes().size(), expected.frames[i].rawBytes().size());
      EXPECT_TRUE(std::equal(r->frames[i].rawBytes().begin(), r->frames[i].rawBytes().end(),
                             expected.frames[i].rawBytes().begin()));
    }
  }
  for (const Parser* q : {&bytewise, &chunked}) {
    EXPECT_EQ(q->stats().crc_fail, whole.stats().crc_fail);
    EXPECT_EQ(q->stats().resync_bytes, whole.stats().resync_bytes);
    EXPECT_EQ(q->stats().unknown_msgid, whole.stats().unknown_msgid);
    EXPECT_EQ(q->stats().bad_incompat, whole.stats().bad_incompat);
    EXPECT_EQ(q->stats().v1, whole.stats().v1);
    EXPECT_EQ(q->stats().v2, whole.stats().v2);
  }
}

TEST(MavlinkParser, RandomNoiseNeverProducesAFrameAndIsFullyAccounted) {
  std::mt19937 rng(7);
  std::vector<std::uint8_t> noise(100000);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  Parser p;
  const auto r = parseAll(noise, p);
  // A 16-bit CRC lets about one random candidate in 65536 through; 100 kB of noise has ~800 start
  // bytes, of which few pass the incompat check, so none is expected.
  EXPECT_TRUE(r.frames.empty());
  EXPECT_EQ(p.pendingBytes(), 0u);
  EXPECT_GT(p.stats().resync_bytes, 90000u);
}

class NullSink final : public FrameSink {
 public:
  void onFrame(const Frame& f) override { sum += f.msgid; }
  std::uint64_t sum = 0;
};

TEST(MavlinkParser, ParsingAllocatesNothing) {
  const auto bytes = test::readFile(std::string(GATSBI_SHARED_DIR) + "/data/mavlink/ardusub_log_tools_small.tlog");
  ASSERT_FALSE(bytes.empty());
  const auto messy = messyStream();
  Parser p(StreamFormat::kTlog);
  Parser q;
  NullSink sink;
  test::armAllocCounter(true);
  p.feed(bytes, sink);
  p.endOfStream(sink);
  q.feed(messy, sink);
  q.endOfStream(sink);
  test::armAllocCounter(false);
  EXPECT_EQ(test::allocCount(), 0u);
  EXPECT_GT(p.stats().frames_accepted, 30000u);
}

}  // namespace
}  // namespace gatsbi::mavlink
