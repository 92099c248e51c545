// Signed parser: arbitrary bytes through the parser and the signature verifier with a fixed key.
// Also re-signs every parsed frame with that key, so the verifier's accept path and its timestamp
// rules are reached, not only its reject path.
#include <array>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/parser.hpp"
#include "drivers/mavlink/signing.hpp"

namespace {

namespace mav = gatsbi::mavlink;

constexpr std::uint64_t kClockCap = (1ULL << 47) - 1;

void require(bool ok) {
  if (!ok) std::abort();
}

// The fuzz key: bytes 0x00..0x1f. Seeds under corpus/ are signed with it.
mav::SigningKey fuzzKey() {
  mav::SigningKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(i);
  return k;
}

class VerifyingSink final : public mav::FrameSink {
 public:
  explicit VerifyingSink(mav::SignatureVerifier& strict, mav::SignatureVerifier& resigned)
      : strict_(strict), resigned_(resigned), encoder_(1, 1) {
    encoder_.enableSigning(fuzzKey(), 5);
  }
  void onFrame(const mav::Frame& f) override {
    const mav::SignatureCheck c = strict_.check(f);
    if (c == mav::SignatureCheck::kAccepted) require(f.is_signed);
    if (!f.is_signed) require(c == mav::SignatureCheck::kRejectedUnsigned || c == mav::SignatureCheck::kAcceptedUnsigned);

    // Re-sign the payload; the timestamp comes from the frame so the fuzzer steers the clock.
    // Kept below 2^47 so that the strictly increasing stamps cannot run into the 48-bit ceiling.
    encoder_.setSigningClock((f.is_signed ? f.signature.timestamp_10us : f.seq) & kClockCap);
    std::array<std::uint8_t, mav::kMaxFrameLen> out{};
    const std::size_t n = encoder_.encode(f.msgid, f.receivedPayload(), out);
    require(n > 0);
    mav::Parser p;
    struct One final : mav::FrameSink {
      mav::SignatureVerifier* v = nullptr;
      int accepted = 0;
      void onFrame(const mav::Frame& g) override { accepted += v->check(g) == mav::SignatureCheck::kAccepted; }
    } one;
    one.v = &resigned_;
    p.feed(std::span<const std::uint8_t>(out.data(), n), one);
    // The encoder's stamps strictly increase, so every re-signed frame is fresh and authentic.
    require(one.accepted == 1);
  }

 private:
  mav::SignatureVerifier& strict_;
  mav::SignatureVerifier& resigned_;
  mav::FrameEncoder encoder_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  mav::SignatureVerifier strict(fuzzKey());
  mav::SignatureVerifier resigned(fuzzKey());
  if (size >= 6) {
    std::uint64_t local = 0;
    std::memcpy(&local, data, 6);
    strict.advanceLocalTimestamp(local);
  }
  VerifyingSink sink(strict, resigned);
  mav::Parser parser;
  parser.feed(std::span<const std::uint8_t>(data, size), sink);
  parser.endOfStream(sink);
  const mav::SigningStats& s = strict.stats();
  require(s.accepted + s.rejected() + s.accepted_unsigned == parser.stats().frames_accepted);
  require(strict.streamCount() <= mav::kMaxSigningStreams);
  return 0;
}
