// FlightLogReader on clean, torn, corrupt and hostile input.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/log/flight_log.hpp"
#include "test/unit/log/log_test_util.hpp"

namespace gatsbi::log {
namespace {

using test::buildLog;
using test::readAll;

std::vector<ReadItem> itemsOf(const std::vector<ReadItem>& all, ReadEvent e) {
  std::vector<ReadItem> out;
  std::copy_if(all.begin(), all.end(), std::back_inserter(out), [e](const ReadItem& i) { return i.event == e; });
  return out;
}

std::string messageOf(const ReadItem& item) {
  const auto t = decodePayload<TextRecord>(item.record.payload);
  return t ? std::string(t->message) : std::string("<undecodable>");
}

// Items tile the span: each starts where the previous ended, and the last one ends at the end.
void expectContiguous(const std::vector<ReadItem>& items, std::size_t first, std::size_t size) {
  std::size_t pos = first;
  for (const ReadItem& i : items) {
    if (i.event == ReadEvent::kEnd) {
      EXPECT_EQ(i.offset, size);
      break;
    }
    EXPECT_EQ(i.offset, pos);
    EXPECT_GT(i.bytes, 0u);
    pos = i.offset + i.bytes;
  }
  EXPECT_EQ(pos, size);
}

TEST(LogReader, EmptyFileHasAReason) {
  FlightLogReader r({});
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.header().status, HeaderStatus::kEmpty);
  EXPECT_EQ(r.next().event, ReadEvent::kEnd);
  EXPECT_EQ(r.next().event, ReadEvent::kEnd);
  EXPECT_FALSE(describe(HeaderStatus::kEmpty).empty());
}

TEST(LogReader, HeaderOnlyIsACleanEmptyLog) {
  const auto log = buildLog(0);
  ASSERT_EQ(log.bytes.size(), log.header_bytes);
  FlightLogReader r(log.bytes);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.header().header.build_id, "test-build");
  EXPECT_EQ(r.next().event, ReadEvent::kEnd);
  EXPECT_EQ(r.stats().records, 0u);
  EXPECT_EQ(r.stats().segments, 1u);
  EXPECT_FALSE(r.stats().tail_torn);
  EXPECT_EQ(r.stats().corrupt_regions, 0u);
}

TEST(LogReader, WrongMagicAndWrongVersionStopWithAReason) {
  auto log = buildLog(3);
  auto magic = log.bytes;
  magic[0] = 'g';
  FlightLogReader m(magic);
  EXPECT_EQ(m.header().status, HeaderStatus::kBadMagic);
  EXPECT_EQ(m.next().event, ReadEvent::kEnd);

  auto version = log.bytes;
  version[8] = 9;
  FlightLogReader v(version);
  EXPECT_EQ(v.header().status, HeaderStatus::kUnsupportedVersion);
  EXPECT_EQ(v.header().found_version, 9);
  EXPECT_EQ(v.next().event, ReadEvent::kEnd);

  auto crc = log.bytes;
  crc[log.header_bytes - 6] ^= 1;  // inside the build id
  FlightLogReader c(crc);
  EXPECT_EQ(c.header().status, HeaderStatus::kBadCrc);
  EXPECT_EQ(c.next().event, ReadEvent::kEnd);
}

TEST(LogReader, CleanLogReadsBackEveryRecordInOrder) {
  const auto log = buildLog(40);
  const auto items = readAll(log.bytes);
  const auto records = itemsOf(items, ReadEvent::kRecord);
  ASSERT_EQ(records.size(), 40u);
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(records[i].offset, log.offsets[i]);
    EXPECT_EQ(records[i].record.timestamp_us, static_cast<exec::TimeUs>(1000 + i));
    EXPECT_EQ(messageOf(records[i]), log.messages[i]);
  }
  EXPECT_EQ(items.size(), 41u);
  expectContiguous(items, log.header_bytes, log.bytes.size());
  FlightLogReader r(log.bytes);
  while (r.next().event != ReadEvent::kEnd) {
  }
  EXPECT_EQ(r.stats().records, 40u);
  EXPECT_FALSE(r.stats().tail_torn);
  EXPECT_EQ(r.stats().torn_tails, 0u);
}

