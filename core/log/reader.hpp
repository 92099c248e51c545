#pragma once
// FlightLogReader: walks a flight log held in memory (a byte span; the caller reads or maps the
// file). It never allocates, never reads outside the span and never returns bytes that fail their
// CRC as a record. Damage is reported as items in the stream:
//   kCorrupt   bytes that are not a valid record; the reader resynchronises on the next sync word
//              (or segment header) that validates, and says where and how many bytes it skipped;
//   kTornTail  the end of a segment (or of the file) is a cut-off record or header, or zero fill:
//              what a power cut during an append leaves behind. Expected, not an error.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/log/format.hpp"

namespace gatsbi::log {

enum class ReadEvent : std::uint8_t {
  kRecord,    // record is valid
  kSegment,   // another header: the log was reopened and appended to; header is valid
  kCorrupt,   // bytes [offset, offset + bytes) skipped; reason says what was wrong at offset
  kTornTail,  // bytes [offset, offset + bytes) are a cut-off record or header, or zero fill
  kEnd,       // no more bytes (returned again on every later call)
};

struct ReadItem {
  ReadEvent event = ReadEvent::kEnd;
  std::size_t offset = 0;  // where the item starts in the span
  std::size_t bytes = 0;   // how many bytes it covers
  RecordView record;       // kRecord
  LogHeader header;        // kSegment
  FrameStatus reason = FrameStatus::kOk;  // kCorrupt: what was wrong at offset; kTornTail: kIncomplete
};

struct ReaderStats {
  std::uint64_t records = 0;
  std::uint64_t segments = 0;         // valid headers, the first one included
  std::uint64_t corrupt_regions = 0;
  std::uint64_t corrupt_bytes = 0;
  std::uint64_t torn_tails = 0;       // at the end of the file or before a later segment
  std::uint64_t torn_bytes = 0;
  bool tail_torn = false;             // the file itself ends in a torn tail
  std::size_t first_corrupt_offset = 0;  // valid when corrupt_regions > 0
};

class FlightLogReader {
 public:
  explicit FlightLogReader(std::span<const std::uint8_t> bytes);

  // The first header. When its status is not kOk, next() returns kEnd straight away.
  const HeaderParse& header() const { return header_; }
  bool ok() const { return header_.status == HeaderStatus::kOk; }

  ReadItem next();

  const ReaderStats& stats() const { return stats_; }
  std::size_t offset() const { return pos_; }

 private:
  // Offset of the next valid record or segment header at or after from, or bytes_.size().
  std::size_t findNextValid(std::size_t from) const;
  ReadItem damaged(FrameStatus reason);

  std::span<const std::uint8_t> bytes_;
  HeaderParse header_;
  std::size_t pos_ = 0;
  ReaderStats stats_;
};

// True when bytes could be the beginning of a record or header cut off by the end of the data
// (or is nothing but zero fill), i.e. a tear rather than corruption.
bool looksTorn(std::span<const std::uint8_t> bytes);

}  // namespace gatsbi::log
