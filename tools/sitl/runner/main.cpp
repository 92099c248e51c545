// gatsbi-sitl: one lockstep SITL mission (CONTRACT.md). See README.md beside this file.
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/linux/file_storage.hpp"
#include "drivers/mavlink/sha256.hpp"
#include "drivers/sim/memory_transport.hpp"
#include "drivers/sim/stepped_clock.hpp"
#include "firmware/map_integrate.hpp"
#include "firmware/setup.hpp"
#include "firmware/topology.hpp"
#include "firmware/version.hpp"
#include "tools/sitl/runner/labels.hpp"
#include "tools/sitl/world/autopilot.hpp"
#include "tools/sitl/world/lidar.hpp"
#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace {
using namespace gatsbi;

constexpr const char* kUsage =
    "usage: gatsbi-sitl --scene NAME|FILE [--up z|y] [--planner gatsbi|oracle|sip|frontier|lap] [--seed N]\n"
    "                   --out DIR [--json] [--config FILE] [--max-sim-s S] [--lap-standoff-m M]\n"
    "  One lockstep SITL mission: the flight topology (firmware/) against the simulated world.\n"
    "  --planner: only 'lap' (the default until the GATSBI loop lands) is built: the waypoint\n"
    "             mission flies mission.waypoints, or when that is empty a rectangular lap around\n"
    "             the scene's infrastructure. gatsbi, oracle, sip and frontier are NOT BUILT YET\n"
    "             (exit 2).\n"
    "  --config:  default config/sitl.toml of the source tree.\n"
    "  --max-sim-s: stop after S simulated seconds (default 1800; exit 1 if the mission is not done).\n"
    "  Exit: 0 mission done, 1 mission aborted / timed out / I/O error, 2 bad arguments or inputs.\n";

int fail2(const std::string& why) {
  std::fprintf(stderr, "gatsbi-sitl: %s\n", why.c_str());
  return 2;
}

std::string hex(const mavlink::Sha256Digest& d) {
  static const char* k = "0123456789abcdef";
  std::string s;
  for (auto b : d) {
    s += k[b >> 4];
    s += k[b & 15];
  }
  return s;
}

std::string fileSha256(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return hex(mavlink::sha256({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}));
}

std::string num(double v, int prec = 3) {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

std::string jsonString(std::string_view s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
      continue;
    }
    o += c;
  }
  return o + "\"";
}

