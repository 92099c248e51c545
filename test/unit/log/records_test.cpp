// Payload codecs generated from each record type's field list, and the schema table.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "core/log/flight_log.hpp"

namespace gatsbi::log {
namespace {

template <class R>
std::vector<std::uint8_t> encode(const R& r) {
  std::vector<std::uint8_t> out(kMaxPayloadBytes);
  const auto n = encodePayload(r, out);
  EXPECT_TRUE(n);
  out.resize(n.value_or(0));
  return out;
}

// Every strict prefix of a valid payload fails to decode (no partial records in a table).
template <class R>
void expectPrefixesFail(const std::vector<std::uint8_t>& payload) {
  for (std::size_t n = 0; n < payload.size(); ++n) {
    R r{};
    EXPECT_FALSE(decodePayload(std::span(payload).first(n), r)) << R::kName << " prefix " << n;
  }
}

TEST(LogRecords, TextRoundTrip) {
  const TextRecord in{Severity::kWarning, "battery low, returning"};
  const auto p = encode(in);
  EXPECT_EQ(p.size(), 1 + 2 + in.message.size());
  EXPECT_EQ(p.size(), payloadBytes(in));
  const auto out = decodePayload<TextRecord>(p);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->severity, Severity::kWarning);
  EXPECT_EQ(out->message, in.message);
  expectPrefixesFail<TextRecord>(p);
}

TEST(LogRecords, TaskCountersRoundTrip) {
  const TaskCountersRecord in{"map_integrate", 12345, 10, 9000, 123.25, 3, 1};
  const auto p = encode(in);
  EXPECT_EQ(p.size(), payloadBytes(in));
  const auto out = decodePayload<TaskCountersRecord>(p);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->task, "map_integrate");
  EXPECT_EQ(out->runs, 12345u);
  EXPECT_EQ(out->min_us, 10);
  EXPECT_EQ(out->max_us, 9000);
  EXPECT_EQ(out->mean_us, 123.25);
  EXPECT_EQ(out->overruns, 3u);
  EXPECT_EQ(out->slips, 1u);
  expectPrefixesFail<TaskCountersRecord>(p);
}

TEST(LogRecords, ErrorConfigKvBinaryRoundTrip) {
  const ErrorRecord e{17, 4, "link.rx"};
  const auto ep = encode(e);
  const auto eo = decodePayload<ErrorRecord>(ep);
  ASSERT_TRUE(eo);
  EXPECT_EQ(eo->code, 17u);
  EXPECT_EQ(eo->count, 4u);
  EXPECT_EQ(eo->place, "link.rx");
  expectPrefixesFail<ErrorRecord>(ep);

  const ConfigRecord c{1, 3, "[log]\nflush_rate_hz = 10\n"};
  const auto cp = encode(c);
  const auto co = decodePayload<ConfigRecord>(cp);
  ASSERT_TRUE(co);
  EXPECT_EQ(co->part, 1);
  EXPECT_EQ(co->parts, 3);
  EXPECT_EQ(co->text, c.text);
  expectPrefixesFail<ConfigRecord>(cp);

  const KvRecord k{"arena", "used=10"};
  const auto kp = encode(k);
  const auto ko = decodePayload<KvRecord>(kp);
  ASSERT_TRUE(ko);
  EXPECT_EQ(ko->key, "arena");
  EXPECT_EQ(ko->value, "used=10");
  expectPrefixesFail<KvRecord>(kp);

  const std::uint8_t blob[] = {0, 1, 2, 0xFF};
  const BinaryRecord b{0xDEADBEEFu, blob};
  const auto bp = encode(b);
  const auto bo = decodePayload<BinaryRecord>(bp);
  ASSERT_TRUE(bo);
  EXPECT_EQ(bo->tag, 0xDEADBEEFu);
  ASSERT_EQ(bo->data.size(), 4u);
  EXPECT_EQ(bo->data[3], 0xFF);
  expectPrefixesFail<BinaryRecord>(bp);
}

TEST(LogRecords, TrailingBytesFromANewerWriterAreIgnored) {
  auto p = encode(ErrorRecord{1, 2, "x"});
  p.push_back(0x55);
  p.push_back(0x66);
  const auto out = decodePayload<ErrorRecord>(p);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->place, "x");
}

