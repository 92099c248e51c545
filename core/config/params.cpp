// The parameter schema: one row per parameter. To add a parameter, add its field to Params
// (params.hpp) and one row here; validation, defaults, renderConfigToml() and
// docs/parameters.md follow (regenerate the docs with gatsbi-paramdoc; a test says when to).
#include <algorithm>
#include <array>
#include <cstdint>

#include "core/config/schema.hpp"

namespace gatsbi::config {

namespace {

// The key is spelled from the member names themselves, so a key cannot drift from its field.
#define GATSBI_PARAM(section, member) \
  bindNested<&Params::section, &decltype(Params::section)::member, Params>(#section "." #member)

// Linux termios rates (B9600 ... B4000000) from 9600 up.
constexpr std::array<std::int64_t, 18> kStandardBauds{
    9600,   19200,   38400,   57600,   115200,  230400,  460800,  500000,  576000,
    921600, 1000000, 1152000, 1500000, 2000000, 2500000, 3000000, 3500000, 4000000};

// Range of a test-mission coordinate: a bench or SITL mission stays within 10 km of home.
constexpr double kMaxWaypointAbsM = 10000.0;
constexpr std::int64_t kMaxSeed = INT64_MAX;

using P = Params;

constexpr std::array kSections{
    Section{"exec", "The executive: scheduler base rate, frame margin, memory budget."},
    Section{"log", "The flight log."},
    Section{"lidar", "The Velodyne VLP-16 on UDP."},
    Section{"mavlink", "The MAVLink 2 link to the flight controller."},
    Section{"view", "The inspection rule: viewing cone, distance band, camera field of view."},
    Section{"camera", "The inspection camera and its mount."},
    Section{"map", "The voxel map."},
    Section{"planner", "GTSP viewpoint ordering, RRT* legs and the receding horizon."},
    Section{"vehicle", "The airframe's size and motion limits."},
    Section{"mission", "What to fly: a fixed test route for the bench instead of inspecting, and the end."},
    Section{"detector", "The onboard crack detector that looks at every picture."},
    Section{"sitl", "The software-in-the-loop world; ignored in flight."},
};

constexpr std::array kSchema{
    // [exec]
    intParam(GATSBI_PARAM(exec, base_rate_hz), "Hz", 100, 1, 1000,
             "Scheduler frame rate; every fixed task's rate must divide it."),
    intParam(GATSBI_PARAM(exec, frame_margin_pct), "%", 20, 0, 90,
             "Share of each frame kept free of task budgets, for jitter and the unexpected."),
    textParam(GATSBI_PARAM(exec, schedule_file), TextFormat::kNonEmpty, "schedule.toml",
              "Task schedule file; a relative path is taken from the folder of this file."),
    intParam(GATSBI_PARAM(exec, memory_budget_mib), "MiB", 2048, 64, 65536,
             "Heap reserved at start-up for the whole process; nothing allocates beyond it."),
    intParam(GATSBI_PARAM(exec, map_share_mib), "MiB", 1024, 16, 65536,
             "Part of the memory budget the voxel map may use before it degrades."),
    intParam(GATSBI_PARAM(exec, wake_spin_us), "us", 200, 0, 2000,
             "Spin this long before each frame instead of sleeping: trades CPU for frame-start jitter."),
    intParam(GATSBI_PARAM(exec, realtime_priority), "", 0, 0, 99,
             "SCHED_FIFO priority of the executive with all memory locked; 0 keeps normal scheduling."),
    // [log]
    textParam(GATSBI_PARAM(log, dir), TextFormat::kNonEmpty, "log",
              "Folder of the flight log and checkpoint; relative to the working directory."),
    intParam(GATSBI_PARAM(log, flush_rate_hz), "Hz", 10, 1, 100,
             "How often buffered log records are written out (the log_flush task's rate)."),
    intParam(GATSBI_PARAM(log, max_file_mib), "MiB", 512, 1, 65536,
             "Size at which the flight log moves on to a new file."),
    // [lidar]
    intParam(GATSBI_PARAM(lidar, udp_port), "", 2368, 1, 65535, "UDP port of the data packets."),
    intParam(GATSBI_PARAM(lidar, position_port), "", 8308, 1, 65535,
             "UDP port of the position (GPS/IMU) packets."),
    textParam(GATSBI_PARAM(lidar, sensor_address), TextFormat::kIpv4, "192.168.1.201",
              "Address the sensor sends from; packets from elsewhere are dropped and counted."),
    textParam(GATSBI_PARAM(lidar, bind_address), TextFormat::kIpv4, "0.0.0.0",
              "Local address to receive on (0.0.0.0: every interface)."),
    floatParam(GATSBI_PARAM(lidar, max_range_m), "m", 100.0, 1.0, 130.0,
               "Returns beyond this range are dropped."),
    floatParam(GATSBI_PARAM(lidar, no_return_free_m), "m", 0.0, 0.0, 100.0,
               "A beam that returns nothing carves free space this far (0: it tells nothing). Unsafe near glass, still water, mirror-like metal."),
    enumParam(GATSBI_PARAM(lidar, return_mode), "strongest",
              "Return mode the sensor is set to; packets in another mode are rejected."),
    floatParam(GATSBI_PARAM(lidar, mount_x_m), "m", 0.0, -5.0, 5.0,
               "Sensor origin in the body frame: forward of the body origin."),
    floatParam(GATSBI_PARAM(lidar, mount_y_m), "m", 0.0, -5.0, 5.0,
               "Sensor origin in the body frame: left of the body origin."),
    floatParam(GATSBI_PARAM(lidar, mount_z_m), "m", 0.15, -5.0, 5.0,
               "Sensor origin in the body frame: above the body origin."),
    floatParam(GATSBI_PARAM(lidar, mount_roll_deg), "deg", 0.0, -180.0, 180.0,
               "Tilt of the spin axis toward the right (0: upright; 90: scans a vertical plane along track)."),
    floatParam(GATSBI_PARAM(lidar, mount_pitch_deg), "deg", 0.0, -180.0, 180.0,
               "Tilt of the spin axis toward the front (0: upright; 90: scans a vertical plane across track)."),
    floatParam(GATSBI_PARAM(lidar, mount_yaw_deg), "deg", 0.0, -180.0, 180.0,
               "Azimuth 0 of the sensor (its +y) turned left of the body's forward axis (applied first)."),
    // [mavlink]
    textParam(GATSBI_PARAM(mavlink, device), TextFormat::kNonEmpty, "/dev/ttyTHS1",
              "Serial device of the flight controller link."),
    intChoiceParam(GATSBI_PARAM(mavlink, baud), "Bd", 921600, kStandardBauds,
                   "Serial line rate; must match the autopilot's setting."),
    enumParam(GATSBI_PARAM(mavlink, autopilot), "px4",
              "Flight stack on the other end (mode names and command dialect)."),
    intParam(GATSBI_PARAM(mavlink, system_id), "", 1, 1, 255,
             "Our MAVLink system id: the vehicle's own, as a companion computer on board."),
    intParam(GATSBI_PARAM(mavlink, component_id), "", 191, 1, 255,
             "Our MAVLink component id (191: MAV_COMP_ID_ONBOARD_COMPUTER)."),
    floatParam(GATSBI_PARAM(mavlink, heartbeat_timeout_s), "s", 1.5, 0.2, 10.0,
               "The link counts as lost after this long without an autopilot HEARTBEAT."),
    flagParam(GATSBI_PARAM(mavlink, signing), false,
              "Sign outgoing frames and reject unsigned ones (MAVLink 2 signing)."),
    textParam(GATSBI_PARAM(mavlink, signing_key_file), TextFormat::kAny, "",
              "File with the 32-byte signing key; relative to the folder of this file."),
    enumParam(GATSBI_PARAM(mavlink, camera_trigger), "image_start_capture",
              "Command that fires the camera (MAV_CMD_IMAGE_START_CAPTURE or DO_DIGICAM_CONTROL)."),
    intParam(GATSBI_PARAM(mavlink, setpoint_rate_hz), "Hz", 20, 10, 100,
             "Rate of position setpoints in offboard / guided mode (the setpoint_stream task's rate)."),
    // [view]
    floatParam(GATSBI_PARAM(view, cone_deg), "deg", 20.0, 0.0, 89.0,
               "Largest angle between a face's normal and the line from the face to the camera."),
    floatParam(GATSBI_PARAM(view, min_m), "m", 2.0, 0.5, 50.0,
               "Nearest distance from camera to face centre that counts as an inspection."),
    floatParam(GATSBI_PARAM(view, max_m), "m", 5.0, 0.5, 50.0,
               "Farthest distance from camera to face centre that counts as an inspection."),
    floatParam(GATSBI_PARAM(view, half_fov_deg), "deg", 30.0, 1.0, 89.0,
               "Largest angle between the optical axis and the line from the camera to the face."),
    // [camera]
    enumParam(GATSBI_PARAM(camera, mount), "forward",
              "How the camera is mounted: fixed forward, fixed up or down, or on a pitch gimbal."),
    floatParam(GATSBI_PARAM(camera, pitch_deg), "deg", 0.0, -90.0, 90.0,
               "Pitch of the optical axis above the horizon (fixed mounts; gimbal start)."),
    floatParam(GATSBI_PARAM(camera, pitch_min_deg), "deg", -90.0, -90.0, 90.0,
               "Lowest pitch the gimbal can point."),
    floatParam(GATSBI_PARAM(camera, pitch_max_deg), "deg", 30.0, -90.0, 90.0,
               "Highest pitch the gimbal can point."),
    intParam(GATSBI_PARAM(camera, image_width_px), "px", 544, 16, 8192,
             "Width of the pictures handed to the crack detector."),
    intParam(GATSBI_PARAM(camera, image_height_px), "px", 384, 16, 8192,
             "Height of the pictures handed to the crack detector."),
    // [map]
    floatParam(GATSBI_PARAM(map, resolution_m), "m", 1.0, 0.1, 2.0,
               "Voxel edge length; also the size of an inspected face."),
    floatParam(GATSBI_PARAM(map, max_range_m), "m", 30.0, 1.0, 130.0,
               "Returns beyond this range are not integrated into the map."),
    floatParam(GATSBI_PARAM(map, ground_height_m), "m", 0.0, -1000.0, 1000.0,
               "Height of the ground plane in the ENU frame; the map ignores space below it."),
    intParam(GATSBI_PARAM(map, pin_infrastructure_hits), "scans", 1, 0, 100,
             "An infrastructure voxel hit in this many scans (net of misses) stays occupied: a thin or curved surface crossing a voxel lets most rays through, its faces would flicker, and one that clips a corner would be carved free. 0: OctoMap's rule."),
    intParam(GATSBI_PARAM(map, pin_obstacle_hits), "scans", 1, 0, 100,
             "The same for obstacles (trees, terrain): a flickering one would let paths through it. Anything that moves leaves blocked space behind. 0: OctoMap's rule."),
    floatParam(GATSBI_PARAM(map, surface_face_band), "voxel", 0.0625, 0.0, 0.5,
               "Hits of a scan this close to a face of their voxel (a fraction of its edge, in sixteenths), spread along the face's axis, say the surface runs on into the neighbour there: while that neighbour is free (no ray has hit its part of the surface yet), clearance counts it as blocked. 0: off."),
    floatParam(GATSBI_PARAM(map, tree_reserve_mib), "MiB", 0.0, 0.0, 65536.0,
               "Of the map's share, MiB taken and touched at start-up, so that a growing map makes no heap calls or page faults in flight (all of the tree's part if more). 0: the tree takes 64 KiB chunks as it grows."),
    // [planner]
    floatParam(GATSBI_PARAM(planner, dd), "ratio", 1.25, 1.0, 10.0,
               "Discrepancy DD: re-solve when the first leg's RRT* length exceeds DD x Euclidean."),
    floatParam(GATSBI_PARAM(planner, replan_period_s), "s", 10.0, 0.5, 600.0,
               "Replan period RPT: a plan is flown at most this long before replanning."),
    intParam(GATSBI_PARAM(planner, gtsp_budget_ms), "ms", 300, 1, 60000,
             "Budget of one GTSP solve: in flight this many ms of computation, and at most 320 000 edge evaluations a ms (the reference x86-64 core's rate on a matrix that fits its cache; the SITL counts those only, to stay reproducible); the best tour so far is used when it runs out, and each frame's slice still bounds it."),
    intParam(GATSBI_PARAM(planner, rrt_budget_ms), "ms", 200, 1, 60000,
             "Time budget of one RRT* query; the best path so far is used when it runs out."),
    floatParam(GATSBI_PARAM(planner, rrt_reverse_ratio), "ratio", 0.5, 0.0, 2.0,
               "When an RRT* query's search from the start finds no path, a search from the goal back to it gets this many times the first search's budget on top (a goal inside a roofed deck or a tunnel is found from inside). 0: one search."),
    intParam(GATSBI_PARAM(planner, max_viewpoints_per_face), "", 32, 1, 1024,
             "Candidate viewpoints kept per exposed face (the GTSP cluster size cap)."),
    flagParam(GATSBI_PARAM(planner, half_voxel_viewpoints), false,
              "A face no voxel centre can inspect tries the half-voxel lattice (faces seen only from a thin shell; costs legs in clutter)."),
    flagParam(GATSBI_PARAM(planner, polar_viewpoints), true,
              "A face no lattice point can inspect, between mapped surfaces, tries its own samples: distances across the band times directions in the cone, aimed at the face."),
    intParam(GATSBI_PARAM(planner, seed), "", 1, 0, kMaxSeed,
             "Seed of the planners' random generators."),
    floatParam(GATSBI_PARAM(planner, horizon_m), "m", 0.0, 0.0, 1000.0,
               "Receding horizon: plan only BN voxels within this half-size box of the vehicle (0: all)."),
    intParam(GATSBI_PARAM(planner, max_voxels), "", 4096, 16, 65536,
             "Most BN voxels one planning iteration takes (capacity; the rest waits for the next). Four times this is the most infrastructure voxels the passes over the whole structure see (reopening, frontier targets, the finish list); infrastructure_truncated in the planner's log line and result.json counts the passes that reached it."),
    intParam(GATSBI_PARAM(planner, max_gtsp_vertices), "", 3000, 16, 20000,
             "Capacity of the GTSP instance (vertices); memory grows with its square."),
    intParam(GATSBI_PARAM(planner, crowded_shots_per_voxel), "", 4, 0, 1024,
             "When the GTSP instance cannot hold the pictures of every BN voxel, it is built again with at most this many per voxel (those covering the most voxels), so the tour reaches further (0: the nearest voxels with all theirs)."),
    floatParam(GATSBI_PARAM(planner, stop_cost_s), "s", 2.0, 0.0, 60.0,
               "Time one picture stop costs (arrive, settle, trigger); tours trade it against distance."),
    flagParam(GATSBI_PARAM(planner, warm_start), true,
              "Each iteration's GTSP solve starts from what is left of the tour being flown (kept in order, repaired), not from scratch."),
    floatParam(GATSBI_PARAM(planner, leg_check_period_s), "s", 0.25, 0.0, 10.0,
               "In flight, the leg being flown is checked this often against the map as it grows: structure mapped within the clearance of its next 20 m stops the vehicle and replans (0: off)."),
    intParam(GATSBI_PARAM(planner, observe_per_voxel), "", 0, 0, 16,
             "Observation stops per BN voxel hidden behind unmapped space: LiDAR looks that map it (0: off)."),
    intParam(GATSBI_PARAM(planner, observe_max_voxels), "", 32, 0, 65536,
             "Most such voxels given observation stops per iteration, nearest the vehicle first."),
    floatParam(GATSBI_PARAM(planner, observe_max_elevation_deg), "deg", 10.0, 0.0, 80.0,
               "Steepest ray from an observation stop to its target (keep inside the LiDAR's vertical field)."),
    floatParam(GATSBI_PARAM(planner, pose_margin_m), "m", 0.02, 0.0, 1.0,
               "Viewpoints keep the distance band this much inside its ends, for the pose estimate's position error against the truth (with the capture tolerance on top). Set it from your localisation's error."),
    floatParam(GATSBI_PARAM(planner, pose_margin_deg), "deg", 0.5, 0.0, 10.0,
               "Viewpoints keep the viewing cone and the camera's field this much inside their edges, for the pose estimate's attitude error (the FOV's with the capture yaw tolerance on top)."),
    // [vehicle]
    floatParam(GATSBI_PARAM(vehicle, radius_m), "m", 0.6, 0.05, 5.0,
               "Radius of a sphere that encloses the airframe with its propellers."),
    floatParam(GATSBI_PARAM(vehicle, safety_margin_m), "m", 0.5, 0.0, 10.0,
               "Clearance kept between that sphere and the nearest obstacle."),
    floatParam(GATSBI_PARAM(vehicle, reach_margin_m), "m", 0.2, 0.0, 10.0,
               "The margin kept instead from free voxels that a mapped surface runs into (map.surface_face_band): whether surface is in there is a guess, so the body is kept out of them with less to spare."),
    floatParam(GATSBI_PARAM(vehicle, max_speed_m_s), "m/s", 2.0, 0.1, 20.0,
               "Cruise speed limit of the setpoint stream."),
    floatParam(GATSBI_PARAM(vehicle, max_accel_m_s2), "m/s^2", 1.0, 0.1, 20.0,
               "Acceleration limit of the setpoint stream."),
    floatParam(GATSBI_PARAM(vehicle, takeoff_altitude_m), "m", 3.0, 0.5, 120.0,
               "Height above home of the first setpoint after take-off."),
    // [mission]
    vec3ListParam(GATSBI_PARAM(mission, waypoints), "m", -kMaxWaypointAbsM, kMaxWaypointAbsM,
                  kMaxWaypoints,
                  "Test mission: [x, y, z] ENU points from home, flown in order (empty: inspect)."),
    flagParam(GATSBI_PARAM(mission, home_return), true,
              "Fly back to home and land when the mission ends."),
    floatParam(GATSBI_PARAM(mission, waypoint_tolerance_m), "m", 0.5, 0.05, 10.0,
               "A test-mission waypoint counts as reached within this distance of the vehicle."),
    floatParam(GATSBI_PARAM(mission, hold_s), "s", 1.0, 0.0, 60.0,
               "Time the vehicle holds at each reached test-mission waypoint before the next."),
    enumParam(GATSBI_PARAM(mission, planner), "gatsbi",
              "Inspection planner when mission.waypoints is empty: gatsbi (the paper's loop) or frontier (baseline)."),
    floatParam(GATSBI_PARAM(mission, capture_tolerance_m), "m", 0.15, 0.01, 2.0,
               "A picture is taken once the vehicle is this close to its viewpoint."),
    floatParam(GATSBI_PARAM(mission, capture_yaw_tolerance_deg), "deg", 2.0, 0.1, 30.0,
               "... and its heading this close to the viewpoint's yaw."),
    floatParam(GATSBI_PARAM(mission, capture_settle_s), "s", 0.3, 0.0, 10.0,
               "Time the vehicle holds at a viewpoint (gimbal and attitude settle) before the picture."),
    floatParam(GATSBI_PARAM(mission, transit_yaw_rate_deg_s), "deg/s", 0.0, 0.0, 90.0,
               "While it flies a leg the vehicle turns about its vertical axis at up to this rate (left and right on "
               "alternate legs) and faces the stop's heading again on arrival, so that a LiDAR tilted on its mount (lidar.mount_pitch_deg) scans up and down "
               "all round (0: it holds the stop's heading the whole leg). The autopilot's yaw rate limit must allow it."),
    floatParam(GATSBI_PARAM(mission, geofence_radius_m), "m", 100.0, 5.0, 5000.0,
               "The vehicle stays within this horizontal distance of home (planning bounds)."),
    floatParam(GATSBI_PARAM(mission, geofence_max_altitude_m), "m", 50.0, 2.0, 500.0,
               "... and below this height above home."),
    floatParam(GATSBI_PARAM(mission, max_duration_s), "s", 3600.0, 10.0, 86400.0,
               "Inspection time limit from take-off: then the mission returns home with what it has."),
    floatParam(GATSBI_PARAM(mission, link_loss_hold_s), "s", 5.0, 0.0, 600.0,
               "After the autopilot link comes back from a loss: hold this long, then return home."),
    // [detector]
    flagParam(GATSBI_PARAM(detector, enabled), true,
              "Run the crack detector on the pictures (off: fly without it, nothing is logged about it)."),
    textParam(GATSBI_PARAM(detector, model_file), TextFormat::kAny, "../models/crackdet-v1.gcm",
              "The detector's model file, relative to this configuration file; a bad one is refused and the mission flies without it."),
    // [sitl]
    textParam(GATSBI_PARAM(sitl, scene), TextFormat::kNonEmpty, "arch_bridge",
              "Built-in scene name or mesh file of the simulated world."),
    intParam(GATSBI_PARAM(sitl, seed), "", 1, 0, kMaxSeed,
             "Seed of the simulated world (sensor noise, procedural scenes)."),
    floatParam(GATSBI_PARAM(sitl, lidar_revolutions_per_s), "rev/s", 10.0, 5.0, 20.0,
               "Spin rate of the simulated VLP-16 (5 to 20 rev/s like the real one)."),
    intParam(GATSBI_PARAM(sitl, lidar_revolution_stride), "", 1, 1, 10,
             "Cast and send one revolution of the simulated VLP-16 in this many; the others are skipped (the sensor still spins at its rate, so packets keep their real spacing and the scans their real density). 1: every revolution, as on the vehicle; more: a faster SITL with fewer scans."),
    floatParam(GATSBI_PARAM(sitl, lidar_clock_start_s), "s", 0.0, 0.0, 3599.0,
               "The simulated VLP-16's clock when the simulation starts, in seconds past the top of the hour. The sensor stamps its packets in µs past the hour and starts again at 0 there, as a real one does at every top of its clock's hour; 3500 puts the wrap 100 s into the flight."),
};

#undef GATSBI_PARAM

constexpr std::array kCrossChecks{
    CrossCheck{"exec.map_share_mib", Relation::kLess, "exec.memory_budget_mib",
               "the map's share must leave room for the planners and the log"},
    CrossCheck{"map.tree_reserve_mib", Relation::kLessEqual, "exec.map_share_mib",
               "the map's reserve is taken from its share"},
    CrossCheck{"log.flush_rate_hz", Relation::kLessEqual, "exec.base_rate_hz",
               "a task cannot run more often than the scheduler's frames"},
    CrossCheck{"mavlink.setpoint_rate_hz", Relation::kLessEqual, "exec.base_rate_hz",
               "a task cannot run more often than the scheduler's frames"},
    CrossCheck{"lidar.position_port", Relation::kNotEqual, "lidar.udp_port",
               "data and position packets need their own sockets"},
    CrossCheck{"mavlink.signing_key_file", Relation::kSetWhenTrue, "mavlink.signing",
               "signing needs a key"},
    CrossCheck{"vehicle.reach_margin_m", Relation::kLessEqual, "vehicle.safety_margin_m",
               "a surface that may be there is not kept farther away than one that is"},
    CrossCheck{"view.min_m", Relation::kLess, "view.max_m", "the distance band must not be empty"},
    CrossCheck{"map.max_range_m", Relation::kLessEqual, "lidar.max_range_m",
               "the map cannot integrate returns the sensor driver has dropped"},
    CrossCheck{"camera.pitch_min_deg", Relation::kLessEqual, "camera.pitch_deg",
               "the camera's pitch lies within the gimbal's limits"},
    CrossCheck{"camera.pitch_deg", Relation::kLessEqual, "camera.pitch_max_deg",
               "the camera's pitch lies within the gimbal's limits"},
};

constexpr const Spec<Params>* findIn(std::string_view key) {
  for (const auto& s : kSchema) {
    if (s.key == key) return &s;
  }
  return nullptr;
}

constexpr bool isNumeric(ValueType t) { return t == ValueType::kInt || t == ValueType::kFloat; }

// Every row's section is listed, rows of a section are contiguous and in section order, and
// every cross-check names existing keys of fitting types.
constexpr bool sectionsAndChecksAreConsistent() {
  std::size_t section = 0;
  for (const auto& s : kSchema) {
    const std::string_view name = s.key.substr(0, s.key.find('.'));
    while (section < kSections.size() && kSections[section].name != name) ++section;
    if (section == kSections.size()) return false;
  }
  for (const auto& c : kCrossChecks) {
    const Spec<Params>* a = findIn(c.key);
    const Spec<Params>* b = findIn(c.other);
    if (a == nullptr || b == nullptr || !detail::isOneLine(c.why)) return false;
    if (c.relation == Relation::kSetWhenTrue) {
      if (a->rule.type != ValueType::kString || b->rule.type != ValueType::kBool) return false;
    } else if (!isNumeric(a->rule.type) || !isNumeric(b->rule.type)) {
      return false;
    }
  }
  return true;
}

static_assert(firstInconsistentRow(kSchema) == kSchema.size(),
              "a parameter row disagrees with its field, its default or an earlier key");
static_assert(sectionsAndChecksAreConsistent(),
              "a parameter's section is missing or out of order, or a cross-check names a bad key");

template <class E, std::size_t N>
std::string_view nameOf(E v, const std::array<std::string_view, N>& names) {
  const auto i = static_cast<std::size_t>(v);
  return i < N ? names[i] : std::string_view("?");
}

}  // namespace

Params::Params() {
  for (const auto& s : kSchema) s.bind.assign(*this, defaultValue(s));
}

std::span<const Spec<Params>> parameterSchema() { return kSchema; }
std::span<const Section> parameterSections() { return kSections; }
std::span<const CrossCheck> crossChecks() { return kCrossChecks; }
const Spec<Params>* findParameter(std::string_view key) { return findIn(key); }

std::string_view toString(ReturnMode v) { return nameOf(v, kReturnModeNames); }
std::string_view toString(Autopilot v) { return nameOf(v, kAutopilotNames); }
std::string_view toString(CameraTrigger v) { return nameOf(v, kCameraTriggerNames); }
std::string_view toString(CameraMount v) { return nameOf(v, kCameraMountNames); }
std::string_view toString(MissionPlanner v) { return nameOf(v, kMissionPlannerNames); }

}  // namespace gatsbi::config
