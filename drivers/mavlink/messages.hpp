#pragma once
// The typed message subset GATSBI uses, from common.xml. Fields are listed here in the order of the
// definition; the wire order (sorted by type size, extensions last) lives in messages.cpp. Units are
// the ones MAVLink defines, and names say them. Frames are MAVLink's own (mostly NED); converting
// to ENU is the link layer's job, not this one's.
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "drivers/mavlink/frame.hpp"

namespace gatsbi::mavlink {

template <class M>
concept Message = requires {
  { M::kMsgId } -> std::convertible_to<std::uint32_t>;
  { M::kCrcExtra } -> std::convertible_to<std::uint8_t>;
  { M::kMinPayloadLen } -> std::convertible_to<std::size_t>;
  { M::kMaxPayloadLen } -> std::convertible_to<std::size_t>;
};

struct Heartbeat {
  static constexpr std::uint32_t kMsgId = 0;
  static constexpr std::uint8_t kCrcExtra = 50;
  static constexpr std::size_t kMinPayloadLen = 9;
  static constexpr std::size_t kMaxPayloadLen = 9;
  std::uint8_t type = 0;       // MAV_TYPE
  std::uint8_t autopilot = 0;  // MAV_AUTOPILOT
  std::uint8_t base_mode = 0;  // MAV_MODE_FLAG bits
  std::uint32_t custom_mode = 0;
  std::uint8_t system_status = 0;  // MAV_STATE
  std::uint8_t mavlink_version = 3;
  bool operator==(const Heartbeat&) const = default;
};

struct SysStatus {
  static constexpr std::uint32_t kMsgId = 1;
  static constexpr std::uint8_t kCrcExtra = 124;
  static constexpr std::size_t kMinPayloadLen = 31;
  static constexpr std::size_t kMaxPayloadLen = 43;
  std::uint32_t onboard_control_sensors_present = 0;
  std::uint32_t onboard_control_sensors_enabled = 0;
  std::uint32_t onboard_control_sensors_health = 0;
  std::uint16_t load_permille = 0;       // d%: 1000 = 100 % of the main loop
  std::uint16_t voltage_battery_mv = 0;  // UINT16_MAX: unknown
  std::int16_t current_battery_10ma = 0; // cA; -1: unknown
  std::int8_t battery_remaining_pct = 0; // -1: unknown
  std::uint16_t drop_rate_comm_centipct = 0;  // c%
  std::uint16_t errors_comm = 0;
  std::array<std::uint16_t, 4> errors_count{};
  // extensions
  std::uint32_t onboard_control_sensors_present_extended = 0;
  std::uint32_t onboard_control_sensors_enabled_extended = 0;
  std::uint32_t onboard_control_sensors_health_extended = 0;
  bool operator==(const SysStatus&) const = default;
};

struct SystemTime {
  static constexpr std::uint32_t kMsgId = 2;
  static constexpr std::uint8_t kCrcExtra = 137;
  static constexpr std::size_t kMinPayloadLen = 12;
  static constexpr std::size_t kMaxPayloadLen = 12;
  std::uint64_t time_unix_us = 0;
  std::uint32_t time_boot_ms = 0;
  bool operator==(const SystemTime&) const = default;
};

struct Attitude {
  static constexpr std::uint32_t kMsgId = 30;
  static constexpr std::uint8_t kCrcExtra = 39;
  static constexpr std::size_t kMinPayloadLen = 28;
  static constexpr std::size_t kMaxPayloadLen = 28;
  std::uint32_t time_boot_ms = 0;
  float roll_rad = 0;
  float pitch_rad = 0;
  float yaw_rad = 0;
  float rollspeed_rad_s = 0;
  float pitchspeed_rad_s = 0;
  float yawspeed_rad_s = 0;
  bool operator==(const Attitude&) const = default;
};

struct LocalPositionNed {
  static constexpr std::uint32_t kMsgId = 32;
  static constexpr std::uint8_t kCrcExtra = 185;
  static constexpr std::size_t kMinPayloadLen = 28;
  static constexpr std::size_t kMaxPayloadLen = 28;
  std::uint32_t time_boot_ms = 0;
  float x_m = 0;
  float y_m = 0;
  float z_m = 0;
  float vx_m_s = 0;
  float vy_m_s = 0;
  float vz_m_s = 0;
  bool operator==(const LocalPositionNed&) const = default;
};

struct GlobalPositionInt {
  static constexpr std::uint32_t kMsgId = 33;
  static constexpr std::uint8_t kCrcExtra = 104;
  static constexpr std::size_t kMinPayloadLen = 28;
  static constexpr std::size_t kMaxPayloadLen = 28;
  std::uint32_t time_boot_ms = 0;
  std::int32_t lat_dege7 = 0;
  std::int32_t lon_dege7 = 0;
  std::int32_t alt_msl_mm = 0;
  std::int32_t relative_alt_mm = 0;
  std::int16_t vx_cm_s = 0;  // north
  std::int16_t vy_cm_s = 0;  // east
  std::int16_t vz_cm_s = 0;  // down
  std::uint16_t hdg_cdeg = 0;  // UINT16_MAX: unknown
  bool operator==(const GlobalPositionInt&) const = default;
};

struct Timesync {
  static constexpr std::uint32_t kMsgId = 111;
  static constexpr std::uint8_t kCrcExtra = 34;
  static constexpr std::size_t kMinPayloadLen = 16;
  static constexpr std::size_t kMaxPayloadLen = 18;
  std::int64_t tc1_ns = 0;  // 0 in a request
  std::int64_t ts1_ns = 0;
  // extensions
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  bool operator==(const Timesync&) const = default;
};

struct CameraTrigger {
  static constexpr std::uint32_t kMsgId = 112;
  static constexpr std::uint8_t kCrcExtra = 174;
  static constexpr std::size_t kMinPayloadLen = 12;
  static constexpr std::size_t kMaxPayloadLen = 12;
  std::uint64_t time_us = 0;
  std::uint32_t seq = 0;
  bool operator==(const CameraTrigger&) const = default;
};

struct CommandLong {
  static constexpr std::uint32_t kMsgId = 76;
  static constexpr std::uint8_t kCrcExtra = 152;
  static constexpr std::size_t kMinPayloadLen = 33;
  static constexpr std::size_t kMaxPayloadLen = 33;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint16_t command = 0;  // MAV_CMD
  std::uint8_t confirmation = 0;
  std::array<float, 7> params{};  // param1 .. param7
  bool operator==(const CommandLong&) const = default;
};

struct CommandAck {
  static constexpr std::uint32_t kMsgId = 77;
  static constexpr std::uint8_t kCrcExtra = 143;
  static constexpr std::size_t kMinPayloadLen = 3;
  static constexpr std::size_t kMaxPayloadLen = 10;
  std::uint16_t command = 0;
  std::uint8_t result = 0;  // MAV_RESULT
  // extensions
  std::uint8_t progress_pct = 0;
  std::int32_t result_param2 = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  bool operator==(const CommandAck&) const = default;
};

struct SetPositionTargetLocalNed {
  static constexpr std::uint32_t kMsgId = 84;
  static constexpr std::uint8_t kCrcExtra = 143;
  static constexpr std::size_t kMinPayloadLen = 53;
  static constexpr std::size_t kMaxPayloadLen = 53;
  std::uint32_t time_boot_ms = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t coordinate_frame = 1;  // MAV_FRAME_LOCAL_NED
  std::uint16_t type_mask = 0;        // POSITION_TARGET_TYPEMASK: set bits are ignored fields
  float x_m = 0;
  float y_m = 0;
  float z_m = 0;
  float vx_m_s = 0;
  float vy_m_s = 0;
  float vz_m_s = 0;
  float afx_m_s2 = 0;
  float afy_m_s2 = 0;
  float afz_m_s2 = 0;
  float yaw_rad = 0;
  float yaw_rate_rad_s = 0;
  bool operator==(const SetPositionTargetLocalNed&) const = default;
};

struct PositionTargetLocalNed {
  static constexpr std::uint32_t kMsgId = 85;
  static constexpr std::uint8_t kCrcExtra = 140;
  static constexpr std::size_t kMinPayloadLen = 51;
  static constexpr std::size_t kMaxPayloadLen = 51;
  std::uint32_t time_boot_ms = 0;
  std::uint8_t coordinate_frame = 1;
  std::uint16_t type_mask = 0;
  float x_m = 0;
  float y_m = 0;
  float z_m = 0;
  float vx_m_s = 0;
  float vy_m_s = 0;
  float vz_m_s = 0;
  float afx_m_s2 = 0;
  float afy_m_s2 = 0;
  float afz_m_s2 = 0;
  float yaw_rad = 0;
  float yaw_rate_rad_s = 0;
  bool operator==(const PositionTargetLocalNed&) const = default;
};

struct BatteryStatus {
  static constexpr std::uint32_t kMsgId = 147;
  static constexpr std::uint8_t kCrcExtra = 154;
  static constexpr std::size_t kMinPayloadLen = 36;
  static constexpr std::size_t kMaxPayloadLen = 54;
  std::uint8_t id = 0;
  std::uint8_t battery_function = 0;
  std::uint8_t type = 0;
  std::int16_t temperature_cdegc = 0;           // INT16_MAX: unknown
  std::array<std::uint16_t, 10> voltages_mv{};  // UINT16_MAX: cell not present
  std::int16_t current_battery_10ma = 0;        // cA; -1: unknown
  std::int32_t current_consumed_mah = 0;        // -1: unknown
  std::int32_t energy_consumed_hj = 0;          // hJ; -1: unknown
  std::int8_t battery_remaining_pct = 0;        // -1: unknown
  // extensions
  std::int32_t time_remaining_s = 0;
  std::uint8_t charge_state = 0;
  std::array<std::uint16_t, 4> voltages_ext_mv{};
  std::uint8_t mode = 0;
  std::uint32_t fault_bitmask = 0;
  bool operator==(const BatteryStatus&) const = default;
};

struct HomePosition {
  static constexpr std::uint32_t kMsgId = 242;
  static constexpr std::uint8_t kCrcExtra = 104;
  static constexpr std::size_t kMinPayloadLen = 52;
  static constexpr std::size_t kMaxPayloadLen = 60;
  std::int32_t latitude_dege7 = 0;
  std::int32_t longitude_dege7 = 0;
  std::int32_t altitude_msl_mm = 0;
  float x_m = 0;  // local frame (NED)
  float y_m = 0;
  float z_m = 0;
  std::array<float, 4> q{};  // w x y z
  float approach_x_m = 0;
  float approach_y_m = 0;
  float approach_z_m = 0;
  // extensions
  std::uint64_t time_us = 0;
  bool operator==(const HomePosition&) const = default;
};

struct ExtendedSysState {
  static constexpr std::uint32_t kMsgId = 245;
  static constexpr std::uint8_t kCrcExtra = 130;
  static constexpr std::size_t kMinPayloadLen = 2;
  static constexpr std::size_t kMaxPayloadLen = 2;
  std::uint8_t vtol_state = 0;    // MAV_VTOL_STATE
  std::uint8_t landed_state = 0;  // MAV_LANDED_STATE
  bool operator==(const ExtendedSysState&) const = default;
};

struct StatusText {
  static constexpr std::uint32_t kMsgId = 253;
  static constexpr std::uint8_t kCrcExtra = 83;
  static constexpr std::size_t kMinPayloadLen = 51;
  static constexpr std::size_t kMaxPayloadLen = 54;
  static constexpr std::size_t kTextLen = 50;
  std::uint8_t severity = 0;  // MAV_SEVERITY
  std::array<char, kTextLen> text{};  // NUL-terminated unless all 50 are used
  // extensions
  std::uint16_t id = 0;
  std::uint8_t chunk_seq = 0;
  bool operator==(const StatusText&) const = default;

