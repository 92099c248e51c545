#include "drivers/mavlink/messages.hpp"

#include <algorithm>
#include <cstring>

#include "drivers/mavlink/wire.hpp"

namespace gatsbi::mavlink {
namespace {

// Wire order of each message: the definition's fields stably sorted by type size (largest first,
// arrays by element size), then the extension fields in definition order. One list serves encode
// (Io = wire::Writer, M const) and decode (Io = wire::Reader).
template <class T>
struct Fields;

template <>
struct Fields<Heartbeat> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.custom_mode);
    io(m.type);
    io(m.autopilot);
    io(m.base_mode);
    io(m.system_status);
    io(m.mavlink_version);
  }
};

template <>
struct Fields<SysStatus> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.onboard_control_sensors_present);
    io(m.onboard_control_sensors_enabled);
    io(m.onboard_control_sensors_health);
    io(m.load_permille);
    io(m.voltage_battery_mv);
    io(m.current_battery_10ma);
    io(m.drop_rate_comm_centipct);
    io(m.errors_comm);
    io(m.errors_count);
    io(m.battery_remaining_pct);
    io(m.onboard_control_sensors_present_extended);
    io(m.onboard_control_sensors_enabled_extended);
    io(m.onboard_control_sensors_health_extended);
  }
};

template <>
struct Fields<SystemTime> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.time_unix_us);
    io(m.time_boot_ms);
  }
};

template <>
struct Fields<Attitude> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.time_boot_ms);
    io(m.roll_rad);
    io(m.pitch_rad);
    io(m.yaw_rad);
    io(m.rollspeed_rad_s);
    io(m.pitchspeed_rad_s);
    io(m.yawspeed_rad_s);
  }
};

template <>
struct Fields<LocalPositionNed> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.time_boot_ms);
    io(m.x_m);
    io(m.y_m);
    io(m.z_m);
    io(m.vx_m_s);
    io(m.vy_m_s);
    io(m.vz_m_s);
  }
};

template <>
struct Fields<GlobalPositionInt> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.time_boot_ms);
    io(m.lat_dege7);
    io(m.lon_dege7);
    io(m.alt_msl_mm);
    io(m.relative_alt_mm);
    io(m.vx_cm_s);
    io(m.vy_cm_s);
    io(m.vz_cm_s);
    io(m.hdg_cdeg);
  }
};

template <>
struct Fields<Timesync> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.tc1_ns);
    io(m.ts1_ns);
    io(m.target_system);
    io(m.target_component);
  }
};

template <>
struct Fields<CameraTrigger> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.time_us);
    io(m.seq);
  }
};

template <>
struct Fields<CommandLong> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.params);
    io(m.command);
    io(m.target_system);
    io(m.target_component);
    io(m.confirmation);
  }
};

template <>
struct Fields<CommandAck> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.command);
    io(m.result);
    io(m.progress_pct);
    io(m.result_param2);
    io(m.target_system);
    io(m.target_component);
  }
};

template <>
struct Fields<SetPositionTargetLocalNed> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.time_boot_ms);
    io(m.x_m);
    io(m.y_m);
    io(m.z_m);
    io(m.vx_m_s);
    io(m.vy_m_s);
    io(m.vz_m_s);
    io(m.afx_m_s2);
    io(m.afy_m_s2);
    io(m.afz_m_s2);
    io(m.yaw_rad);
    io(m.yaw_rate_rad_s);
    io(m.type_mask);
    io(m.target_system);
    io(m.target_component);
    io(m.coordinate_frame);
  }
};

template <>
struct Fields<PositionTargetLocalNed> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.time_boot_ms);
    io(m.x_m);
    io(m.y_m);
    io(m.z_m);
    io(m.vx_m_s);
    io(m.vy_m_s);
    io(m.vz_m_s);
    io(m.afx_m_s2);
    io(m.afy_m_s2);
    io(m.afz_m_s2);
    io(m.yaw_rad);
    io(m.yaw_rate_rad_s);
    io(m.type_mask);
    io(m.coordinate_frame);
  }
};

template <>
struct Fields<BatteryStatus> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.current_consumed_mah);
    io(m.energy_consumed_hj);
    io(m.temperature_cdegc);
    io(m.voltages_mv);
    io(m.current_battery_10ma);
    io(m.id);
    io(m.battery_function);
    io(m.type);
    io(m.battery_remaining_pct);
    io(m.time_remaining_s);
    io(m.charge_state);
    io(m.voltages_ext_mv);
    io(m.mode);
    io(m.fault_bitmask);
  }
};

