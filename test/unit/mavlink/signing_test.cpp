#include <gtest/gtest.h>

#include <array>
#include <string_view>
#include <vector>

#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/parser.hpp"
#include "drivers/mavlink/signing.hpp"
#include "test/unit/mavlink/test_util.hpp"

namespace gatsbi::mavlink {
namespace {

SigningKey testKey(std::uint8_t seed = 0x11) {
  SigningKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(seed + 3 * i);
  return k;
}

// Encodes msg signed (or not) and parses it back into a Frame.
template <class M>
Frame makeFrame(const M& msg, const SigningKey* key, std::uint64_t timestamp_10us, std::uint8_t link_id = 0,
                std::uint8_t sysid = 1, std::uint8_t compid = 1) {
  FrameEncoder enc(sysid, compid);
  if (key != nullptr) enc.enableSigning(*key, link_id);
  enc.setSigningClock(timestamp_10us);
  std::array<std::uint8_t, kMaxFrameLen> out{};
  const std::size_t n = enc.encode(msg, out);
  test::RecordingSink sink;
  Parser p;
  p.feed(std::span<const std::uint8_t>(out.data(), n), sink);
  EXPECT_EQ(sink.out.frames.size(), 1u);
  return sink.out.frames.empty() ? Frame{} : sink.out.frames[0];
}

TEST(MavlinkSigning, AcceptsAGoodSignature) {
  const SigningKey key = testKey();
  SignatureVerifier v(key);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 1000)), SignatureCheck::kAccepted);
  EXPECT_EQ(v.stats().accepted, 1u);
  EXPECT_EQ(v.localTimestamp(), 1000u);
  EXPECT_EQ(v.streamCount(), 1u);
}

TEST(MavlinkSigning, RejectsAWrongKeyAndATamperedSignature) {
  const SigningKey key = testKey();
  const SigningKey other = testKey(0x22);
  SignatureVerifier v(key);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &other, 1000)), SignatureCheck::kBadSignature);
  Frame f = makeFrame(Heartbeat{}, &key, 2000);
  f.signature.hash[5] ^= 0x01;
  EXPECT_EQ(v.check(f), SignatureCheck::kBadSignature);
  // The signature covers the timestamp: moving it breaks the signature.
  Frame g = makeFrame(Heartbeat{}, &key, 3000);
  g.signature.timestamp_10us += 1;
  EXPECT_EQ(v.check(g), SignatureCheck::kBadSignature);
  EXPECT_EQ(v.stats().bad_signature, 3u);
  EXPECT_EQ(v.streamCount(), 0u);  // forged frames create no stream
}

TEST(MavlinkSigning, RejectsReplaysAndOlderTimestampsOnAStream) {
  const SigningKey key = testKey();
  SignatureVerifier v(key);
  const Frame f = makeFrame(Heartbeat{}, &key, 5000);
  EXPECT_EQ(v.check(f), SignatureCheck::kAccepted);
  EXPECT_EQ(v.check(f), SignatureCheck::kReplay);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 4999)), SignatureCheck::kReplay);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 5001)), SignatureCheck::kAccepted);
  EXPECT_EQ(v.stats().replay, 2u);
}

TEST(MavlinkSigning, StreamsAreSysidCompidAndLink) {
  const SigningKey key = testKey();
  SignatureVerifier v(key);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 9000, /*link=*/0)), SignatureCheck::kAccepted);
  // Same timestamp on another link or from another component is a different stream.
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 9000, /*link=*/1)), SignatureCheck::kAccepted);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 9000, 0, 1, /*compid=*/2)), SignatureCheck::kAccepted);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 9000, 0, /*sysid=*/2, 1)), SignatureCheck::kAccepted);
  EXPECT_EQ(v.streamCount(), 4u);
}

