#include <gtest/gtest.h>

#include <cstring>
#include <tuple>
#include <vector>

#include "drivers/mavlink/encoder.hpp"
#include "drivers/mavlink/message_table.hpp"
#include "drivers/mavlink/messages.hpp"
#include "drivers/mavlink/parser.hpp"
#include "test/unit/mavlink/test_util.hpp"

namespace gatsbi::mavlink {
namespace {

// A sample of every typed message with every field set to a distinct non-zero value, so a field
// written to the wrong place or dropped shows up.
template <class M>
M sample();

template <>
Heartbeat sample() {
  return Heartbeat{.type = 2, .autopilot = 12, .base_mode = 0x81, .custom_mode = 0xDEADBEEF, .system_status = 4, .mavlink_version = 3};
}
template <>
SysStatus sample() {
  SysStatus m;
  m.onboard_control_sensors_present = 0x01020304;
  m.onboard_control_sensors_enabled = 0x05060708;
  m.onboard_control_sensors_health = 0x090A0B0C;
  m.load_permille = 512;
  m.voltage_battery_mv = 16200;
  m.current_battery_10ma = -123;
  m.battery_remaining_pct = 77;
  m.drop_rate_comm_centipct = 3;
  m.errors_comm = 4;
  m.errors_count = {5, 6, 7, 8};
  m.onboard_control_sensors_present_extended = 1;
  m.onboard_control_sensors_enabled_extended = 2;
  m.onboard_control_sensors_health_extended = 3;
  return m;
}
template <>
SystemTime sample() {
  return SystemTime{.time_unix_us = 1'700'000'000'123'456ULL, .time_boot_ms = 98765};
}
template <>
Attitude sample() {
  return Attitude{.time_boot_ms = 1, .roll_rad = 0.1f, .pitch_rad = -0.2f, .yaw_rad = 3.1f,
                  .rollspeed_rad_s = 0.01f, .pitchspeed_rad_s = -0.02f, .yawspeed_rad_s = 0.03f};
}
template <>
LocalPositionNed sample() {
  return LocalPositionNed{.time_boot_ms = 2, .x_m = 1.5f, .y_m = -2.5f, .z_m = -10.0f, .vx_m_s = 0.5f, .vy_m_s = 0.25f, .vz_m_s = -0.125f};
}
template <>
GlobalPositionInt sample() {
  return GlobalPositionInt{.time_boot_ms = 3, .lat_dege7 = 473977418, .lon_dege7 = 85455939, .alt_msl_mm = 488000,
                           .relative_alt_mm = 12000, .vx_cm_s = -12, .vy_cm_s = 34, .vz_cm_s = -56, .hdg_cdeg = 27000};
}
template <>
Timesync sample() {
  return Timesync{.tc1_ns = -1234567890123LL, .ts1_ns = 9876543210987LL, .target_system = 1, .target_component = 190};
}
template <>
CameraTrigger sample() {
  return CameraTrigger{.time_us = 123456789012ULL, .seq = 42};
}
template <>
CommandLong sample() {
  return CommandLong{.target_system = 1, .target_component = 1, .command = 400, .confirmation = 2,
                     .params = {1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f}};
}
template <>
CommandAck sample() {
  return CommandAck{.command = 400, .result = 4, .progress_pct = 50, .result_param2 = -7, .target_system = 255, .target_component = 190};
}
template <>
SetPositionTargetLocalNed sample() {
  SetPositionTargetLocalNed m;
  m.time_boot_ms = 10;
  m.target_system = 1;
  m.target_component = 1;
  m.coordinate_frame = 1;
  m.type_mask = 0x0DF8;
  m.x_m = 1;
  m.y_m = 2;
  m.z_m = -3;
  m.vx_m_s = 0.1f;
  m.vy_m_s = 0.2f;
  m.vz_m_s = 0.3f;
  m.afx_m_s2 = 0.4f;
  m.afy_m_s2 = 0.5f;
  m.afz_m_s2 = 0.6f;
  m.yaw_rad = 1.57f;
  m.yaw_rate_rad_s = 0.7f;
  return m;
}
template <>
PositionTargetLocalNed sample() {
  PositionTargetLocalNed m;
  m.time_boot_ms = 11;
  m.coordinate_frame = 1;
  m.type_mask = 0x0FF8;
  m.x_m = 4;
  m.y_m = 5;
  m.z_m = -6;
  m.vx_m_s = 0.7f;
  m.vy_m_s = 0.8f;
  m.vz_m_s = 0.9f;
  m.afx_m_s2 = 1.1f;
  m.afy_m_s2 = 1.2f;
  m.afz_m_s2 = 1.3f;
  m.yaw_rad = -1.0f;
  m.yaw_rate_rad_s = -0.1f;
  return m;
}
template <>
BatteryStatus sample() {
  BatteryStatus m;
  m.id = 1;
  m.battery_function = 1;
  m.type = 3;
  m.temperature_cdegc = 2512;
  m.voltages_mv = {4050, 4051, 4052, 4053, 65535, 65535, 65535, 65535, 65535, 65535};
  m.current_battery_10ma = 1234;
  m.current_consumed_mah = 567;
  m.energy_consumed_hj = 890;
  m.battery_remaining_pct = 88;
  m.time_remaining_s = 600;
  m.charge_state = 1;
  m.voltages_ext_mv = {1, 2, 3, 4};
  m.mode = 2;
  m.fault_bitmask = 0x80000001;
  return m;
}
template <>
HomePosition sample() {
  HomePosition m;
  m.latitude_dege7 = 473977418;
  m.longitude_dege7 = 85455939;
  m.altitude_msl_mm = 488000;
  m.x_m = 0.5f;
  m.y_m = -0.5f;
  m.z_m = 0.25f;
  m.q = {1.f, 0.f, 0.f, 0.f};
  m.approach_x_m = 1;
  m.approach_y_m = 2;
  m.approach_z_m = 3;
  m.time_us = 55555;
  return m;
}
template <>
ExtendedSysState sample() {
  return ExtendedSysState{.vtol_state = 3, .landed_state = 2};
}
template <>
StatusText sample() {
  StatusText m;
  m.severity = 6;
  m.setText("GATSBI: inspection started");
  m.id = 7;
  m.chunk_seq = 1;
  return m;
}
template <>
Odometry sample() {
  Odometry m;
  m.time_us = 1'000'000;
  m.frame_id = 1;
  m.child_frame_id = 12;
  m.x_m = 1;
  m.y_m = 2;
  m.z_m = 3;
  m.q = {0.7071f, 0.f, 0.f, 0.7071f};
  m.vx_m_s = 0.1f;
  m.vy_m_s = 0.2f;
  m.vz_m_s = 0.3f;
  m.rollspeed_rad_s = 0.4f;
  m.pitchspeed_rad_s = 0.5f;
  m.yawspeed_rad_s = 0.6f;
  for (std::size_t i = 0; i < m.pose_covariance.size(); ++i) {
    m.pose_covariance[i] = 0.01f * static_cast<float>(i + 1);
    m.velocity_covariance[i] = -0.01f * static_cast<float>(i + 1);
  }
  m.reset_counter = 3;
  m.estimator_type = 2;
  m.quality_pct = 95;
  return m;
}

template <class M>
class MavlinkTypedMessage : public ::testing::Test {};
using AllMessages = ::testing::Types<Heartbeat, SysStatus, SystemTime, Attitude, LocalPositionNed, GlobalPositionInt,
                                     Timesync, CameraTrigger, CommandLong, CommandAck, SetPositionTargetLocalNed,
                                     PositionTargetLocalNed, BatteryStatus, HomePosition, ExtendedSysState,
                                     StatusText, Odometry>;
TYPED_TEST_SUITE(MavlinkTypedMessage, AllMessages);

TYPED_TEST(MavlinkTypedMessage, ConstantsAgreeWithTheMessageTable) {
  const MessageInfo* info = findMessage(TypeParam::kMsgId);
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->crc_extra, TypeParam::kCrcExtra);
  EXPECT_EQ(info->max_payload_len, TypeParam::kMaxPayloadLen);
  EXPECT_LE(TypeParam::kMinPayloadLen, TypeParam::kMaxPayloadLen);
}

TYPED_TEST(MavlinkTypedMessage, PayloadRoundTrip) {
  const TypeParam m = sample<TypeParam>();
  std::array<std::uint8_t, kMaxPayloadLen> buf{};
  ASSERT_EQ(encodePayload(m, buf), TypeParam::kMaxPayloadLen);
  TypeParam back{};
  decodePayload(std::span<const std::uint8_t>(buf.data(), TypeParam::kMaxPayloadLen), back);
  EXPECT_TRUE(back == m);
  // Too small a buffer is refused, not overrun.
  EXPECT_EQ(encodePayload(m, std::span<std::uint8_t>(buf.data(), TypeParam::kMaxPayloadLen - 1)), 0u);
}

TYPED_TEST(MavlinkTypedMessage, FrameRoundTripThroughEncoderAndParser) {
  const TypeParam m = sample<TypeParam>();
  for (bool sign : {false, true}) {
    FrameEncoder enc(42, 191);
    if (sign) enc.enableSigning(SigningKey{{9, 8, 7}}, 1);
    std::array<std::uint8_t, kMaxFrameLen> out{};
    const std::size_t n = enc.encode(m, out);
    ASSERT_GT(n, 0u);
    test::RecordingSink sink;
    Parser p;
    p.feed(std::span<const std::uint8_t>(out.data(), n), sink);
    ASSERT_EQ(sink.out.frames.size(), 1u);
    const Frame& f = sink.out.frames[0];
    EXPECT_EQ(f.msgid, TypeParam::kMsgId);
    EXPECT_EQ(f.sysid, 42);
    EXPECT_EQ(f.compid, 191);
    EXPECT_EQ(f.is_signed, sign);
    TypeParam back{};
    ASSERT_TRUE(decode(f, back));
    EXPECT_TRUE(back == m);
  }
}

TYPED_TEST(MavlinkTypedMessage, ExtensionsAndTrimmedBytesReadAsZero) {
  const TypeParam m = sample<TypeParam>();
  std::array<std::uint8_t, kMaxPayloadLen> buf{};
  ASSERT_EQ(encodePayload(m, buf), TypeParam::kMaxPayloadLen);
  // An older sender stops at the base length: decoding that gives the same base fields and zero
  // extensions, which is what re-encoding a base-length prefix yields too.
  TypeParam base{};
  decodePayload(std::span<const std::uint8_t>(buf.data(), TypeParam::kMinPayloadLen), base);
  std::array<std::uint8_t, kMaxPayloadLen> again{};
  ASSERT_EQ(encodePayload(base, again), TypeParam::kMaxPayloadLen);
  EXPECT_TRUE(std::equal(buf.begin(), buf.begin() + TypeParam::kMinPayloadLen, again.begin()));
  for (std::size_t i = TypeParam::kMinPayloadLen; i < TypeParam::kMaxPayloadLen; ++i) EXPECT_EQ(again[i], 0) << i;
  // A decoder handed more bytes than the definition ignores the rest.
  TypeParam longer{};
  decodePayload(std::span<const std::uint8_t>(buf.data(), kMaxPayloadLen), longer);
  EXPECT_TRUE(longer == m);
}

TEST(MavlinkMessages, DecodeRefusesAnotherMessage) {
  Frame f;
  f.msgid = Attitude::kMsgId;
  Heartbeat hb;
  hb.custom_mode = 77;
  EXPECT_FALSE(decode(f, hb));
  EXPECT_EQ(hb.custom_mode, 77u);
}

template <class M>
std::array<std::uint8_t, M::kMaxPayloadLen> bytesOf(const M& m) {
  std::array<std::uint8_t, M::kMaxPayloadLen> out{};
  EXPECT_EQ(encodePayload(m, out), M::kMaxPayloadLen);
  return out;
}

std::uint32_t u32At(std::span<const std::uint8_t> b, std::size_t at) {
  return b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (static_cast<std::uint32_t>(b[at + 3]) << 24);
}
float f32At(std::span<const std::uint8_t> b, std::size_t at) {
  float f;
  const std::uint32_t u = u32At(b, at);
  std::memcpy(&f, &u, 4);
  return f;
}

// Wire offsets from the definitions (fields sorted by size, extensions last), checked byte by byte.
TEST(MavlinkMessages, WireOrderHeartbeat) {
  const auto b = bytesOf(sample<Heartbeat>());
  const std::array<std::uint8_t, 9> expected = {0xEF, 0xBE, 0xAD, 0xDE, 2, 12, 0x81, 4, 3};
  EXPECT_EQ(b, expected);
}

TEST(MavlinkMessages, WireOrderCommandLong) {
  const auto b = bytesOf(sample<CommandLong>());
  EXPECT_EQ(f32At(b, 0), 1.f);   // param1 first
  EXPECT_EQ(f32At(b, 24), 7.f);  // param7
  EXPECT_EQ(b[28] | (b[29] << 8), 400);  // command
  EXPECT_EQ(b[30], 1);  // target_system
  EXPECT_EQ(b[31], 1);  // target_component
  EXPECT_EQ(b[32], 2);  // confirmation
}

TEST(MavlinkMessages, WireOrderGlobalPositionAndSetpoint) {
  const auto g = bytesOf(sample<GlobalPositionInt>());
  EXPECT_EQ(u32At(g, 4), 473977418u);
  EXPECT_EQ(g[26] | (g[27] << 8), 27000);  // hdg last
  const auto s = bytesOf(sample<SetPositionTargetLocalNed>());
  EXPECT_EQ(f32At(s, 4), 1.f);  // x after time_boot_ms
  EXPECT_EQ(f32At(s, 44), 0.7f);  // yaw_rate
  EXPECT_EQ(s[48] | (s[49] << 8), 0x0DF8);  // type_mask
  EXPECT_EQ(s[52], 1);  // coordinate_frame last
}

TEST(MavlinkMessages, WireOrderBatteryAndAck) {
  const auto b = bytesOf(sample<BatteryStatus>());
  EXPECT_EQ(b[10] | (b[11] << 8), 4050);  // voltages[0] after the 4-byte fields and temperature
  EXPECT_EQ(b[32], 1);  // id
  EXPECT_EQ(static_cast<std::int8_t>(b[35]), 88);  // battery_remaining ends the base
  EXPECT_EQ(u32At(b, 36), 600u);  // time_remaining: first extension
  EXPECT_EQ(u32At(b, 50), 0x80000001u);  // fault_bitmask last
  const auto a = bytesOf(sample<CommandAck>());
  EXPECT_EQ(a[2], 4);   // result
  EXPECT_EQ(a[3], 50);  // progress
  EXPECT_EQ(static_cast<std::int32_t>(u32At(a, 4)), -7);
  EXPECT_EQ(a[9], 190);
}

TEST(MavlinkMessages, OdometryCurrentAndLegacyLengths) {
  const Odometry m = sample<Odometry>();
  const auto b = bytesOf(m);
  ASSERT_EQ(b.size(), 233u);
  EXPECT_EQ(b[228], 1);   // frame_id
  EXPECT_EQ(b[229], 12);  // child_frame_id
  EXPECT_EQ(b[230], 3);   // reset_counter
  EXPECT_EQ(b[231], 2);   // estimator_type
  EXPECT_EQ(b[232], 95);  // quality
  // A sender built before the quality field sends 232 bytes; everything else is unchanged.
  Odometry legacy{};
  decodePayload(std::span<const std::uint8_t>(b.data(), Odometry::kLegacyPayloadLen), legacy);
  Odometry expected = m;
  expected.quality_pct = 0;
  EXPECT_TRUE(legacy == expected);
  // Through a real frame too: an old-definition 232-byte frame parses and decodes.
  const auto frame = test::rawV2Frame(Odometry::kMsgId, Odometry::kCrcExtra,
                                      std::vector<std::uint8_t>(b.begin(), b.begin() + Odometry::kLegacyPayloadLen));
  test::RecordingSink sink;
  Parser p;
  p.feed(frame, sink);
  ASSERT_EQ(sink.out.frames.size(), 1u);
  Odometry from_frame{};
  ASSERT_TRUE(decode(sink.out.frames[0], from_frame));
  EXPECT_TRUE(from_frame == expected);
}

TEST(MavlinkMessages, StatusTextHandlesFullLengthText) {
  StatusText t;
  const std::string fifty(50, 'x');
  EXPECT_TRUE(t.setText(fifty));
  EXPECT_EQ(t.textView(), fifty);
  EXPECT_FALSE(t.setText(fifty + "yz"));
  EXPECT_EQ(t.textView().size(), 50u);
  EXPECT_TRUE(t.setText("short"));
  EXPECT_EQ(t.textView(), "short");
  const auto b = bytesOf(t);
  EXPECT_EQ(b[1], 's');
}

}  // namespace
}  // namespace gatsbi::mavlink