  std::string_view textView() const;
  // Copies at most kTextLen characters; returns false when s had to be cut.
  bool setText(std::string_view s);
};

struct Odometry {
  static constexpr std::uint32_t kMsgId = 331;
  static constexpr std::uint8_t kCrcExtra = 91;
  static constexpr std::size_t kMinPayloadLen = 230;
  static constexpr std::size_t kMaxPayloadLen = 233;
  static constexpr std::size_t kLegacyPayloadLen = 232;  // before the quality extension
  static constexpr std::size_t kCovarianceLen = 21;      // upper-right triangle of a 6x6 matrix
  std::uint64_t time_us = 0;
  std::uint8_t frame_id = 0;        // MAV_FRAME of the pose
  std::uint8_t child_frame_id = 0;  // MAV_FRAME of the twist
  float x_m = 0;
  float y_m = 0;
  float z_m = 0;
  std::array<float, 4> q{};  // w x y z
  float vx_m_s = 0;
  float vy_m_s = 0;
  float vz_m_s = 0;
  float rollspeed_rad_s = 0;
  float pitchspeed_rad_s = 0;
  float yawspeed_rad_s = 0;
  std::array<float, kCovarianceLen> pose_covariance{};
  std::array<float, kCovarianceLen> velocity_covariance{};
  // extensions
  std::uint8_t reset_counter = 0;
  std::uint8_t estimator_type = 0;  // MAV_ESTIMATOR_TYPE
  std::int8_t quality_pct = 0;      // -1: failed, 0: unknown
  bool operator==(const Odometry&) const = default;
};

// Writes the full (untrimmed) payload in wire order; returns M::kMaxPayloadLen, or 0 when out is too
// small. The frame encoder trims trailing zeros.
template <Message M>
std::size_t encodePayload(const M& msg, std::span<std::uint8_t> out);

// Reads a payload of any length: missing bytes (zero-trimmed or an older definition) read as zero,
// bytes beyond the definition are ignored.
template <Message M>
void decodePayload(std::span<const std::uint8_t> payload, M& out);

// Decodes frame into out when it carries message M; false (out untouched) otherwise.
template <Message M>
bool decode(const Frame& frame, M& out) {
  if (frame.msgid != M::kMsgId) return false;
  decodePayload(frame.receivedPayload(), out);
  return true;
}

}  // namespace gatsbi::mavlink
