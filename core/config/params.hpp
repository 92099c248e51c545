#pragma once
// The typed configuration of the executive. Every field here has exactly one row in the schema
// (core/config/params.cpp), which gives its key, type, unit, default, range and description;
// Params() fills every field with the schema's default, so `Params{}` is always a valid
// configuration. docs/parameters.md is generated from the same rows.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace gatsbi::config {

// A point in the local ENU frame, metres.
struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  bool operator==(const Vec3&) const = default;
};

// Enumerations: the names array beside each enum is indexed by the enumerator's value, and is
// what the TOML file spells. Keep the two in the same order.
enum class ReturnMode : std::uint8_t { kStrongest, kLast, kDual };
inline constexpr std::array<std::string_view, 3> kReturnModeNames{"strongest", "last", "dual"};

enum class Autopilot : std::uint8_t { kPx4, kArdupilot };
inline constexpr std::array<std::string_view, 2> kAutopilotNames{"px4", "ardupilot"};

enum class CameraTrigger : std::uint8_t { kImageStartCapture, kDigicamControl };
inline constexpr std::array<std::string_view, 2> kCameraTriggerNames{"image_start_capture",
                                                                     "digicam_control"};

enum class CameraMount : std::uint8_t { kForward, kGimbal, kUp, kDown };
inline constexpr std::array<std::string_view, 4> kCameraMountNames{"forward", "gimbal", "up", "down"};

enum class MissionPlanner : std::uint8_t { kGatsbi, kFrontier };
inline constexpr std::array<std::string_view, 2> kMissionPlannerNames{"gatsbi", "frontier"};

// The spelling of an enumerator as written in the configuration file.
std::string_view toString(ReturnMode v);
std::string_view toString(Autopilot v);
std::string_view toString(CameraTrigger v);
std::string_view toString(CameraMount v);
std::string_view toString(MissionPlanner v);

// Capacities of list parameters.
inline constexpr std::size_t kMaxWaypoints = 256;

struct Params {
  // Fills every field with its schema default.
  Params();

  struct Exec {
    std::uint32_t base_rate_hz = 0;
    std::uint32_t frame_margin_pct = 0;
    std::string schedule_file;  // relative paths resolve beside the configuration file
    std::uint32_t memory_budget_mib = 0;
    std::uint32_t map_share_mib = 0;
    std::uint32_t wake_spin_us = 0;
    std::uint32_t realtime_priority = 0;
    bool operator==(const Exec&) const = default;
  } exec;

  struct Log {
    std::string dir;
    std::uint32_t flush_rate_hz = 0;
    std::uint32_t max_file_mib = 0;
    bool operator==(const Log&) const = default;
  } log;

  struct Lidar {
    std::uint16_t udp_port = 0;
    std::uint16_t position_port = 0;
    std::string sensor_address;  // dotted IPv4
    std::string bind_address;    // dotted IPv4
    double max_range_m = 0.0;
    double no_return_free_m = 0.0;
    ReturnMode return_mode = ReturnMode::kStrongest;
    double mount_x_m = 0.0, mount_y_m = 0.0, mount_z_m = 0.0;  // body FLU
    double mount_roll_deg = 0.0, mount_pitch_deg = 0.0, mount_yaw_deg = 0.0;
    bool operator==(const Lidar&) const = default;
  } lidar;

  struct Mavlink {
    std::string device;
    std::uint32_t baud = 0;
    Autopilot autopilot = Autopilot::kPx4;
    std::uint8_t system_id = 0;
    std::uint8_t component_id = 0;
    double heartbeat_timeout_s = 0.0;
    bool signing = false;
    std::string signing_key_file;  // relative paths resolve beside the configuration file
    CameraTrigger camera_trigger = CameraTrigger::kImageStartCapture;
    std::uint32_t setpoint_rate_hz = 0;
    bool operator==(const Mavlink&) const = default;
  } mavlink;

  struct View {
    double cone_deg = 0.0;
    double min_m = 0.0;
    double max_m = 0.0;
    double half_fov_deg = 0.0;
    bool operator==(const View&) const = default;
  } view;

  struct Camera {
    CameraMount mount = CameraMount::kForward;
    double pitch_deg = 0.0;
    double pitch_min_deg = 0.0;
    double pitch_max_deg = 0.0;
    std::uint32_t image_width_px = 0;
    std::uint32_t image_height_px = 0;
    bool operator==(const Camera&) const = default;
  } camera;

  struct Map {
    double resolution_m = 0.0;
    double max_range_m = 0.0;
    double ground_height_m = 0.0;
    std::uint32_t pin_infrastructure_hits = 0;
    std::uint32_t pin_obstacle_hits = 0;
    double surface_face_band = 0.0;  // of the voxel edge
    double tree_reserve_mib = 0.0;
    bool operator==(const Map&) const = default;
  } map;

  struct Planner {
    double dd = 0.0;  // discrepancy ratio: RRT* length / Euclidean length that forces a re-solve
    double replan_period_s = 0.0;
    std::uint32_t gtsp_budget_ms = 0;
    std::uint32_t rrt_budget_ms = 0;
    double rrt_reverse_ratio = 0.0;
    std::uint32_t max_viewpoints_per_face = 0;
    bool half_voxel_viewpoints = false;
    bool polar_viewpoints = true;
    std::uint64_t seed = 0;
    double horizon_m = 0.0;
    std::uint32_t max_voxels = 0;
    std::uint32_t max_gtsp_vertices = 0;
    std::uint32_t crowded_shots_per_voxel = 0;
    double stop_cost_s = 0.0;
    bool warm_start = false;
    double leg_check_period_s = 0.0;
    std::uint32_t observe_per_voxel = 0;
    std::uint32_t observe_max_voxels = 0;
    double observe_max_elevation_deg = 0.0;
    double pose_margin_m = 0.0;    // the band's ends, for the pose estimate's position error
    double pose_margin_deg = 0.0;  // the cone's and the FOV's edges, for its attitude error
    bool operator==(const Planner&) const = default;
  } planner;

  struct Vehicle {
    double radius_m = 0.0;
    double safety_margin_m = 0.0;
    double reach_margin_m = 0.0;
    double max_speed_m_s = 0.0;
    double max_accel_m_s2 = 0.0;
    double takeoff_altitude_m = 0.0;
    bool operator==(const Vehicle&) const = default;
  } vehicle;

  struct Mission {
    std::vector<Vec3> waypoints;  // ENU metres, at most kMaxWaypoints
    bool home_return = false;
    double waypoint_tolerance_m = 0.0;
    double hold_s = 0.0;
    MissionPlanner planner = MissionPlanner::kGatsbi;
    double capture_tolerance_m = 0.0;
    double capture_yaw_tolerance_deg = 0.0;
    double capture_settle_s = 0.0;
    double transit_yaw_rate_deg_s = 0.0;
    double geofence_radius_m = 0.0;
    double geofence_max_altitude_m = 0.0;
    double max_duration_s = 0.0;
    double link_loss_hold_s = 0.0;
    bool operator==(const Mission&) const = default;
  } mission;

  struct Detector {
    bool enabled = false;
    std::string model_file;
    bool operator==(const Detector&) const = default;
  } detector;

  struct Sitl {
    std::string scene;
    std::uint64_t seed = 0;
    double lidar_revolutions_per_s = 0.0;
    std::uint32_t lidar_revolution_stride = 0;
    double lidar_clock_start_s = 0.0;
    bool operator==(const Sitl&) const = default;
  } sitl;

  bool operator==(const Params&) const = default;
};

}  // namespace gatsbi::config
