#include "core/log/reader.hpp"

#include <algorithm>
#include <cstring>

namespace gatsbi::log {
namespace {

constexpr std::uint8_t kSync0 = static_cast<std::uint8_t>(kSyncWord & 0xFFu);
constexpr std::uint8_t kSync1 = static_cast<std::uint8_t>(kSyncWord >> 8);

bool isSegmentHeader(std::span<const std::uint8_t> rest) {
  return startsWithMagic(rest) && parseHeader(rest).status == HeaderStatus::kOk;
}

}  // namespace

bool looksTorn(std::span<const std::uint8_t> bytes) {
  if (bytes.empty()) return false;
  if (std::all_of(bytes.begin(), bytes.end(), [](std::uint8_t b) { return b == 0; })) return true;
  if (parseRecord(bytes).status == FrameStatus::kIncomplete) return true;
  if (bytes[0] == kMagic[0]) return parseHeader(bytes).status == HeaderStatus::kTruncated;
  return false;
}

FlightLogReader::FlightLogReader(std::span<const std::uint8_t> bytes) : bytes_(bytes), header_(parseHeader(bytes)) {
  if (header_.status == HeaderStatus::kOk) {
    pos_ = header_.header.header_bytes;
    stats_.segments = 1;
  } else {
    pos_ = bytes_.size();
  }
}

std::size_t FlightLogReader::findNextValid(std::size_t from) const {
  const std::size_t size = bytes_.size();
  for (std::size_t p = from; p + 1 < size; ++p) {
    const std::uint8_t b = bytes_[p];
    if (b == kSync0 && bytes_[p + 1] == kSync1) {
      if (parseRecord(bytes_.subspan(p)).status == FrameStatus::kOk) return p;
    } else if (b == kMagic[0]) {
      if (isSegmentHeader(bytes_.subspan(p))) return p;
    }
  }
  return size;
}

ReadItem FlightLogReader::damaged(FrameStatus reason) {
  const std::size_t next = findNextValid(pos_ + 1);
  ReadItem item;
  item.offset = pos_;
  item.bytes = next - pos_;
  item.reason = reason;
  const bool at_end = next == bytes_.size();
  // A tear is only possible where writing stopped: at the end of the file, or just before the
  // header of a later segment (the executive restarted after a power cut).
  const bool before_segment = !at_end && startsWithMagic(bytes_.subspan(next));
  if ((at_end || before_segment) && looksTorn(bytes_.subspan(pos_, item.bytes))) {
    item.event = ReadEvent::kTornTail;
    item.reason = FrameStatus::kIncomplete;  // whatever the bytes look like, writing stopped inside them
    ++stats_.torn_tails;
    stats_.torn_bytes += item.bytes;
    stats_.tail_torn = at_end;
  } else {
    item.event = ReadEvent::kCorrupt;
    if (stats_.corrupt_regions == 0) stats_.first_corrupt_offset = pos_;
    ++stats_.corrupt_regions;
    stats_.corrupt_bytes += item.bytes;
  }
  pos_ = next;
  return item;
}

ReadItem FlightLogReader::next() {
  if (pos_ >= bytes_.size()) {
    ReadItem end;
    end.offset = bytes_.size();
    return end;
  }
  const std::span<const std::uint8_t> rest = bytes_.subspan(pos_);
  if (startsWithMagic(rest)) {
    const HeaderParse h = parseHeader(rest);
    if (h.status != HeaderStatus::kOk) return damaged(FrameStatus::kBadHeader);
    ReadItem item;
    item.event = ReadEvent::kSegment;
    item.offset = pos_;
    item.bytes = h.header.header_bytes;
    item.header = h.header;
    ++stats_.segments;
    pos_ += item.bytes;
    return item;
  }
  const RecordParse r = parseRecord(rest);
  if (r.status != FrameStatus::kOk) return damaged(r.status);
  ReadItem item;
  item.event = ReadEvent::kRecord;
  item.offset = pos_;
  item.bytes = r.bytes;
  item.record = r.record;
  ++stats_.records;
  pos_ += r.bytes;
  return item;
}

}  // namespace gatsbi::log