TEST(MavlinkSigning, RejectsANewStreamMoreThanAMinuteOld) {
  const SigningKey key = testKey();
  SignatureVerifier v(key);
  v.advanceLocalTimestamp(100'000'000);  // injected clock
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 100'000'000 - kMaxNewStreamLag10us - 1)), SignatureCheck::kStale);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 100'000'000 - kMaxNewStreamLag10us, 1)), SignatureCheck::kAccepted);
  EXPECT_EQ(v.stats().stale, 1u);
  // The local timestamp follows accepted traffic forward, never back.
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 200'000'000, 2)), SignatureCheck::kAccepted);
  EXPECT_EQ(v.localTimestamp(), 200'000'000u);
  v.advanceLocalTimestamp(5);
  EXPECT_EQ(v.localTimestamp(), 200'000'000u);
}

TEST(MavlinkSigning, UnsignedFramesWhenSigningIsRequired) {
  const SigningKey key = testKey();
  SignatureVerifier strict(key);
  EXPECT_EQ(strict.check(makeFrame(Heartbeat{}, nullptr, 0)), SignatureCheck::kRejectedUnsigned);
  EXPECT_EQ(strict.stats().rejected_unsigned, 1u);
  // RADIO_STATUS comes from radios that cannot sign; it is let through by default.
  const std::array<std::uint8_t, 9> radio{1, 2, 3, 4, 5, 6, 7, 8, 9};
  FrameEncoder enc(51, 68);
  std::array<std::uint8_t, kMaxFrameLen> out{};
  const std::size_t n = enc.encode(kMsgIdRadioStatus, radio, out);
  test::RecordingSink sink;
  Parser p;
  p.feed(std::span<const std::uint8_t>(out.data(), n), sink);
  ASSERT_EQ(sink.out.frames.size(), 1u);
  EXPECT_EQ(strict.check(sink.out.frames[0]), SignatureCheck::kAcceptedUnsigned);

  VerifierConfig lax;
  lax.require_signed = false;
  SignatureVerifier permissive(key, lax);
  EXPECT_EQ(permissive.check(makeFrame(Heartbeat{}, nullptr, 0)), SignatureCheck::kAcceptedUnsigned);
  // Even when unsigned frames are allowed, a signed frame must be genuine.
  const SigningKey wrong = testKey(0x33);
  EXPECT_EQ(permissive.check(makeFrame(Heartbeat{}, &wrong, 10)), SignatureCheck::kBadSignature);
}

TEST(MavlinkSigning, AForgedFrameCannotAdvanceAStream) {
  const SigningKey key = testKey();
  SignatureVerifier v(key);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 100)), SignatureCheck::kAccepted);
  const SigningKey attacker = testKey(0x44);
  Frame forged = makeFrame(Heartbeat{}, &attacker, 1'000'000);
  EXPECT_EQ(v.check(forged), SignatureCheck::kBadSignature);
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 101)), SignatureCheck::kAccepted);
}

TEST(MavlinkSigning, StreamTableOverflowIsRejectedAndCounted) {
  const SigningKey key = testKey();
  SignatureVerifier v(key);
  for (std::size_t i = 0; i < kMaxSigningStreams; ++i) {
    ASSERT_EQ(v.check(makeFrame(Heartbeat{}, &key, 10, 0, static_cast<std::uint8_t>(i + 1))), SignatureCheck::kAccepted);
  }
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 10, 0, 200)), SignatureCheck::kStreamTableFull);
  EXPECT_EQ(v.stats().stream_table_full, 1u);
  // Known streams keep working.
  EXPECT_EQ(v.check(makeFrame(Heartbeat{}, &key, 11, 0, 1)), SignatureCheck::kAccepted);
}

TEST(MavlinkSigning, EncoderAndVerifierAgreeOverManyFrames) {
  const SigningKey key = testKey();
  FrameEncoder enc(1, 1);
  enc.enableSigning(key, 3);
  SignatureVerifier v(key);
  Parser p;
  struct Check final : FrameSink {
    SignatureVerifier* v;
    int accepted = 0;
    void onFrame(const Frame& f) override { accepted += v->check(f) == SignatureCheck::kAccepted; }
  } sink;
  sink.v = &v;
  std::array<std::uint8_t, kMaxFrameLen> out{};
  for (int i = 0; i < 100; ++i) {
    enc.setSigningClock(static_cast<std::uint64_t>(i / 10));  // a coarse clock: the encoder keeps stamps unique
    Attitude a;
    a.time_boot_ms = static_cast<std::uint32_t>(i);
    const std::size_t n = enc.encode(a, out);
    p.feed(std::span<const std::uint8_t>(out.data(), n), sink);
  }
  EXPECT_EQ(sink.accepted, 100);
  EXPECT_EQ(v.stats().rejected(), 0u);
}

