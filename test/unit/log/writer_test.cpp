// FlightLogWriter: buffering, rejection when full, flushing, storage failures, no allocation.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "core/log/flight_log.hpp"
#include "test/unit/log/log_test_util.hpp"

namespace gatsbi::log {
namespace {

using test::MemoryStorage;

std::vector<std::string> textsIn(const std::vector<std::uint8_t>& bytes) {
  std::vector<std::string> out;
  for (const ReadItem& item : test::readAll(bytes)) {
    if (item.event != ReadEvent::kRecord) continue;
    const auto t = decodePayload<TextRecord>(item.record.payload);
    if (t) out.emplace_back(t->message);
  }
  return out;
}

TEST(LogWriter, FirstFlushWritesTheHeaderThenRecords) {
  MemoryStorage storage;
  std::vector<std::uint8_t> buffer(4096);
  FlightLogWriter w(storage, buffer, LogHeaderInfo{"build-1", 55, 3});
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w.pendingBytes(), headerBytes(LogHeaderInfo{"build-1", 55, 3}));
  EXPECT_TRUE(storage.bytes.empty()) << "nothing reaches storage before flush()";
  ASSERT_TRUE(w.writeText(100, Severity::kInfo, "hello"));
  ASSERT_TRUE(w.write(200, ErrorRecord{7, 1, "here"}));
  ASSERT_EQ(w.flush(), exec::IoStatus::kOk);
  EXPECT_EQ(w.pendingBytes(), 0u);
  EXPECT_EQ(storage.flush_calls, 1);
  EXPECT_EQ(storage.durable_bytes, storage.bytes.size());

  FlightLogReader r(storage.bytes);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.header().header.build_id, "build-1");
  EXPECT_EQ(r.header().header.created_us, 55);
  EXPECT_EQ(r.header().header.session_id, 3u);
  ReadItem a = r.next();
  ASSERT_EQ(a.event, ReadEvent::kRecord);
  EXPECT_EQ(a.record.type, static_cast<std::uint16_t>(RecordType::kText));
  EXPECT_EQ(a.record.timestamp_us, 100);
  ReadItem b = r.next();
  ASSERT_EQ(b.event, ReadEvent::kRecord);
  EXPECT_EQ(b.record.type, static_cast<std::uint16_t>(RecordType::kError));
  EXPECT_EQ(decodePayload<ErrorRecord>(b.record.payload)->place, "here");
  EXPECT_EQ(r.next().event, ReadEvent::kEnd);

  const WriterCounters& c = w.counters();
  EXPECT_EQ(c.records_written, 2u);
  EXPECT_EQ(c.bytes_written, storage.bytes.size());
  EXPECT_EQ(c.bytes_flushed, storage.bytes.size());
  EXPECT_EQ(c.flushes, 1u);
  EXPECT_EQ(c.records_dropped, 0u);
  EXPECT_EQ(c.storage_errors, 0u);
}

TEST(LogWriter, AFullBufferRejectsAndCountsWithoutLosingWhatIsBuffered) {
  MemoryStorage storage;
  std::vector<std::uint8_t> buffer(256);
  FlightLogWriter w(storage, buffer, LogHeaderInfo{"b", 0, 0});
  int accepted = 0;
  int rejected = 0;
  for (int i = 0; i < 50; ++i) {
    if (w.writeText(i, Severity::kInfo, "message " + std::to_string(i))) {
      ++accepted;
    } else {
      ++rejected;
    }
  }
  EXPECT_GT(accepted, 3);
  EXPECT_GT(rejected, 0);
  EXPECT_LE(w.pendingBytes(), w.capacityBytes());
  EXPECT_EQ(w.counters().records_written, static_cast<std::uint64_t>(accepted));
  EXPECT_EQ(w.counters().records_dropped, static_cast<std::uint64_t>(rejected));
  EXPECT_GT(w.counters().bytes_dropped, 0u);
  EXPECT_EQ(w.counters().high_water_bytes, w.pendingBytes());

  ASSERT_EQ(w.flush(), exec::IoStatus::kOk);
  const auto texts = textsIn(storage.bytes);
  ASSERT_EQ(texts.size(), static_cast<std::size_t>(accepted));
  for (int i = 0; i < accepted; ++i) EXPECT_EQ(texts[static_cast<std::size_t>(i)], "message " + std::to_string(i));

  // After a flush there is room again.
  EXPECT_TRUE(w.writeText(99, Severity::kInfo, "after"));
  ASSERT_EQ(w.flush(), exec::IoStatus::kOk);
  EXPECT_EQ(textsIn(storage.bytes).back(), "after");
}