TEST(LogRecords, EncodeFailsCleanlyWhenItDoesNotFit) {
  std::vector<std::uint8_t> small(5);
  EXPECT_FALSE(encodePayload(TextRecord{Severity::kInfo, "too long for five bytes"}, small));
  const std::string huge(kMaxFieldBytes + 1, 'x');
  std::vector<std::uint8_t> big(2 * kMaxFieldBytes);
  EXPECT_FALSE(encodePayload(KvRecord{"k", huge}, big));
  EXPECT_TRUE(encodePayload(KvRecord{"k", std::string_view(huge).substr(0, kMaxFieldBytes)}, big));
}

TEST(LogRecords, FieldNamesAreTheDocumentedColumns) {
  constexpr auto names = fieldNames<TaskCountersRecord>();
  const std::vector<std::string_view> expected = {"task", "runs", "min_us", "max_us", "mean_us", "overruns", "slips"};
  EXPECT_EQ(std::vector<std::string_view>(names.begin(), names.end()), expected);
  static_assert(fieldCount<TextRecord>() == 2);
  static_assert(fieldCount<ErrorRecord>() == 3);
}

class CollectSink final : public FieldSink {
 public:
  void field(std::string_view name, const FieldValue& v) override {
    names.emplace_back(name);
    values.push_back(v);
  }
  std::vector<std::string> names;
  std::vector<FieldValue> values;
};

TEST(LogSchema, TableCoversEveryTypeOnceWithItsColumns) {
  std::set<std::uint16_t> types;
  std::set<std::string_view> names;
  for (const RecordSchema& s : recordSchemas()) {
    EXPECT_TRUE(types.insert(s.type).second) << s.name;
    EXPECT_TRUE(names.insert(s.name).second) << s.name;
    EXPECT_EQ(findSchema(s.type), &s);
    EXPECT_FALSE(s.columns.empty());
    ASSERT_NE(s.decode, nullptr);
    CollectSink sink;
    EXPECT_FALSE(s.decode({}, sink)) << s.name << ": an empty payload is malformed";
    EXPECT_TRUE(sink.names.empty());
  }
  for (const auto t : {RecordType::kText, RecordType::kTaskCounters, RecordType::kError, RecordType::kConfig,
                       RecordType::kKv, RecordType::kBinary}) {
    EXPECT_NE(findSchema(static_cast<std::uint16_t>(t)), nullptr);
  }
  EXPECT_EQ(findSchema(0), nullptr);
  EXPECT_EQ(findSchema(0xFFFF), nullptr);
  EXPECT_EQ(findSchema(static_cast<std::uint16_t>(RecordType::kTaskCounters))->name, "task_counters");
}

TEST(LogSchema, DecodeToSinkEmitsEveryColumnInOrder) {
  const auto p = encode(TaskCountersRecord{"gtsp", 5, -1, 7, 2.5, 1, 2});
  const RecordSchema* s = findSchema(static_cast<std::uint16_t>(RecordType::kTaskCounters));
  ASSERT_NE(s, nullptr);
  CollectSink sink;
  ASSERT_TRUE(s->decode(p, sink));
  ASSERT_EQ(sink.names.size(), s->columns.size());
  for (std::size_t i = 0; i < sink.names.size(); ++i) EXPECT_EQ(sink.names[i], s->columns[i]);
  EXPECT_EQ(sink.values[0].kind, FieldKind::kString);
  EXPECT_EQ(sink.values[0].str, "gtsp");
  EXPECT_EQ(sink.values[1].kind, FieldKind::kUnsigned);
  EXPECT_EQ(sink.values[1].u, 5u);
  EXPECT_EQ(sink.values[2].kind, FieldKind::kSigned);
  EXPECT_EQ(sink.values[2].i, -1);
  EXPECT_EQ(sink.values[4].kind, FieldKind::kFloat);
  EXPECT_EQ(sink.values[4].f, 2.5);

  const auto t = encode(TextRecord{Severity::kCritical, "x"});
  CollectSink ts;
  ASSERT_TRUE(findSchema(1)->decode(t, ts));
  EXPECT_EQ(ts.values[0].kind, FieldKind::kSeverity);
  EXPECT_EQ(severityName(static_cast<Severity>(ts.values[0].u)), "critical");
  EXPECT_EQ(severityName(static_cast<Severity>(200)), "");
}

}  // namespace
}  // namespace gatsbi::log
