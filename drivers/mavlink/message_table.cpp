#include "drivers/mavlink/message_table.hpp"

#include <array>

namespace gatsbi::mavlink {
namespace {

// CRC_EXTRA and lengths are facts of the message definitions (common.xml, ardupilotmega.xml). Every
// id seen in shared/data/mavlink is here, so real traffic validates; a wrong CRC_EXTRA shows up as
// CRC failures in test/unit/mavlink/captures_test.cpp.
constexpr std::array<MessageInfo, kKnownMessageCount> kTable{{
    {0, 50, 9, "HEARTBEAT"},
    {1, 124, 43, "SYS_STATUS"},
    {2, 137, 12, "SYSTEM_TIME"},
    {4, 237, 14, "PING"},
    {8, 117, 36, "LINK_NODE_STATUS"},
    {11, 89, 6, "SET_MODE"},
    {20, 214, 20, "PARAM_REQUEST_READ"},
    {21, 159, 2, "PARAM_REQUEST_LIST"},
    {22, 220, 25, "PARAM_VALUE"},
    {23, 168, 23, "PARAM_SET"},
    {24, 24, 52, "GPS_RAW_INT"},
    {27, 144, 29, "RAW_IMU"},
    {29, 115, 16, "SCALED_PRESSURE"},
    {30, 39, 28, "ATTITUDE"},
    {31, 246, 48, "ATTITUDE_QUATERNION"},
    {32, 185, 28, "LOCAL_POSITION_NED"},
    {33, 104, 28, "GLOBAL_POSITION_INT"},
    {36, 222, 37, "SERVO_OUTPUT_RAW"},
    {39, 254, 38, "MISSION_ITEM"},
    {40, 230, 5, "MISSION_REQUEST"},
    {42, 28, 18, "MISSION_CURRENT"},
    {43, 132, 3, "MISSION_REQUEST_LIST"},
    {44, 221, 9, "MISSION_COUNT"},
    {47, 153, 8, "MISSION_ACK"},
    {49, 39, 20, "GPS_GLOBAL_ORIGIN"},
    {51, 196, 5, "MISSION_REQUEST_INT"},
    {62, 183, 26, "NAV_CONTROLLER_OUTPUT"},
    {65, 118, 42, "RC_CHANNELS"},
    {66, 148, 6, "REQUEST_DATA_STREAM"},
    {69, 243, 30, "MANUAL_CONTROL"},
    {73, 38, 38, "MISSION_ITEM_INT"},
    {74, 20, 20, "VFR_HUD"},
    {75, 158, 35, "COMMAND_INT"},
    {76, 152, 33, "COMMAND_LONG"},
    {77, 143, 10, "COMMAND_ACK"},
    {83, 22, 37, "ATTITUDE_TARGET"},
    {84, 143, 53, "SET_POSITION_TARGET_LOCAL_NED"},
    {85, 140, 51, "POSITION_TARGET_LOCAL_NED"},
    {86, 5, 53, "SET_POSITION_TARGET_GLOBAL_INT"},
    {87, 150, 51, "POSITION_TARGET_GLOBAL_INT"},
    {105, 93, 63, "HIGHRES_IMU"},
    {109, 185, 9, "RADIO_STATUS"},
    {111, 34, 18, "TIMESYNC"},
    {112, 174, 12, "CAMERA_TRIGGER"},
    {116, 76, 24, "SCALED_IMU2"},
    {125, 203, 6, "POWER_STATUS"},
    {137, 195, 16, "SCALED_PRESSURE2"},
    {141, 47, 32, "ALTITUDE"},
    {147, 154, 54, "BATTERY_STATUS"},
    {148, 178, 78, "AUTOPILOT_VERSION"},
    {150, 134, 42, "SENSOR_OFFSETS"},
    {152, 208, 8, "MEMINFO"},
    {158, 134, 15, "MOUNT_STATUS"},
    {163, 127, 28, "AHRS"},
    {165, 21, 3, "HWSTATUS"},
    {178, 47, 24, "AHRS2"},
    {193, 71, 26, "EKF_STATUS_REPORT"},
    {230, 163, 42, "ESTIMATOR_STATUS"},
    {232, 151, 65, "GPS_INPUT"},
    {241, 90, 32, "VIBRATION"},
    {242, 104, 60, "HOME_POSITION"},
    {245, 130, 2, "EXTENDED_SYS_STATE"},
    {251, 170, 18, "NAMED_VALUE_FLOAT"},
    {253, 83, 54, "STATUSTEXT"},
    {256, 71, 42, "SETUP_SIGNING"},
    {259, 92, 236, "CAMERA_INFORMATION"},
    {260, 146, 13, "CAMERA_SETTINGS"},
    {261, 179, 61, "STORAGE_INFORMATION"},
    {262, 12, 22, "CAMERA_CAPTURE_STATUS"},
    {269, 109, 213, "VIDEO_STREAM_INFORMATION"},
    {270, 59, 20, "VIDEO_STREAM_STATUS"},
    {321, 88, 2, "PARAM_EXT_REQUEST_LIST"},
    {322, 243, 149, "PARAM_EXT_VALUE"},
    // 233 bytes since the quality extension; older senders stop at 232 (still valid, zero-filled).
    {331, 91, 233, "ODOMETRY"},
    {340, 99, 70, "UTM_GLOBAL_POSITION"},
    {411, 106, 3, "CURRENT_EVENT_SEQUENCE"},
}};

constexpr bool isSorted() {
  for (std::size_t i = 1; i < kTable.size(); ++i) {
    if (kTable[i - 1].msgid >= kTable[i].msgid) return false;
  }
  return true;
}
static_assert(isSorted(), "message table must be sorted by msgid for binary search");

}  // namespace

std::span<const MessageInfo, kKnownMessageCount> messageTable() { return kTable; }

int findMessageIndex(std::uint32_t msgid) {
  std::size_t lo = 0;
  std::size_t hi = kTable.size();
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (kTable[mid].msgid < msgid) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  if (lo < kTable.size() && kTable[lo].msgid == msgid) return static_cast<int>(lo);
  return -1;
}

const MessageInfo* findMessage(std::uint32_t msgid) {
  const int i = findMessageIndex(msgid);
  return i < 0 ? nullptr : &kTable[static_cast<std::size_t>(i)];
}

}  // namespace gatsbi::mavlink