TEST(LogWriter, PayloadAboveTheRecordLimitIsDropped) {
  MemoryStorage storage;
  std::vector<std::uint8_t> buffer(3 * kMaxRecordBytes);
  FlightLogWriter w(storage, buffer, LogHeaderInfo{"b", 0, 0});
  std::vector<std::uint8_t> big(kMaxPayloadBytes + 1, 0xAB);
  EXPECT_FALSE(w.append(RecordType::kBinary, 0, big));
  EXPECT_EQ(w.counters().records_dropped, 1u);
  EXPECT_TRUE(w.append(RecordType::kBinary, 0, std::span(big).first(kMaxPayloadBytes)));
  EXPECT_EQ(w.counters().records_written, 1u);
}

TEST(LogWriter, ABufferTooSmallForTheHeaderDropsEverything) {
  MemoryStorage storage;
  std::vector<std::uint8_t> buffer(10);
  FlightLogWriter w(storage, buffer, LogHeaderInfo{"build", 0, 0});
  EXPECT_FALSE(w.ok());
  EXPECT_FALSE(w.writeText(0, Severity::kInfo, "x"));
  EXPECT_EQ(w.counters().records_dropped, 1u);
  EXPECT_EQ(w.flush(), exec::IoStatus::kOk);
  EXPECT_TRUE(storage.bytes.empty());
}

TEST(LogWriter, AFailedAppendKeepsTheBytesAndTheRetryLosesAndDuplicatesNothing) {
  MemoryStorage storage;
  std::vector<std::uint8_t> buffer(4096);
  FlightLogWriter w(storage, buffer, LogHeaderInfo{"b", 0, 0});
  w.writeText(1, Severity::kInfo, "one");
  storage.fail_appends = 2;
  storage.fail_status = exec::IoStatus::kError;
  EXPECT_EQ(w.flush(), exec::IoStatus::kError);
  w.writeText(2, Severity::kInfo, "two");
  storage.fail_status = exec::IoStatus::kWouldBlock;
  EXPECT_EQ(w.flush(), exec::IoStatus::kWouldBlock);
  EXPECT_EQ(w.counters().storage_errors, 2u);
  EXPECT_EQ(w.counters().flushes, 0u);
  EXPECT_TRUE(storage.bytes.empty());
  w.writeText(3, Severity::kInfo, "three");
  ASSERT_EQ(w.flush(), exec::IoStatus::kOk);
  EXPECT_EQ(textsIn(storage.bytes), (std::vector<std::string>{"one", "two", "three"}));
  EXPECT_EQ(w.counters().flushes, 1u);
  EXPECT_EQ(w.counters().records_dropped, 0u);
}