TEST(LogReader, TornTailAtEveryByteOffsetOfTheLastRecord) {
  const auto log = buildLog(12);
  const std::size_t last = log.offsets[11];
  const std::size_t end = log.offsets[12];
  for (std::size_t cut = last; cut < end; ++cut) {
    const std::vector<std::uint8_t> torn(log.bytes.begin(), log.bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    FlightLogReader r(torn);
    ASSERT_TRUE(r.ok());
    std::vector<ReadItem> items;
    for (ReadItem i = r.next(); i.event != ReadEvent::kEnd; i = r.next()) items.push_back(i);
    const auto records = itemsOf(items, ReadEvent::kRecord);
    ASSERT_EQ(records.size(), 11u) << "cut " << cut;
    for (std::size_t k = 0; k < records.size(); ++k) EXPECT_EQ(messageOf(records[k]), log.messages[k]);
    EXPECT_EQ(r.stats().corrupt_regions, 0u) << "cut " << cut;
    if (cut == last) {
      EXPECT_FALSE(r.stats().tail_torn);
      EXPECT_EQ(items.size(), 11u);
    } else {
      EXPECT_TRUE(r.stats().tail_torn) << "cut " << cut;
      ASSERT_EQ(items.size(), 12u);
      EXPECT_EQ(items.back().event, ReadEvent::kTornTail);
      EXPECT_EQ(items.back().offset, last);
      EXPECT_EQ(items.back().bytes, cut - last);
      EXPECT_EQ(r.stats().torn_bytes, cut - last);
    }
  }
}

TEST(LogReader, TornTailAcrossSeveralRecordsOfOneFlush) {
  // A power cut during one append can cut it anywhere: every complete record before the cut reads.
  const auto log = buildLog(30);
  for (std::size_t cut = log.offsets[20]; cut <= log.bytes.size(); ++cut) {
    const std::vector<std::uint8_t> torn(log.bytes.begin(), log.bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    const auto items = readAll(torn);
    const std::size_t complete = static_cast<std::size_t>(
        std::upper_bound(log.offsets.begin(), log.offsets.end(), cut) - log.offsets.begin() - 1);
    EXPECT_EQ(itemsOf(items, ReadEvent::kRecord).size(), complete) << cut;
    EXPECT_TRUE(itemsOf(items, ReadEvent::kCorrupt).empty()) << cut;
    expectContiguous(items, log.header_bytes, torn.size());
  }
}

TEST(LogReader, CrcMismatchInTheMiddleIsReportedAndSkipped) {
  const auto log = buildLog(20);
  const std::size_t k = 9;
  const std::size_t start = log.offsets[k];
  const std::size_t size = log.offsets[k + 1] - start;
  // Damage every byte of record k in turn (sync, type, timestamp, length, payload, CRC).
  for (std::size_t b = start; b < start + size; ++b) {
    auto bad = log.bytes;
    bad[b] ^= 0x40;
    FlightLogReader r(bad);
    std::vector<ReadItem> items;
    for (ReadItem i = r.next(); i.event != ReadEvent::kEnd; i = r.next()) items.push_back(i);
    const auto corrupt = itemsOf(items, ReadEvent::kCorrupt);
    ASSERT_EQ(corrupt.size(), 1u) << "byte " << b;
    EXPECT_EQ(corrupt[0].offset, start);
    EXPECT_EQ(corrupt[0].bytes, size) << "exactly record " << k << " is skipped";
    EXPECT_NE(corrupt[0].reason, FrameStatus::kOk);
    const auto records = itemsOf(items, ReadEvent::kRecord);
    ASSERT_EQ(records.size(), 19u);
    for (std::size_t i = 0; i < records.size(); ++i) {
      EXPECT_EQ(messageOf(records[i]), log.messages[i < k ? i : i + 1]);
    }
    EXPECT_EQ(r.stats().corrupt_regions, 1u);
    EXPECT_EQ(r.stats().corrupt_bytes, size);
    EXPECT_EQ(r.stats().first_corrupt_offset, start);
    EXPECT_FALSE(r.stats().tail_torn);
  }
}

TEST(LogReader, PayloadDamageIsReportedAsACrcMismatch) {
  const auto log = buildLog(5);
  auto bad = log.bytes;
  bad[log.offsets[2] + kRecordHeadBytes + 3] ^= 0xFF;
  const auto corrupt = itemsOf(readAll(bad), ReadEvent::kCorrupt);
  ASSERT_EQ(corrupt.size(), 1u);
  EXPECT_EQ(corrupt[0].reason, FrameStatus::kBadCrc);
}

TEST(LogReader, InsertedGarbageIsSkippedAndCounted) {
  const auto log = buildLog(10);
  std::mt19937 rng(7);
  std::vector<std::uint8_t> garbage(37);
  for (auto& g : garbage) g = static_cast<std::uint8_t>(rng());
  garbage[5] = 0xA5;  // a sync word that does not start a valid record
  garbage[6] = 0x5A;
  auto bytes = log.bytes;
  bytes.insert(bytes.begin() + static_cast<std::ptrdiff_t>(log.offsets[4]), garbage.begin(), garbage.end());
  const auto items = readAll(bytes);
  const auto corrupt = itemsOf(items, ReadEvent::kCorrupt);
  ASSERT_EQ(corrupt.size(), 1u);
  EXPECT_EQ(corrupt[0].offset, log.offsets[4]);
  EXPECT_EQ(corrupt[0].bytes, garbage.size());
  EXPECT_EQ(itemsOf(items, ReadEvent::kRecord).size(), 10u);
  expectContiguous(items, log.header_bytes, bytes.size());
}

TEST(LogReader, GarbageAtTheEndThatIsNotATearIsCorrupt) {
  const auto log = buildLog(4);
  auto bytes = log.bytes;
  for (int i = 0; i < 50; ++i) bytes.push_back(static_cast<std::uint8_t>(0x30 + i % 10));
  FlightLogReader r(bytes);
  while (r.next().event != ReadEvent::kEnd) {
  }
  EXPECT_EQ(r.stats().records, 4u);
  EXPECT_EQ(r.stats().corrupt_regions, 1u);
  EXPECT_EQ(r.stats().corrupt_bytes, 50u);
  EXPECT_FALSE(r.stats().tail_torn);
}

TEST(LogReader, ZeroFillAfterAPowerCutIsATornTail) {
  const auto log = buildLog(6);
  auto bytes = log.bytes;
  bytes.resize(bytes.size() + 4096, 0);
  FlightLogReader r(bytes);
  while (r.next().event != ReadEvent::kEnd) {
  }
  EXPECT_EQ(r.stats().records, 6u);
  EXPECT_TRUE(r.stats().tail_torn);
  EXPECT_EQ(r.stats().torn_bytes, 4096u);
  EXPECT_EQ(r.stats().corrupt_regions, 0u);
}

TEST(LogReader, ARestartedWriterAppendsANewSegment) {
  test::MemoryStorage storage;
  std::vector<std::uint8_t> buffer(4096);
  {
    FlightLogWriter w(storage, buffer, LogHeaderInfo{"first", 1, 1});
    w.writeText(10, Severity::kInfo, "a");
    w.writeText(11, Severity::kInfo, "b");
    w.flush();
  }
  // Power cut in the middle of the last record, then a restart appending to the same file.
  const std::size_t first_end = storage.bytes.size();
  storage.bytes.erase(storage.bytes.begin() + static_cast<std::ptrdiff_t>(first_end - 5), storage.bytes.end());
  {
    FlightLogWriter w(storage, buffer, LogHeaderInfo{"second", 2, 2});
    w.writeText(20, Severity::kInfo, "c");
    w.flush();
  }
  const auto items = readAll(storage.bytes);
  ASSERT_EQ(items.size(), 5u);
  EXPECT_EQ(items[0].event, ReadEvent::kRecord);
  EXPECT_EQ(messageOf(items[0]), "a");
  EXPECT_EQ(items[1].event, ReadEvent::kTornTail);
  EXPECT_EQ(items[1].reason, FrameStatus::kIncomplete);
  EXPECT_EQ(items[2].event, ReadEvent::kSegment);
  EXPECT_EQ(items[2].header.build_id, "second");
  EXPECT_EQ(items[2].header.session_id, 2u);
  EXPECT_EQ(items[3].event, ReadEvent::kRecord);
  EXPECT_EQ(messageOf(items[3]), "c");
  EXPECT_EQ(items[4].event, ReadEvent::kEnd);
  FlightLogReader r(storage.bytes);
  while (r.next().event != ReadEvent::kEnd) {
  }
  EXPECT_EQ(r.stats().segments, 2u);
  EXPECT_EQ(r.stats().torn_tails, 1u);
  EXPECT_FALSE(r.stats().tail_torn);
  EXPECT_EQ(r.stats().corrupt_regions, 0u);
}

TEST(LogReader, ACorruptSegmentHeaderIsSkippedAndItsRecordsStillRead) {
  test::MemoryStorage storage;
  std::vector<std::uint8_t> buffer(4096);
  {
    FlightLogWriter w(storage, buffer, LogHeaderInfo{"first", 1, 1});
    w.writeText(10, Severity::kInfo, "a");
    w.flush();
  }
  const std::size_t second = storage.bytes.size();
  {
    FlightLogWriter w(storage, buffer, LogHeaderInfo{"second", 2, 2});
    w.writeText(20, Severity::kInfo, "c");
    w.flush();
  }
  storage.bytes[second + 20] ^= 1;
  const auto items = readAll(storage.bytes);
  const auto corrupt = itemsOf(items, ReadEvent::kCorrupt);
  ASSERT_EQ(corrupt.size(), 1u);
  EXPECT_EQ(corrupt[0].offset, second);
  EXPECT_EQ(corrupt[0].reason, FrameStatus::kBadHeader);
  EXPECT_EQ(itemsOf(items, ReadEvent::kRecord).size(), 2u);
}

TEST(LogReader, RandomBytesAfterAHeaderNeverReadAsRecords) {
  const auto log = buildLog(0);
  std::mt19937_64 rng(12345);
  for (int trial = 0; trial < 2000; ++trial) {
    auto bytes = log.bytes;
    const std::size_t n = rng() % 600;
    for (std::size_t i = 0; i < n; ++i) bytes.push_back(static_cast<std::uint8_t>(rng()));
    // Make it adversarial: plant sync words followed by small plausible lengths.
    for (std::size_t i = log.header_bytes; i + kRecordHeadBytes < bytes.size(); i += 1 + rng() % 40) {
      bytes[i] = 0xA5;
      bytes[i + 1] = 0x5A;
      storeLe<std::uint32_t>(bytes.data() + i + 12, static_cast<std::uint32_t>(rng() % 64));
    }
    const auto items = readAll(bytes);
    EXPECT_TRUE(itemsOf(items, ReadEvent::kRecord).empty()) << "trial " << trial;
    expectContiguous(items, log.header_bytes, bytes.size());
  }
}

TEST(LogReader, SingleBitFlipsAnywhereNeverYieldARecordThatWasNotWritten) {
  const auto log = buildLog(8);
  std::set<std::pair<std::size_t, std::string>> written;
  for (std::size_t i = 0; i < 8; ++i) written.insert({log.offsets[i], log.messages[i]});
  for (std::size_t b = log.header_bytes; b < log.bytes.size(); ++b) {
    for (int bit = 0; bit < 8; bit += 3) {
      auto bad = log.bytes;
      bad[b] ^= static_cast<std::uint8_t>(1u << bit);
      const auto items = readAll(bad);
      const auto records = itemsOf(items, ReadEvent::kRecord);
      EXPECT_EQ(records.size(), 7u) << "byte " << b << " bit " << bit;
      for (const ReadItem& r : records) {
        EXPECT_TRUE(written.count({r.offset, messageOf(r)})) << "byte " << b << " bit " << bit;
      }
      expectContiguous(items, log.header_bytes, bad.size());
    }
  }
}

}  // namespace
}  // namespace gatsbi::log