template <>
struct Fields<HomePosition> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.latitude_dege7);
    io(m.longitude_dege7);
    io(m.altitude_msl_mm);
    io(m.x_m);
    io(m.y_m);
    io(m.z_m);
    io(m.q);
    io(m.approach_x_m);
    io(m.approach_y_m);
    io(m.approach_z_m);
    io(m.time_us);
  }
};

template <>
struct Fields<ExtendedSysState> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.vtol_state);
    io(m.landed_state);
  }
};

template <>
struct Fields<StatusText> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.severity);
    io(m.text);
    io(m.id);
    io(m.chunk_seq);
  }
};

template <>
struct Fields<Odometry> {
  template <class Io, class M>
  static void visit(Io& io, M& m) {
    io(m.time_us);
    io(m.x_m);
    io(m.y_m);
    io(m.z_m);
    io(m.q);
    io(m.vx_m_s);
    io(m.vy_m_s);
    io(m.vz_m_s);
    io(m.rollspeed_rad_s);
    io(m.pitchspeed_rad_s);
    io(m.yawspeed_rad_s);
    io(m.pose_covariance);
    io(m.velocity_covariance);
    io(m.frame_id);
    io(m.child_frame_id);
    io(m.reset_counter);
    io(m.estimator_type);
    io(m.quality_pct);
  }
};

}  // namespace

template <Message M>
std::size_t encodePayload(const M& msg, std::span<std::uint8_t> out) {
  if (out.size() < M::kMaxPayloadLen) return 0;
  wire::Writer w(out.first(M::kMaxPayloadLen));
  Fields<M>::visit(w, msg);
  // A field list that does not add up to the definition's length is a programmer error that the
  // round-trip tests catch; report it as a failed encode rather than send a malformed payload.
  if (w.overflowed() || w.size() != M::kMaxPayloadLen) return 0;
  return w.size();
}

template <Message M>
void decodePayload(std::span<const std::uint8_t> payload, M& out) {
  wire::Reader r(payload);
  Fields<M>::visit(r, out);
}

std::string_view StatusText::textView() const {
  const auto end = std::find(text.begin(), text.end(), '\0');
  return {text.data(), static_cast<std::size_t>(end - text.begin())};
}

bool StatusText::setText(std::string_view s) {
  text.fill('\0');
  const std::size_t n = std::min(s.size(), kTextLen);
  std::memcpy(text.data(), s.data(), n);
  return n == s.size();
}

#define GATSBI_MAVLINK_INSTANTIATE(M)                                               \
  template std::size_t encodePayload<M>(const M&, std::span<std::uint8_t>);         \
  template void decodePayload<M>(std::span<const std::uint8_t>, M&);
GATSBI_MAVLINK_INSTANTIATE(Heartbeat)
GATSBI_MAVLINK_INSTANTIATE(SysStatus)
GATSBI_MAVLINK_INSTANTIATE(SystemTime)
GATSBI_MAVLINK_INSTANTIATE(Attitude)
GATSBI_MAVLINK_INSTANTIATE(LocalPositionNed)
GATSBI_MAVLINK_INSTANTIATE(GlobalPositionInt)
GATSBI_MAVLINK_INSTANTIATE(Timesync)
GATSBI_MAVLINK_INSTANTIATE(CameraTrigger)
GATSBI_MAVLINK_INSTANTIATE(CommandLong)
GATSBI_MAVLINK_INSTANTIATE(CommandAck)
GATSBI_MAVLINK_INSTANTIATE(SetPositionTargetLocalNed)
GATSBI_MAVLINK_INSTANTIATE(PositionTargetLocalNed)
GATSBI_MAVLINK_INSTANTIATE(BatteryStatus)
GATSBI_MAVLINK_INSTANTIATE(HomePosition)
GATSBI_MAVLINK_INSTANTIATE(ExtendedSysState)
GATSBI_MAVLINK_INSTANTIATE(StatusText)
GATSBI_MAVLINK_INSTANTIATE(Odometry)
#undef GATSBI_MAVLINK_INSTANTIATE

}  // namespace gatsbi::mavlink
