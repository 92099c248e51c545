// libFuzzer harness for the flight-log reader: any bytes, as a whole file. Besides "no crash, no
// out-of-bounds read" (ASan/UBSan), it checks the reader's promises and traps when one breaks:
// items tile the input without gaps or overlap, every record it returns re-validates on its own,
// and every known payload either decodes completely or is refused.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/log/flight_log.hpp"

namespace {

class TouchSink final : public gatsbi::log::FieldSink {
 public:
  void field(std::string_view name, const gatsbi::log::FieldValue& v) override {
    sum_ += name.size() + v.u + static_cast<std::uint64_t>(v.i) + v.str.size() + v.bytes.size();
    for (const char c : v.str) sum_ += static_cast<unsigned char>(c);
    for (const std::uint8_t b : v.bytes) sum_ += b;
    ++fields_;
  }
  std::size_t fields_ = 0;
  std::uint64_t sum_ = 0;
};

void check(bool ok) {
  if (!ok) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gatsbi::log;
  const std::span<const std::uint8_t> bytes(data, size);
  FlightLogReader reader(bytes);
  if (!reader.ok()) {
    check(reader.next().event == ReadEvent::kEnd);
    return 0;
  }
  std::size_t pos = reader.header().header.header_bytes;
  check(pos >= kMinHeaderBytes && pos <= size);
  for (std::size_t guard = 0;; ++guard) {
    check(guard <= size);  // every item covers at least one byte
    const ReadItem item = reader.next();
    if (item.event == ReadEvent::kEnd) {
      check(pos == size && item.offset == size);
      break;
    }
    check(item.offset == pos && item.bytes > 0 && item.bytes <= size - pos);
    pos += item.bytes;
    if (item.event == ReadEvent::kRecord) {
      const RecordParse again = parseRecord(bytes.subspan(item.offset, item.bytes));
      check(again.status == FrameStatus::kOk && again.bytes == item.bytes);
      if (const RecordSchema* s = findSchema(item.record.type)) {
        TouchSink sink;
        const bool decoded = s->decode(item.record.payload, sink);
        check(decoded ? sink.fields_ == s->columns.size() : sink.fields_ == 0);
      }
    } else if (item.event == ReadEvent::kSegment) {
      check(parseHeader(bytes.subspan(item.offset)).status == HeaderStatus::kOk);
    }
  }
  check(reader.next().event == ReadEvent::kEnd);
  return 0;
}
