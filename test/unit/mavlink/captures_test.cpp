// Real traffic: the per-id counts, CRC failures and resync bytes of every capture in
// shared/data/mavlink must match its *.expected.json, for every id this build knows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <string_view>

#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/message_table.hpp"
#include "drivers/mavlink/messages.hpp"
#include "drivers/mavlink/parser.hpp"
#include "test/unit/mavlink/test_util.hpp"

namespace gatsbi::mavlink {
namespace {

struct Capture {
  const char* file;
  StreamFormat format;
};

std::string dataPath(const char* file) { return std::string(GATSBI_SHARED_DIR) + "/data/mavlink/" + file; }

class MavlinkCapture : public ::testing::TestWithParam<Capture> {};

TEST_P(MavlinkCapture, CountsMatchTheExpectedFile) {
  const Capture c = GetParam();
  const auto bytes = test::readFile(dataPath(c.file));
  const std::string json = test::readText(dataPath(c.file) + ".expected.json");
  ASSERT_FALSE(bytes.empty()) << c.file;
  ASSERT_FALSE(json.empty()) << c.file;

  Parser p(c.format);
  test::RecordingSink sink;
  p.feed(bytes, sink);
  p.endOfStream(sink);
  const ParserStats& s = p.stats();

  const auto expected = test::jsonCounts(json);
  ASSERT_FALSE(expected.empty());
  std::size_t known = 0;
  for (const auto& [id, count] : expected) {
    if (findMessage(id) == nullptr) continue;
    ++known;
    EXPECT_EQ(s.framesAccepted(id), count) << c.file << " msgid " << id;
  }
  // Every id in these captures is in our table, so the whole file is checked, and nothing is
  // accepted that the reference scanner did not find.
  EXPECT_EQ(known, expected.size());
  for (const MessageInfo& info : messageTable()) {
    if (s.framesAccepted(info.msgid) > 0) {
      EXPECT_TRUE(expected.count(info.msgid)) << "phantom msgid " << info.msgid;
    }
  }

  const long long crc_fail = test::jsonInt(json, "crc_fail");
  EXPECT_EQ(s.crc_fail, static_cast<std::uint64_t>(crc_fail < 0 ? 0 : crc_fail)) << c.file;
  const long long resync = test::jsonInt(json, "resync_bytes");
  EXPECT_EQ(s.resync_bytes, static_cast<std::uint64_t>(resync < 0 ? 0 : resync)) << c.file;
  EXPECT_EQ(static_cast<long long>(s.v2), test::jsonInt(json, "v2")) << c.file;
  EXPECT_EQ(static_cast<long long>(s.zero_trimmed), test::jsonInt(json, "v2_truncated_payload(zero-trim)")) << c.file;
  EXPECT_EQ(s.unknown_msgid, 0u);
  EXPECT_EQ(s.bad_incompat, 0u);
  EXPECT_EQ(s.truncated, 0u);
  EXPECT_EQ(s.v1, 0u);
  EXPECT_EQ(sink.out.frames.size(), s.frames_accepted);
}

TEST_P(MavlinkCapture, ByteAtATimeGivesTheSameCounts) {
  const Capture c = GetParam();
  const auto bytes = test::readFile(dataPath(c.file));
  Parser bulk(c.format);
  Parser bytewise(c.format);
  struct Null final : FrameSink {
    void onFrame(const Frame&) override {}
  } sink;
  bulk.feed(bytes, sink);
  bulk.endOfStream(sink);
  for (std::uint8_t b : bytes) bytewise.feed(b, sink);
  bytewise.endOfStream(sink);
  EXPECT_EQ(bulk.stats().accepted_by_index, bytewise.stats().accepted_by_index);
  EXPECT_EQ(bulk.stats().crc_fail, bytewise.stats().crc_fail);
  EXPECT_EQ(bulk.stats().resync_bytes, bytewise.stats().resync_bytes);
}

TEST_P(MavlinkCapture, TypedFramesReencodeByteForByte) {
  // Decoding a real frame and encoding it again with the same header must give the very bytes the
  // autopilot sent: same field layout, same zero-trimming, same CRC.
  const Capture c = GetParam();
  const auto bytes = test::readFile(dataPath(c.file));
  Parser p(c.format);
  test::RecordingSink sink;
  p.feed(bytes, sink);
  std::size_t checked = 0;
  std::set<std::uint32_t> ids;
  for (const Frame& f : sink.out.frames) {
    std::array<std::uint8_t, kMaxFrameLen> out{};
    FrameEncoder enc(f.sysid, f.compid);
    enc.setNextSequence(f.seq);
    std::size_t n = 0;
    const auto again = [&](auto msg) {
      if (!decode(f, msg)) return false;
      n = enc.encode(msg, out);
      return true;
    };
    const bool typed = again(Heartbeat{}) || again(SysStatus{}) || again(SystemTime{}) || again(Attitude{}) ||
                       again(LocalPositionNed{}) || again(GlobalPositionInt{}) || again(Timesync{}) ||
                       again(CommandLong{}) || again(CommandAck{}) || again(BatteryStatus{}) ||
                       again(HomePosition{}) || again(ExtendedSysState{}) || again(StatusText{});
    if (!typed) continue;
    ++checked;
    ids.insert(f.msgid);
    ASSERT_EQ(n, f.raw_len) << "msgid " << f.msgid;
    ASSERT_TRUE(std::equal(out.begin(), out.begin() + n, f.raw.begin())) << "msgid " << f.msgid;
  }
  EXPECT_GT(checked, 1000u);
  EXPECT_GE(ids.size(), 8u);
}

INSTANTIATE_TEST_SUITE_P(SharedData, MavlinkCapture,
                         ::testing::Values(Capture{"ardusub_log_tools_small.tlog", StreamFormat::kTlog},
                                           Capture{"node-mavlink_mavlink-v2-3412-packets.bin", StreamFormat::kRaw}),
                         [](const auto& info) {
                           return info.param.format == StreamFormat::kTlog ? std::string("ardusub_tlog")
                                                                           : std::string("px4_raw");
                         });

std::vector<Frame> framesOf(const char* file, StreamFormat format, test::Recorded* rejects = nullptr) {
  const auto bytes = test::readFile(dataPath(file));
  Parser p(format);
  test::RecordingSink sink;
  p.feed(bytes, sink);
  p.endOfStream(sink);
  if (rejects != nullptr) *rejects = sink.out;
  return sink.out.frames;
}

TEST(MavlinkCaptures, TheFourCrcFailuresAreTheCameraMessages) {
  test::Recorded r;
  framesOf("ardusub_log_tools_small.tlog", StreamFormat::kTlog, &r);
  std::multiset<std::uint32_t> failed;
  for (const auto& [reason, msgid] : r.rejects) {
    if (reason == RejectReason::kCrcFail) failed.insert(msgid);
  }
  // CAMERA_INFORMATION, CAMERA_SETTINGS, CAMERA_CAPTURE_STATUS, VIDEO_STREAM_INFORMATION from a camera
  // built against older definitions.
  EXPECT_EQ(failed, (std::multiset<std::uint32_t>{259, 260, 262, 269}));
}

TEST(MavlinkCaptures, TlogRecordTimestampsAreKept) {
  const auto frames = framesOf("ardusub_log_tools_small.tlog", StreamFormat::kTlog);
  ASSERT_FALSE(frames.empty());
  std::uint64_t previous = 0;
  std::size_t stamped = 0;
  for (const Frame& f : frames) {
    if (f.tlog_time_us == 0) continue;  // the few frames found by hunting after a CRC failure
    ++stamped;
    EXPECT_GT(f.tlog_time_us, 1'500'000'000'000'000ULL);  // after 2017
    EXPECT_LT(f.tlog_time_us, 2'000'000'000'000'000ULL);
    EXPECT_GE(f.tlog_time_us + 1'000'000, previous);  // recorded in order (allowing 1 s of jitter)
    previous = std::max(previous, f.tlog_time_us);
  }
  EXPECT_GE(stamped, frames.size() - 4);
}

TEST(MavlinkCaptures, Px4TrafficDecodesToPlausibleValues) {
  const auto frames = framesOf("node-mavlink_mavlink-v2-3412-packets.bin", StreamFormat::kRaw);
  int seen = 0;
  for (const Frame& f : frames) {
    Heartbeat hb;
    GlobalPositionInt gp;
    Attitude att;
    BatteryStatus bat;
    SysStatus sys;
    HomePosition home;
    ExtendedSysState ess;
    if (decode(f, hb)) {
      EXPECT_EQ(hb.autopilot, 12);  // MAV_AUTOPILOT_PX4
      EXPECT_EQ(hb.mavlink_version, 3);
      ++seen;
    } else if (decode(f, gp)) {
      EXPECT_NEAR(gp.lat_dege7 * 1e-7, 37.83, 0.01);
      EXPECT_NEAR(gp.lon_dege7 * 1e-7, -122.51, 0.01);
      EXPECT_LT(gp.hdg_cdeg, 36000);
    } else if (decode(f, att)) {
      EXPECT_LE(std::fabs(att.roll_rad), 3.1416f);
      EXPECT_LE(std::fabs(att.yaw_rad), 3.1416f);
    } else if (decode(f, bat)) {
      EXPECT_EQ(bat.voltages_mv[0], 4050);  // per cell
      EXPECT_EQ(bat.voltages_mv[9], 65535);  // cell not present
      EXPECT_EQ(bat.temperature_cdegc, 32767);  // unknown
      EXPECT_EQ(bat.battery_remaining_pct, 100);
      ++seen;
    } else if (decode(f, sys)) {
      EXPECT_EQ(sys.voltage_battery_mv, 16200);  // 4 cells x 4050 mV
      ++seen;
    } else if (decode(f, home)) {
      EXPECT_NEAR(home.latitude_dege7 * 1e-7, 37.83, 0.01);
      const float qn = home.q[0] * home.q[0] + home.q[1] * home.q[1] + home.q[2] * home.q[2] + home.q[3] * home.q[3];
      EXPECT_NEAR(qn, 1.0f, 1e-3f);
      ++seen;
    } else if (decode(f, ess)) {
      EXPECT_EQ(ess.landed_state, 1);  // MAV_LANDED_STATE_ON_GROUND
    }
  }
  EXPECT_GT(seen, 20);
}

TEST(MavlinkCaptures, ArduSubTrafficDecodesToPlausibleValues) {
  const auto frames = framesOf("ardusub_log_tools_small.tlog", StreamFormat::kTlog);
  bool version_text = false;
  std::uint16_t sys_voltage_mv = 0;
  std::uint16_t battery_voltage_mv = 0;
  int acks = 0;
  for (const Frame& f : frames) {
    StatusText t;
    SysStatus sys;
    BatteryStatus bat;
    CommandAck ack;
    if (decode(f, t)) {
      if (t.textView().find("ArduSub V4.1.1") != std::string_view::npos) version_text = true;
    } else if (decode(f, sys) && f.sysid == 1 && f.compid == 1) {
      sys_voltage_mv = sys.voltage_battery_mv;
    } else if (decode(f, bat) && f.sysid == 1 && f.compid == 1) {
      battery_voltage_mv = bat.voltages_mv[0];
      EXPECT_EQ(bat.voltages_mv[1], 65535);
    } else if (decode(f, ack)) {
      EXPECT_LE(ack.result, 9);  // a MAV_RESULT
      ++acks;
    }
  }
  EXPECT_TRUE(version_text);
  // Two messages, two layouts, one battery: the pack voltage agrees.
  EXPECT_GT(sys_voltage_mv, 12000);
  EXPECT_NEAR(sys_voltage_mv, battery_voltage_mv, 50);
  EXPECT_EQ(acks, 9);
}

}  // namespace
}  // namespace gatsbi::mavlink