TEST(LogWriter, AFailedStorageFlushIsRetriedWithoutAppendingAgain) {
  MemoryStorage storage;
  std::vector<std::uint8_t> buffer(4096);
  FlightLogWriter w(storage, buffer, LogHeaderInfo{"b", 0, 0});
  w.writeText(1, Severity::kInfo, "one");
  storage.fail_flushes = 1;
  EXPECT_EQ(w.flush(), exec::IoStatus::kError);
  EXPECT_EQ(storage.append_calls, 1);
  EXPECT_EQ(w.counters().storage_errors, 1u);
  EXPECT_EQ(w.pendingBytes(), 0u);
  ASSERT_EQ(w.flush(), exec::IoStatus::kOk);
  EXPECT_EQ(storage.append_calls, 1) << "nothing new to append";
  EXPECT_EQ(storage.flush_calls, 2) << "the sync is retried";
  EXPECT_EQ(storage.durable_bytes, storage.bytes.size());
  EXPECT_EQ(textsIn(storage.bytes), std::vector<std::string>{"one"});
  // An idle flush does not touch storage.
  ASSERT_EQ(w.flush(), exec::IoStatus::kOk);
  EXPECT_EQ(storage.flush_calls, 2);
}

TEST(LogWriter, ConfigIsSplitIntoPartsAllOrNothing) {
  std::string text;
  for (int i = 0; text.size() < 2 * FlightLogWriter::kConfigPartBytes + 100; ++i) {
    text += "key_" + std::to_string(i) + " = " + std::to_string(i * 3) + "\n";
  }
  MemoryStorage storage;
  std::vector<std::uint8_t> buffer(64 * 1024);
  FlightLogWriter w(storage, buffer, LogHeaderInfo{"b", 0, 0});
  EXPECT_EQ(w.writeConfig(5, text), 3u);
  ASSERT_EQ(w.flush(), exec::IoStatus::kOk);
  std::string joined;
  int parts = 0;
  for (const ReadItem& item : test::readAll(storage.bytes)) {
    if (item.event != ReadEvent::kRecord) continue;
    const auto c = decodePayload<ConfigRecord>(item.record.payload);
    ASSERT_TRUE(c);
    EXPECT_EQ(c->part, parts);
    EXPECT_EQ(c->parts, 3);
    joined.append(c->text);
    ++parts;
  }
  EXPECT_EQ(parts, 3);
  EXPECT_EQ(joined, text);

  std::vector<std::uint8_t> small(8 * 1024);
  MemoryStorage s2;
  FlightLogWriter w2(s2, small, LogHeaderInfo{"b", 0, 0});
  const std::size_t before = w2.pendingBytes();
  EXPECT_EQ(w2.writeConfig(5, text), 0u);
  EXPECT_EQ(w2.pendingBytes(), before) << "no part of a config that does not fit";
  EXPECT_EQ(w2.counters().records_dropped, 3u);
  EXPECT_EQ(w2.writeConfig(5, ""), 1u);
}

TEST(LogWriter, WritingAndFlushingAllocateNothing) {
  MemoryStorage storage;
  storage.bytes.reserve(1 << 20);  // the test storage must not allocate either
  std::vector<std::uint8_t> buffer(16 * 1024);
  FlightLogWriter w(storage, buffer, LogHeaderInfo{"b", 0, 0});
  const std::uint8_t blob[] = {1, 2, 3, 4, 5, 6, 7, 8};
  const std::uint64_t before = exec::allocationCount();
  for (int i = 0; i < 2000; ++i) {
    w.writeText(i, Severity::kDebug, "steady state");
    w.write(i, TaskCountersRecord{"task", 1, 2, 3, 4.0, 5, 6});
    w.write(i, BinaryRecord{1, blob});
    w.append(RecordType::kKv, i, blob);
    if (i % 50 == 0) w.flush();
  }
  w.flush();
  EXPECT_EQ(exec::allocationCount(), before);
  EXPECT_EQ(w.counters().records_dropped, 0u);
  EXPECT_EQ(w.counters().records_written, 8000u);
}

TEST(LogWriter, BufferSizeHelperCoversTwoFlushPeriods) {
  constexpr std::size_t b = FlightLogWriter::bufferBytesFor(100000, 10);
  static_assert(b >= 2 * 10000 + kMaxRecordBytes);
  EXPECT_GE(FlightLogWriter::bufferBytesFor(1000, 0), 1000u);
}

}  // namespace
}  // namespace gatsbi::log