// The truth pose of the emulated VLP-16: the vehicle's full attitude and the firmware's mount.
sitl::SensorPose sensorPose(const sitl::AutopilotEmulator& ap) {
  const vlp16::RigidTransform m = firmware::lidarMountInBody();
  Eigen::Matrix3d r_body_sensor;
  r_body_sensor << m.rotation[0], m.rotation[1], m.rotation[2], m.rotation[3], m.rotation[4], m.rotation[5],
      m.rotation[6], m.rotation[7], m.rotation[8];
  const Eigen::Matrix3d r_enu_body = ap.enuFromBody().toRotationMatrix();
  sitl::SensorPose p;
  p.position_enu_m = ap.positionEnu() + r_enu_body * sitl::Vec3(m.translation_m[0], m.translation_m[1], m.translation_m[2]);
  p.enu_from_sensor = r_enu_body * r_body_sensor;
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_arg, out_dir, planner = "lap", config_path = GATSBI_SOURCE_DIR "/config/sitl.toml";
  sitl::UpAxis up = sitl::UpAxis::kZ;
  bool json = false, have_seed = false;
  std::uint64_t seed = 0;
  double max_sim_s = 1800, standoff_m = 8.0;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "gatsbi-sitl: %s needs a value\n%s", argv[i], kUsage);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--scene") {
      scene_arg = value();
    } else if (a == "--up") {
      const std::string v = value();
      if (v == "z") up = sitl::UpAxis::kZ;
      else if (v == "y") up = sitl::UpAxis::kY;
      else return fail2("--up must be z or y");
    } else if (a == "--planner") {
      planner = value();
    } else if (a == "--seed") {
      const std::string v = value();
      char* end = nullptr;
      seed = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0') return fail2("--seed needs a non-negative integer");
      have_seed = true;
    } else if (a == "--out") {
      out_dir = value();
    } else if (a == "--json") {
      json = true;
    } else if (a == "--config") {
      config_path = value();
    } else if (a == "--max-sim-s") {
      max_sim_s = std::atof(value().c_str());
      if (!(max_sim_s > 0)) return fail2("--max-sim-s needs a positive number");
    } else if (a == "--lap-standoff-m") {
      standoff_m = std::atof(value().c_str());
      if (!(standoff_m > 0)) return fail2("--lap-standoff-m needs a positive number");
    } else {
      std::fprintf(stderr, "gatsbi-sitl: unknown argument '%s'\n%s", argv[i], kUsage);
      return 2;
    }
  }
  if (planner == "gatsbi" || planner == "oracle" || planner == "sip" || planner == "frontier")
    return fail2("planner " + planner + " is not built yet (only the waypoint lap: --planner lap)");
  if (planner != "lap") return fail2("unknown planner '" + planner + "' (gatsbi, oracle, sip, frontier, lap)");
  if (out_dir.empty()) return fail2("--out DIR is required");

  // --- configuration (the same loader as flight: schedule beside it, wiring checked) ---
  firmware::LoadedSetup setup = firmware::loadSetup(config_path);
  if (!setup.ok()) {
    std::fputs(setup.report().c_str(), stderr);
    return fail2("invalid configuration " + config_path);
  }
  config::Params params = setup.params;
  if (scene_arg.empty()) scene_arg = params.sitl.scene.empty() ? std::string(sitl::kDefaultSceneName) : params.sitl.scene;
  if (!have_seed) seed = params.sitl.seed;

  // --- world ---
  auto scene = sitl::buildScene(scene_arg, {.seed = seed, .up = up});
  if (!scene) return fail2("scene '" + scene_arg + "': " + scene.error());
  sitl::ViewParams view;
  view.min_m = params.view.min_m;
  view.max_m = params.view.max_m;
  view.cone_rad = params.view.cone_deg * M_PI / 180.0;
  view.half_fov_rad = params.view.half_fov_deg * M_PI / 180.0;
  auto grid = sitl::VoxelGrid::build(scene->world, {.resolution_m = params.map.resolution_m});
  if (!grid) return fail2("scene '" + scene_arg + "': " + grid.error());
  const auto faces = grid->exposedFaces();
  if (faces.empty()) return fail2("scene '" + scene_arg + "': no exposed infrastructure face");
  const auto insp = sitl::computeInspectable(
      *grid, faces, {.view = view, .clearance_m = params.vehicle.radius_m + params.vehicle.safety_margin_m});
  const auto counts = sitl::countInspectable(*grid, faces, insp);

  ::mkdir(out_dir.c_str(), 0755);
  struct stat st {};
  if (::stat(out_dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return fail2("cannot create --out " + out_dir);
  const std::string dir = out_dir + "/";
  if (auto r = scene->world.writeInfrastructureStl(dir + "scene_infrastructure.stl"); !r) {
    std::fprintf(stderr, "gatsbi-sitl: %s\n", r.error().c_str());
    return 1;
  }

  // --- the mission: mission.waypoints, or a lap around the infrastructure (relative to home) ---
  const sitl::Aabb box = scene->world.infrastructureAabb();
  const sitl::Vec3 home = scene->home_enu_m;
  if (params.mission.waypoints.empty()) {
    const double z = std::max(box.min_enu_m.z() + 0.5 * (box.max_enu_m.z() - box.min_enu_m.z()),
                              scene->ground_z_m + params.vehicle.takeoff_altitude_m);
    const double x0 = box.min_enu_m.x() - standoff_m, x1 = box.max_enu_m.x() + standoff_m;
    const double y0 = box.min_enu_m.y() - standoff_m, y1 = box.max_enu_m.y() + standoff_m;
    // Start at the corner nearest home, go round, close the lap.
    const double corners[4][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
    int first = 0;
    double best = 1e300;
    for (int c = 0; c < 4; ++c) {
      const double d = std::hypot(corners[c][0] - home.x(), corners[c][1] - home.y());
      if (d < best) best = d, first = c;
    }
    for (int k = 0; k <= 4; ++k) {
      const auto& c = corners[(first + k) % 4];
      params.mission.waypoints.push_back({c[0] - home.x(), c[1] - home.y(), z - home.z()});
    }
  }

  // --- transports, devices, the flight topology ---
  sim::SteppedClock clock;
  sim::PipeByteStreamPair mav(64 * 1024);
  sim::MemoryDatagramPair lidar_link(512);
  sitl::AutopilotConfig ap_config;
  ap_config.home_enu_m = home;
  ap_config.system_id = 1;
  sitl::AutopilotEmulator ap(mav.a(), ap_config);
  sitl::Vlp16Config lidar_config;
  lidar_config.rpm = params.sitl.lidar_revolutions_per_s * 60.0;
  lidar_config.max_range_m = params.lidar.max_range_m;
  sitl::Vlp16Emulator lidar(scene->world, lidar_config);
  sitl::LabelSideChannel labels(lidar_config.hour_offset_us);

  const std::string log_path = dir + "flight.log";
  std::remove(log_path.c_str());
  linux_io::FileStorage log_file;
  if (log_file.open(log_path.c_str()) != exec::IoStatus::kOk) {
    std::fprintf(stderr, "gatsbi-sitl: cannot open %s\n", log_path.c_str());
    return 1;
  }
  firmware::PlatformIo io{clock, log_file};
  io.autopilot = &mav.b();
  io.lidar_data = &lidar_link.b();
  io.point_labels = &labels;
  io.echo_events = false;
  firmware::Topology topo(params, io, firmware::versionInfo().version);
  if (auto problems = topo.build(setup.schedule); !problems.empty()) {
    std::fputs(config::formatProblems(setup.schedule_path, problems).c_str(), stderr);
    return 2;
  }
  auto& sched = topo.scheduler();
  constexpr std::uint32_t kWorkUnitsPerUs = 10;  // lockstep: anytime budgets in work units
  sched.setAnytimeWorkUnitsPerUs(kWorkUnitsPerUs);
  topo.flightLog().writeConfig(clock.nowUs(), setup.config_text);
  topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, firmware::versionLine());
  {
    std::string line = "sitl: scene=" + scene->name + " source=" + scene->source + " seed=" + std::to_string(seed) +
                       " planner=lap waypoints=" + std::to_string(params.mission.waypoints.size());
    topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, line);
  }
  if (!sched.start().ok()) return 2;

  // --- run folder tables ---
  std::ofstream path_csv(dir + "path.csv"), coverage_csv(dir + "coverage.csv"), captures_csv(dir + "captures.csv");
  path_csv << "t_s,x_m,y_m,z_m\n";
  coverage_csv << "t_s,distance_m,inspected,inspectable\n";
  captures_csv << "t_s,x_m,y_m,z_m,axis_x,axis_y,axis_z,image\n";  // no captures yet (see README)
  const std::size_t inspected_voxels = 0;  // no pictures are taken by the lap

  const exec::TimeUs frame_us = static_cast<exec::TimeUs>(sched.frameUs());
  const exec::TimeUs max_us = static_cast<exec::TimeUs>(max_sim_s * 1e6);
  double distance_m = 0, compute_total_s = 0, compute_max_s = 0;
  exec::TimeUs armed_us = 0;
  sitl::Vec3 last_pos = ap.positionEnu();
  sitl::SensorPose last_sensor = sensorPose(ap);
  exec::TimeUs last_t = 0;
  bool was_armed = false;
  const auto wall0 = std::chrono::steady_clock::now();
  auto progress = [&](exec::TimeUs t) {
    std::fprintf(stderr, "[sitl] %s t=%7.1f s inspected %zu/%zu distance %.1f m replans 0 phase %s\n",
                 scene->name.c_str(), t * 1e-6, inspected_voxels, counts.inspectable_voxels, distance_m,
                 std::string(firmware::toString(topo.mission().phase())).c_str());
  };
  exec::TimeUs t = 0;
  bool done = false;
  for (std::uint64_t n = 0; t <= max_us; ++n) {
    t = static_cast<exec::TimeUs>(n) * frame_us;
    clock.setUs(t);
    ap.stepTo(t);
    const sitl::SensorPose now_sensor = sensorPose(ap);
    sitl::LinearSensorTrajectory traj(static_cast<double>(last_t), last_sensor, static_cast<double>(t), now_sensor);
    lidar.emitUntil(static_cast<double>(t), traj, [&](const sitl::Vlp16Packet& p) {
      labels.push(p);
      lidar_link.a().send(p.bytes);
    });
    last_sensor = now_sensor;
    last_t = t;

    const auto c0 = std::chrono::steady_clock::now();
    sched.runFrame();
    const double dt_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
    compute_total_s += dt_s;
    compute_max_s = std::max(compute_max_s, dt_s);

    const sitl::Vec3 pos = ap.positionEnu();
    if (ap.armed()) {
      distance_m += (pos - last_pos).norm();
      armed_us += frame_us;
      was_armed = true;
    }
    last_pos = pos;
    if (t % 100'000 == 0) {
      char b[128];
      std::snprintf(b, sizeof b, "%.2f,%.3f,%.3f,%.3f\n", t * 1e-6, pos.x(), pos.y(), pos.z());
      path_csv << b;
    }
    if (t % 1'000'000 == 0) {
      coverage_csv << num(t * 1e-6, 1) << ',' << num(distance_m, 2) << ',' << inspected_voxels << ','
                   << counts.inspectable_voxels << '\n';
    }
    if (t % 10'000'000 == 0) progress(t);
    const auto phase = topo.mission().phase();
    if ((phase == firmware::MissionPhase::kDone || phase == firmware::MissionPhase::kAborted ||
         phase == firmware::MissionPhase::kIdle) &&
        (was_armed || phase == firmware::MissionPhase::kIdle) && !ap.armed()) {
      done = true;
      break;
    }
  }
  progress(t);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const bool mission_ok = done && topo.mission().phase() == firmware::MissionPhase::kDone;

  char text[1024];
  std::size_t tn = topo.mapTask().describe(text);
  topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, "sitl: map " + std::string(text, tn));
  const exec::IoStatus flushed = topo.shutdown();
  log_file.close();

  {
    std::ofstream bt(dir + "map.bt", std::ios::binary);
    topo.semanticMap().writeBinaryTree(bt);
  }
  {
    std::ofstream faces_csv(dir + "faces.csv");
    faces_csv << "i,j,k,face,inspected,capture_index,distance_m,angle_deg\n";
    for (const auto& f : faces) {
      faces_csv << f.voxel.i << ',' << f.voxel.j << ',' << f.voxel.k << ',' << sitl::faceName(f.dir) << ",0,-1,,\n";
    }
  }
  const std::string sha = fileSha256(log_path);
  const auto& mc = topo.semanticMap().counts();
  std::ostringstream r;
  r << "{\"scene\": " << jsonString(scene->name) << ", \"object_voxels\": " << counts.infrastructure_voxels
    << ", \"inspectable_voxels\": " << counts.inspectable_voxels << ", \"inspected_voxels\": " << inspected_voxels
    << ", \"flight_time_s\": " << num(armed_us * 1e-6, 2) << ", \"flight_distance_m\": " << num(distance_m, 2)
    << ", \"compute_s_max_iteration\": " << num(compute_max_s, 6) << ", \"compute_s_total\": " << num(compute_total_s, 3)
    << ", \"replans\": 0, \"oracle_distance_m\": null, \"log_sha256\": \"" << sha << "\""
    << ", \"planner\": \"lap\", \"seed\": " << seed << ", \"captures\": 0, \"mission_phase\": "
    << jsonString(firmware::toString(topo.mission().phase()))
    << ", \"waypoints\": " << params.mission.waypoints.size()
    << ", \"waypoints_reached\": " << topo.mission().counters().waypoints_reached
    << ", \"exposed_faces\": " << counts.exposed_faces << ", \"inspectable_faces\": " << counts.inspectable_faces
    << ", \"map_infrastructure_voxels\": " << (mc.infra_uninspected + mc.infra_inspected)
    << ", \"map_obstacle_voxels\": " << mc.obstacle << ", \"map_free_voxels\": " << mc.free
    << ", \"label_lookups\": " << labels.lookedUp() << ", \"label_misses\": " << labels.misses()
    << ", \"lidar_packets\": " << lidar.stats().packets << ", \"sim_time_s\": " << num(t * 1e-6, 2)
    << ", \"wall_time_s\": " << num(wall_s, 2) << ", \"realtime_factor\": " << num(t * 1e-6 / std::max(wall_s, 1e-9), 1)
    << "}";
  {
    std::ofstream rj(dir + "result.json");
    rj << r.str() << "\n";
  }
  if (json) std::printf("%s\n", r.str().c_str());
  else std::printf("gatsbi-sitl: %s: mission %s, %.1f s simulated in %.1f s wall; run folder %s\n", scene->name.c_str(),
                   std::string(firmware::toString(topo.mission().phase())).c_str(), t * 1e-6, wall_s, out_dir.c_str());
  if (flushed != exec::IoStatus::kOk) return 1;
  return mission_ok ? 0 : 1;
}