std::span<const std::uint8_t> bytesOf(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(MavlinkSigningKey, ParsesRawAndHexKeys) {
  SigningKey k;
  std::array<std::uint8_t, 32> raw{};
  for (std::size_t i = 0; i < raw.size(); ++i) raw[i] = static_cast<std::uint8_t>(0xA0 + i);
  ASSERT_EQ(parseSigningKey(raw, k), KeyError::kOk);
  EXPECT_EQ(k.bytes, raw);

  const std::string hex = "000102030405060708090a0b0c0d0e0f101112131415161718191A1B1C1D1E1F";
  ASSERT_EQ(parseSigningKey(bytesOf(hex), k), KeyError::kOk);
  for (std::size_t i = 0; i < 32; ++i) EXPECT_EQ(k.bytes[i], i);
  ASSERT_EQ(parseSigningKey(bytesOf(hex + "\n"), k), KeyError::kOk);
  ASSERT_EQ(parseSigningKey(bytesOf(hex + "\r\n"), k), KeyError::kOk);
}

TEST(MavlinkSigningKey, RejectsMalformedKeysAndLeavesTheOutputAlone) {
  SigningKey k = testKey();
  const SigningKey before = k;
  EXPECT_EQ(parseSigningKey(bytesOf("abc"), k), KeyError::kWrongLength);
  EXPECT_EQ(parseSigningKey({}, k), KeyError::kWrongLength);
  EXPECT_EQ(parseSigningKey(std::vector<std::uint8_t>(33, 1), k), KeyError::kWrongLength);
  EXPECT_EQ(parseSigningKey(bytesOf(std::string(63, 'a')), k), KeyError::kWrongLength);
  EXPECT_EQ(parseSigningKey(bytesOf(std::string(62, 'a') + "zz"), k), KeyError::kBadHex);
  EXPECT_EQ(parseSigningKey(std::vector<std::uint8_t>(32, 0), k), KeyError::kAllZero);
  EXPECT_EQ(parseSigningKey(bytesOf(std::string(64, '0')), k), KeyError::kAllZero);
  EXPECT_EQ(k.bytes, before.bytes);
  EXPECT_STRNE(describe(KeyError::kBadHex), "ok");
}

TEST(MavlinkSigningKey, KeyFileMustBePrivate) {
  EXPECT_EQ(checkKeyFileMode(0100600), KeyFileModeError::kOk);  // regular file, rw-------
  EXPECT_EQ(checkKeyFileMode(0400), KeyFileModeError::kOk);
  EXPECT_EQ(checkKeyFileMode(0700), KeyFileModeError::kOk);
  EXPECT_EQ(checkKeyFileMode(0644), KeyFileModeError::kGroupOrOtherAccess);
  EXPECT_EQ(checkKeyFileMode(0640), KeyFileModeError::kGroupOrOtherAccess);
  EXPECT_EQ(checkKeyFileMode(0604), KeyFileModeError::kGroupOrOtherAccess);
  EXPECT_EQ(checkKeyFileMode(0620), KeyFileModeError::kGroupOrOtherAccess);  // group-writable is as bad
  EXPECT_EQ(checkKeyFileMode(0100666), KeyFileModeError::kGroupOrOtherAccess);
}

TEST(MavlinkSigningKey, TimestampEpochIs2015) {
  constexpr std::uint64_t kEpochUs = 1'420'070'400ULL * 1'000'000ULL;
  EXPECT_EQ(signingTimestampFromUnixUs(kEpochUs), 0u);
  EXPECT_EQ(signingTimestampFromUnixUs(kEpochUs + 1'000'000), 100'000u);
  EXPECT_EQ(signingTimestampFromUnixUs(kEpochUs + 19), 1u);
  EXPECT_EQ(signingTimestampFromUnixUs(0), 0u);
}

}  // namespace
}  // namespace gatsbi::mavlink
