// Unsigned parser: arbitrary bytes, as raw stream and as .tlog, fed whole and in pieces. Checks the
// parser's own invariants; a crash or a sanitizer report is the finding.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "drivers/mavlink/crc.hpp"
#include "drivers/mavlink/message_table.hpp"
#include "drivers/mavlink/parser.hpp"

namespace {

namespace mav = gatsbi::mavlink;

void require(bool ok) {
  if (!ok) std::abort();
}

class CheckingSink final : public mav::FrameSink {
 public:
  void onFrame(const mav::Frame& f) override {
    ++frames;
    require(f.raw_len <= mav::kMaxFrameLen);
    require(mav::findMessage(f.msgid) != nullptr);
    require(f.raw[0] == (f.version == mav::Version::kV2 ? mav::kStxV2 : mav::kStxV1));
    for (std::size_t i = f.payload_len; i < f.payload.size(); ++i) require(f.payload[i] == 0);
    // The frame really does carry a valid checksum.
    const std::size_t header = f.version == mav::Version::kV2 ? mav::kHeaderLenV2 : mav::kHeaderLenV1;
    std::uint16_t crc = mav::crcX25(std::span<const std::uint8_t>(f.raw.data() + 1, header - 1 + f.payload_len));
    crc = mav::crcAccumulate(crc, mav::findMessage(f.msgid)->crc_extra);
    require(crc == f.checksum);
  }
  std::uint64_t frames = 0;
};

void run(const std::uint8_t* data, std::size_t size, mav::StreamFormat format) {
  const std::span<const std::uint8_t> bytes(data, size);
  mav::Parser whole(format);
  CheckingSink a;
  whole.feed(bytes, a);
  whole.endOfStream(a);
  require(whole.pendingBytes() == 0);
  require(a.frames == whole.stats().frames_accepted);

  // Splitting the input must not change the outcome.
  mav::Parser pieces(format);
  CheckingSink b;
  std::size_t at = 0;
  std::size_t step = 1;
  while (at < size) {
    const std::size_t n = std::min(step, size - at);
    pieces.feed(bytes.subspan(at, n), b);
    at += n;
    step = step * 3 % 61 + 1;
  }
  pieces.endOfStream(b);
  require(b.frames == a.frames);
  require(pieces.stats().crc_fail == whole.stats().crc_fail);
  require(pieces.stats().resync_bytes == whole.stats().resync_bytes);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  run(data, size, mav::StreamFormat::kRaw);
  run(data, size, mav::StreamFormat::kTlog);
  return 0;
}
