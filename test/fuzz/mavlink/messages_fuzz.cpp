// Typed decoders: every decoder reads the input as a payload (any length), and what it decoded must
// survive an encode/decode round trip unchanged. Also runs every frame the parser finds in the
// input through the decoder of its id.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "drivers/mavlink/messages.hpp"
#include "drivers/mavlink/parser.hpp"

namespace {

namespace mav = gatsbi::mavlink;

void require(bool ok) {
  if (!ok) std::abort();
}

template <mav::Message M>
void roundTrip(std::span<const std::uint8_t> payload) {
  M m{};
  mav::decodePayload(payload, m);
  std::array<std::uint8_t, M::kMaxPayloadLen> buf{};
  require(mav::encodePayload(m, buf) == M::kMaxPayloadLen);
  // Bitwise: NaN payloads must come back as the same NaN bits.
  std::array<std::uint8_t, M::kMaxPayloadLen> expected{};
  std::memcpy(expected.data(), payload.data(), std::min(payload.size(), expected.size()));
  require(buf == expected);
  M again{};
  mav::decodePayload(buf, again);
  std::array<std::uint8_t, M::kMaxPayloadLen> buf2{};
  require(mav::encodePayload(again, buf2) == M::kMaxPayloadLen);
  require(buf2 == buf);
}

void allDecoders(std::span<const std::uint8_t> p) {
  roundTrip<mav::Heartbeat>(p);
  roundTrip<mav::SysStatus>(p);
  roundTrip<mav::SystemTime>(p);
  roundTrip<mav::Attitude>(p);
  roundTrip<mav::LocalPositionNed>(p);
  roundTrip<mav::GlobalPositionInt>(p);
  roundTrip<mav::Timesync>(p);
  roundTrip<mav::CameraTrigger>(p);
  roundTrip<mav::CommandLong>(p);
  roundTrip<mav::CommandAck>(p);
  roundTrip<mav::SetPositionTargetLocalNed>(p);
  roundTrip<mav::PositionTargetLocalNed>(p);
  roundTrip<mav::BatteryStatus>(p);
  roundTrip<mav::HomePosition>(p);
  roundTrip<mav::ExtendedSysState>(p);
  mav::StatusText t{};
  mav::decodePayload(p, t);
  require(t.textView().size() <= mav::StatusText::kTextLen);
  roundTrip<mav::StatusText>(p);
  roundTrip<mav::Odometry>(p);
}

class DecodingSink final : public mav::FrameSink {
 public:
  void onFrame(const mav::Frame& f) override { allDecoders(f.receivedPayload()); }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  allDecoders(bytes.first(std::min<std::size_t>(size, mav::kMaxPayloadLen)));
  DecodingSink sink;
  mav::Parser parser;
  parser.feed(bytes, sink);
  parser.endOfStream(sink);
  return 0;
}
