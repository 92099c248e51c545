// gatsbi-sitl: one lockstep SITL mission (CONTRACT.md). See README.md beside this file.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <deque>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/inspect/viewpoints.hpp"
#include "core/mission/leg_source.hpp"
#include "core/mission/settings.hpp"
#include "core/vision/defects.hpp"
#include "core/vision/image_source.hpp"
#include "core/exec/alloc_hooks.hpp"
#include "core/exec/arena.hpp"
#include "drivers/linux/file_storage.hpp"
#include "drivers/linux/memory.hpp"
#include "drivers/linux/monotonic_clock.hpp"
#include "drivers/mavlink/sha256.hpp"
#include "drivers/sim/memory_transport.hpp"
#include "drivers/sim/stepped_clock.hpp"
#include "firmware/map_integrate.hpp"
#include "firmware/setup.hpp"
#include "firmware/topology.hpp"
#include "firmware/version.hpp"
#include "tools/sitl/runner/labels.hpp"
#include "tools/sitl/runner/leftovers.hpp"
#include "tools/sitl/baselines/baselines.hpp"
#include "tools/sitl/world/autopilot.hpp"
#include "tools/sitl/world/camera.hpp"
#include "tools/sitl/world/lidar.hpp"
#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace {
using namespace gatsbi;

constexpr const char* kUsage =
    "usage: gatsbi-sitl --scene NAME|FILE [--up z|y] [--planner gatsbi|oracle|sip|frontier|lap] [--seed N]\n"
    "                   --out DIR [--json] [--config FILE] [--max-sim-s S] [--images all|none]\n"
    "                   [--lap-standoff-m M] [--no-oracle]\n"
    "  One lockstep SITL mission: the flight topology (firmware/) against the simulated world.\n"
    "  --planner: gatsbi (default; the onboard GATSBI loop), frontier (onboard frontier exploration\n"
    "             baseline), oracle (GTSP tour over the ground-truth voxels, planned before take-off),\n"
    "             sip (one viewpoint per mesh triangle, a TSP tour, legs planned against the mesh only),\n"
    "             lap (mission.waypoints, or a rectangular lap around the infrastructure; no pictures).\n"
    "  --config:  default config/sitl.toml of the source tree.\n"
    "  --max-sim-s: stop after S simulated seconds (default 3600; exit 1 if the mission is not done).\n"
    "  --images:  write every picture to DIR/images (default all).\n"
    "  --no-oracle: do not plan the oracle route for oracle_distance_m (null then).\n"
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
sitl::SensorPose sensorPose(const sitl::AutopilotEmulator& ap, const vlp16::RigidTransform& m) {
  Eigen::Matrix3d r_body_sensor;
  r_body_sensor << m.rotation[0], m.rotation[1], m.rotation[2], m.rotation[3], m.rotation[4], m.rotation[5],
      m.rotation[6], m.rotation[7], m.rotation[8];
  const Eigen::Matrix3d r_enu_body = ap.enuFromBody().toRotationMatrix();
  sitl::SensorPose p;
  p.position_enu_m = ap.positionEnu() + r_enu_body * sitl::Vec3(m.translation_m[0], m.translation_m[1], m.translation_m[2]);
  p.enu_from_sensor = r_enu_body * r_body_sensor;
  return p;
}

// The camera emulator's pictures as the executive's ImageSource (RGB8, the camera pose in the
// optical frame), each kept with its crack mask until the detector releases it; and the sink that
// scores the detector's defects against the planted cracks and collects them for detections.json.
class SitlImages final : public vision::ImageSource, public vision::DefectSink {
 public:
  struct Scores {
    std::uint64_t pictures = 0, pictures_with_cracks = 0, pictures_with_cracks_detected = 0;
    std::uint64_t boxes = 0, true_boxes = 0, false_boxes = 0, unplaced = 0;
    std::set<std::uint32_t> cracks_seen, cracks_detected;
  };
  void push(const sitl::CameraFrame& f, std::uint32_t index, exec::TimeUs t_us, std::string name) {
    Slot s;
    s.width = f.width_px;
    s.height = f.height_px;
    s.rgb.resize(static_cast<std::size_t>(f.width_px) * f.height_px * 3);
    for (std::size_t i = 0; i < f.grey.size(); ++i) s.rgb[3 * i] = s.rgb[3 * i + 1] = s.rgb[3 * i + 2] = f.grey[i];
    s.mask = f.mask;
    for (const auto& c : f.cracks)
      if (c.pixels >= kMinCrackPixels) s.cracks.push_back(c.id);
    s.name = std::move(name);
    s.capture.capture_index = index;
    s.capture.t_us = t_us;
    const Eigen::Vector3d z = f.pose.axis_unit.normalized();
    Eigen::Vector3d x = z.cross(f.pose.up_unit);
    if (x.norm() < 1e-9) x = z.cross(Eigen::Vector3d::UnitY());
    x.normalize();
    const Eigen::Vector3d y = z.cross(x);  // image down
    Eigen::Matrix3d r;
    r.col(0) = x;
    r.col(1) = y;
    r.col(2) = z;
    const Eigen::Quaterniond q(r);
    s.capture.pose.position_enu_m = {f.pose.position_enu_m.x(), f.pose.position_enu_m.y(), f.pose.position_enu_m.z()};
    s.capture.pose.enu_from_camera = {q.w(), q.x(), q.y(), q.z()};
    slots_.push_back(std::move(s));
  }
  bool next(vision::Capture& out) override {
    for (Slot& s : slots_) {
      if (s.handed) continue;
      s.handed = true;
      s.capture.image = {s.rgb.data(), static_cast<std::uint32_t>(s.width), static_cast<std::uint32_t>(s.height),
                         static_cast<std::size_t>(s.width) * 3};
      s.capture.image_name = s.name;
      out = s.capture;
      return true;
    }
    return false;
  }
  void release(const vision::Capture& c) override {
    for (auto it = slots_.begin(); it != slots_.end(); ++it) {
      if (it->handed && it->capture.capture_index == c.capture_index) {
        slots_.erase(it);
        return;
      }
    }
  }
  void onPicture(const vision::Capture& c, std::span<const vision::DefectEntry> defects) override {
    const Slot* slot = nullptr;
    for (const Slot& s : slots_)
      if (s.handed && s.capture.capture_index == c.capture_index) slot = &s;
    if (slot == nullptr) return;
    ++scores_.pictures;
    for (std::uint32_t id : slot->cracks) scores_.cracks_seen.insert(id);
    bool found = false;
    for (const vision::DefectEntry& e : defects) {
      if (!crop_dir_.empty()) {  // the image crop of the defect, as detections.json names it
        const vision::BoxPx crop = vision::cropBox(e.defect.crop_box_px, static_cast<std::uint32_t>(slot->width),
                                                   static_cast<std::uint32_t>(slot->height));
        std::vector<std::uint8_t> bytes(vision::cropPgmBytes(crop));
        const std::size_t n = vision::writeCropPgm(c.image, crop, bytes);
        const vision::CropName name = vision::cropFileName(e.capture_index, e.index);
        if (n > 0) std::ofstream(crop_dir_ + std::string(name.view()), std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(n));
      }
      ++scores_.boxes;
      entries_.push_back(e);
      names_.push_back(slot->name);
      const vision::BoxPx& b = e.defect.crop_box_px;
      std::uint64_t hits = 0;
      for (std::int32_t y = std::max<std::int32_t>(b.y_min, 0); y < std::min<std::int32_t>(b.y_max, slot->height); ++y)
        for (std::int32_t x = std::max<std::int32_t>(b.x_min, 0); x < std::min<std::int32_t>(b.x_max, slot->width); ++x)
          hits += slot->mask[static_cast<std::size_t>(y) * slot->width + x] != 0;
      if (hits > 0) {
        ++scores_.true_boxes;
        found = true;
      } else {
        ++scores_.false_boxes;
      }
    }
    if (!slot->cracks.empty()) {
      ++scores_.pictures_with_cracks;
      if (found) {
        ++scores_.pictures_with_cracks_detected;
        for (std::uint32_t id : slot->cracks) scores_.cracks_detected.insert(id);
      }
    }
  }
  const Scores& scores() const { return scores_; }
  // Where crops go (the run folder; "crops/" is created beside): empty = none written.
  void setRunFolder(const std::string& dir) {
    crop_dir_ = dir;
    ::mkdir((dir + "crops").c_str(), 0755);
  }
  std::size_t pending() const { return slots_.size(); }
  // detections.json: one object per defect.
  std::string json() const {
    std::string out = "[";
    char buf[2048];
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      vision::DefectEntry e = entries_[i];
      e.image = names_[i];
      const std::size_t n = vision::formatDefectJson(e, buf);
      out += (i ? ",\n" : "\n");
      out.append(buf, n);
    }
    return out + "\n]\n";
  }
  static constexpr std::uint32_t kMinCrackPixels = 20;  // a crack counts as visible from this many mask pixels

 private:
  struct Slot {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb, mask;
    std::vector<std::uint32_t> cracks;
    std::string name;
    vision::Capture capture;
    bool handed = false;
  };
  std::deque<Slot> slots_;
  std::vector<vision::DefectEntry> entries_;
  std::vector<std::string> names_;
  Scores scores_;
  std::string crop_dir_;
};

}  // namespace

int main(int argc, char** argv) {
  std::string scene_arg, out_dir, planner = "gatsbi", config_path = GATSBI_SOURCE_DIR "/config/sitl.toml";
  sitl::UpAxis up = sitl::UpAxis::kZ;
  bool json = false, have_seed = false, images = true, want_oracle = true;
  std::uint64_t seed = 0;
  double max_sim_s = 3600, standoff_m = 8.0;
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
    } else if (a == "--images") {
      const std::string v = value();
      if (v == "all") images = true;
      else if (v == "none") images = false;
      else return fail2("--images must be all or none");
    } else if (a == "--no-oracle") {
      want_oracle = false;
    } else if (a == "--lap-standoff-m") {
      standoff_m = std::atof(value().c_str());
      if (!(standoff_m > 0)) return fail2("--lap-standoff-m needs a positive number");
    } else {
      std::fprintf(stderr, "gatsbi-sitl: unknown argument '%s'\n%s", argv[i], kUsage);
      return 2;
    }
  }
  const bool onboard = planner == "gatsbi" || planner == "frontier";
  const bool baseline = planner == "oracle" || planner == "sip";
  if (!onboard && !baseline && planner != "lap")
    return fail2("unknown planner '" + planner + "' (gatsbi, oracle, sip, frontier, lap)");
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
  if (onboard || baseline) {
    if (!params.mission.waypoints.empty()) return fail2("--planner " + planner + " inspects: the configuration's mission.waypoints must be empty");
    params.mission.planner = planner == "frontier" ? config::MissionPlanner::kFrontier : config::MissionPlanner::kGatsbi;
  }

  // --- world and its ground truth ---
  auto scene = sitl::buildScene(scene_arg, {.seed = seed, .up = up});
  if (!scene) return fail2("scene '" + scene_arg + "': " + scene.error());
  // The world's ground is the map's: below map.ground_height_m the map calls every return ground
  // and the planner plans nothing. A procedural scene stands on z = 0, a mesh on its lowest point,
  // which need not be 0: inspection_world's is -2.72 m, and with the configuration's 0 its bottom
  // 2.7 m was mapped as ground and lay outside the planning bounds.
  if (params.map.ground_height_m != scene->ground_z_m) {
    std::fprintf(stderr, "gatsbi-sitl: map.ground_height_m %.3f -> %.3f m, the scene's ground\n", params.map.ground_height_m,
                 scene->ground_z_m);
    params.map.ground_height_m = scene->ground_z_m;
  }
  sitl::ViewParams view;
  view.min_m = params.view.min_m;
  view.max_m = params.view.max_m;
  view.cone_rad = params.view.cone_deg * M_PI / 180.0;
  view.half_fov_rad = params.view.half_fov_deg * M_PI / 180.0;
  auto grid = sitl::VoxelGrid::build(scene->world, {.resolution_m = params.map.resolution_m});
  if (!grid) return fail2("scene '" + scene_arg + "': " + grid.error());
  const auto faces = grid->exposedFaces();
  if (faces.empty()) return fail2("scene '" + scene_arg + "': no exposed infrastructure face");
  // The mission's own candidate settings: the clearance its viewpoints keep (vehicle radius +
  // safety margin) and, below, its margins.
  const inspect::CandidateConfig planner_candidates = mission::plannerSettingsFromParams(params, 1).candidates;
  // The contract's clearance, exactly (the planner's viewpoints keep the leg checker's pad beyond it).
  const double clearance_m = params.vehicle.radius_m + params.vehicle.safety_margin_m;
  const auto insp = sitl::computeInspectable(*grid, faces, {.view = view, .clearance_m = clearance_m});
  const auto counts = sitl::countInspectable(*grid, faces, insp);
  // The same with the planner's margins (the mission's CandidateConfig: band, cone and FOV margins,
  // the FOV's with the capture yaw tolerance; the band shrunk by the capture tolerance at each end
  // too, cone and FOV by asin(tolerance / nearest distance) more): what a planner that keeps its
  // picture valid from anywhere within the capture tolerance can reach at best. A voxel inspectable
  // only from a shell thinner than that (covered_bridge's deck and roof inside, 3 m apart with
  // 1.1 m of clearance each) counts in inspectable_voxels but not here.
  std::size_t inspectable_with_margin = 0;
  {
    const inspect::CandidateConfig& margins = planner_candidates;
    sitl::ViewParams tight = view;
    const double tol_m = params.mission.capture_tolerance_m;
    tight.min_m += margins.margin_distance_m + tol_m;
    tight.max_m -= margins.margin_distance_m + tol_m;
    const double tol_rad = std::asin(std::min(1.0, tol_m / std::max(tight.min_m, 1e-3)));
    tight.cone_rad = std::max(0.0, tight.cone_rad - margins.margin_cone_rad - tol_rad);
    tight.half_fov_rad = std::max(0.0, tight.half_fov_rad - margins.margin_fov_rad - tol_rad);
    if (tight.max_m > tight.min_m) {
      const auto insp_margin = sitl::computeInspectable(*grid, faces, {.view = tight, .clearance_m = clearance_m});
      inspectable_with_margin = sitl::countInspectable(*grid, faces, insp_margin).inspectable_voxels;
    }
  }
  // Voxel of each face (faces are sorted by voxel): an id per distinct voxel.
  std::vector<std::int32_t> face_voxel(faces.size());
  std::int32_t voxel_ids = 0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (f > 0 && !(faces[f].voxel == faces[f - 1].voxel)) ++voxel_ids;
    face_voxel[f] = voxel_ids;
  }
  ++voxel_ids;

  ::mkdir(out_dir.c_str(), 0755);
  struct stat st {};
  if (::stat(out_dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return fail2("cannot create --out " + out_dir);
  const std::string dir = out_dir + "/";
  if (images) ::mkdir((dir + "images").c_str(), 0755);
  if (auto r = scene->world.writeInfrastructureStl(dir + "scene_infrastructure.stl"); !r) {
    std::fprintf(stderr, "gatsbi-sitl: %s\n", r.error().c_str());
    return 1;
  }
  const sitl::Vec3 home = scene->home_enu_m;

  // --- baselines planned before take-off (and the oracle's distance for every planner) ---
  const auto plan_t0 = std::chrono::steady_clock::now();
  std::optional<mission::Route> route;
  std::string baseline_note;
  double oracle_distance_m = std::numeric_limits<double>::quiet_NaN();
  double baseline_plan_s = 0.0;
  namespace bl = sitl::baselines;
  bl::BaselineOptions bopt;
  bopt.view = view;
  bopt.vehicle_radius_m = params.vehicle.radius_m;
  bopt.safety_margin_m = params.vehicle.safety_margin_m;
  bopt.takeoff_altitude_m = params.vehicle.takeoff_altitude_m;
  bopt.seed = params.planner.seed;
  auto describePlan = [](const std::string& name, const bl::BaselinePlan& p) {
    const auto& rp = p.report;
    return name + ": stops=" + std::to_string(rp.stops) + " skipped_stops=" + std::to_string(rp.skipped_stops) +
           " length_m=" + num(rp.length_m, 1) + " expected_voxels=" + std::to_string(rp.expected_inspected_voxels) +
           " collisions=" + std::to_string(rp.collisions) + " unsafe_legs=" + std::to_string(rp.unsafe_legs);
  };
  if (planner == "oracle" || (want_oracle && planner != "lap")) {
    bl::BaselinePlan o = bl::planOracleRoute(*scene, *grid, bopt);
    if (!o.ok()) {
      if (planner == "oracle") return fail2(std::string("oracle: ") + bl::toString(o.status) + ": " + o.detail);
      baseline_note = std::string("oracle: ") + bl::toString(o.status) + ": " + o.detail;
    } else {
      oracle_distance_m = o.report.length_m;
      if (planner == "oracle") {
        baseline_note = describePlan("oracle", o);
        route = std::move(o.route);
      }
    }
  }
  if (planner == "sip") {
    bl::BaselinePlan sp = bl::planSipRoute(*scene, *grid, bopt);
    if (!sp.ok()) return fail2(std::string("sip: ") + bl::toString(sp.status) + ": " + sp.detail);
    baseline_note = describePlan("sip", sp);
    route = std::move(sp.route);
  }
  if (baseline) baseline_plan_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - plan_t0).count();
  std::optional<mission::RouteSource> route_source;
  if (route) route_source.emplace(*route);

  // --- the lap: mission.waypoints, or a lap around the infrastructure (relative to home) ---
  const sitl::Aabb box = scene->world.infrastructureAabb();
  if (planner == "lap" && params.mission.waypoints.empty()) {
    const double z = std::max(box.min_enu_m.z() + 0.5 * (box.max_enu_m.z() - box.min_enu_m.z()),
                              scene->ground_z_m + params.vehicle.takeoff_altitude_m);
    const double x0 = box.min_enu_m.x() - standoff_m, x1 = box.max_enu_m.x() + standoff_m;
    const double y0 = box.min_enu_m.y() - standoff_m, y1 = box.max_enu_m.y() + standoff_m;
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

  // --- the memory budget ---
  // From here on the heap is the flight build's arena of exec.memory_budget_mib, as in gatsbi: the
  // world, its truth grid and the baselines' plans were made before and stay on malloc, so the
  // arena's peak is the flight side's (plus the runner's per-frame scratch: packets, pictures).
  const std::size_t arena_bytes = static_cast<std::size_t>(params.exec.memory_budget_mib) << 20;
  linux_io::Reservation arena_mem = linux_io::reserveMemory(arena_bytes, false);
  if (arena_mem.base == nullptr) return fail2(arena_mem.error + " (exec.memory_budget_mib)");
  static exec::Arena arena;
  arena.reset(arena_mem.base, arena_mem.bytes);
  exec::installGlobalArena(&arena);

  // --- transports, devices, the flight topology ---
  sim::SteppedClock clock;
  linux_io::MonotonicClock wall_clock;
  sim::PipeByteStreamPair mav(64 * 1024);
  sim::MemoryDatagramPair lidar_link(512);
  sitl::AutopilotConfig ap_config;
  ap_config.home_enu_m = home;
  ap_config.system_id = 1;
  ap_config.gimbal_pitch_min_rad = params.camera.pitch_min_deg * M_PI / 180.0;
  ap_config.gimbal_pitch_max_rad = params.camera.pitch_max_deg * M_PI / 180.0;
  sitl::AutopilotEmulator ap(mav.a(), ap_config);
  sitl::Vlp16Config lidar_config;
  lidar_config.rpm = params.sitl.lidar_revolutions_per_s * 60.0;
  lidar_config.max_range_m = params.lidar.max_range_m;
  lidar_config.revolution_stride = params.sitl.lidar_revolution_stride;
  lidar_config.hour_offset_us = static_cast<std::int64_t>(std::llround(params.sitl.lidar_clock_start_s * 1e6));
  sitl::Vlp16Emulator lidar(scene->world, lidar_config);
  sitl::LabelSideChannel labels(lidar_config.hour_offset_us);
  sitl::CameraIntrinsics intrinsics;
  intrinsics.width_px = static_cast<int>(params.camera.image_width_px);
  intrinsics.height_px = static_cast<int>(params.camera.image_height_px);
  intrinsics.half_fov_rad = view.half_fov_rad;
  sitl::CrackOptions crack_options;
  crack_options.seed = seed;
  sitl::CameraEmulator camera(scene->world, intrinsics, crack_options);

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
  io.route = route_source ? &*route_source : nullptr;
  io.wall_clock = &wall_clock;
  SitlImages pictures;
  pictures.setRunFolder(dir);
  io.images = &pictures;
  io.defects = &pictures;
  io.detector_model_path = setup.detector_model_path;
  firmware::Topology topo(params, io, firmware::versionInfo().version);
  if (auto problems = topo.build(setup.schedule); !problems.empty()) {
    std::fputs(config::formatProblems(setup.schedule_path, problems).c_str(), stderr);
    return 2;
  }
  const bool topo_detector = topo.detector() != nullptr;
  // The flight says so on its console and to the ground station; in SITL stdout is the result.
  if (!topo.detectorOffReason().empty())
    std::fprintf(stderr, "[sitl] %s (the flight goes on without it)\n", topo.detectorOffReason().c_str());
  auto& sched = topo.scheduler();
  constexpr std::uint32_t kWorkUnitsPerUs = 10;  // lockstep: anytime budgets in work units
  static_assert(kWorkUnitsPerUs * 1000 == firmware::kPlannerWorkUnitsPerMs, "one work-unit rate for the planner and the scheduler");
  sched.setAnytimeWorkUnitsPerUs(kWorkUnitsPerUs);
  topo.flightLog().writeConfig(clock.nowUs(), setup.config_text);
  topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, firmware::versionLine());
  {
    char ground[48];
    std::snprintf(ground, sizeof ground, " ground_z_m=%.3f", scene->ground_z_m);
    std::string line = "sitl: scene=" + scene->name + " source=" + scene->source + " seed=" + std::to_string(seed) +
                       " planner=" + planner + " waypoints=" + std::to_string(params.mission.waypoints.size()) + ground;
    if (route) line += " route_legs=" + std::to_string(route->legs.size());
    if (!baseline_note.empty()) line += " " + baseline_note;
    topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, line);
  }
  if (!sched.start().ok()) return 2;

  // --- run folder tables ---
  std::ofstream path_csv(dir + "path.csv"), coverage_csv(dir + "coverage.csv"), captures_csv(dir + "captures.csv");
  double min_clearance_m = 4.0, min_clearance_t_s = -1.0, closer_than_radius_s = 0.0;
  // The flight side's sensor pose against the truth: position error (m) and attitude error (deg).
  struct PoseErrors {
    std::vector<double> attitude_deg;
    double position_max_m = 0;
    void add(double p_m, double a_deg) {
      position_max_m = std::max(position_max_m, p_m);
      attitude_deg.push_back(a_deg);
    }
    double attitudeMeanDeg() const {
      if (attitude_deg.empty()) return 0.0;
      double sum = 0;
      for (const double a : attitude_deg) sum += a;
      return sum / static_cast<double>(attitude_deg.size());
    }
    double attitudeQuantileDeg(double q) {
      if (attitude_deg.empty()) return 0.0;
      const auto k = static_cast<std::size_t>(q * static_cast<double>(attitude_deg.size() - 1));
      std::nth_element(attitude_deg.begin(), attitude_deg.begin() + static_cast<std::ptrdiff_t>(k), attitude_deg.end());
      return attitude_deg[k];
    }
  } pose_error;
  // Take-off and landing are near the ground; clearance counts from the lowest height paths keep
  // (one ground voxel plus the clearance).
  const double ground_clear_z_m = scene->ground_z_m + grid->resolution_m() + params.vehicle.radius_m + params.vehicle.safety_margin_m;
  path_csv << "t_s,x_m,y_m,z_m\n";
  coverage_csv << "t_s,distance_m,inspected,inspectable\n";
  captures_csv << "t_s,x_m,y_m,z_m,axis_x,axis_y,axis_z,image\n";

  // Ground-truth coverage from the pictures actually taken (the contract's rule on the truth grid).
  struct FaceHit {
    std::int32_t capture = -1;
    double distance_m = 0, angle_deg = 0;
  };
  std::vector<FaceHit> face_hit(faces.size());
  std::vector<std::uint8_t> voxel_done(static_cast<std::size_t>(voxel_ids), 0);
  std::size_t inspected_voxels = 0;
  std::int32_t captures = 0;
  double distance_m = 0;
  const bool gimbal = params.camera.mount == config::CameraMount::kGimbal;
  const double fixed_pitch = params.camera.mount == config::CameraMount::kUp     ? M_PI / 2
                             : params.camera.mount == config::CameraMount::kDown ? -M_PI / 2
                                                                                  : params.camera.pitch_deg * M_PI / 180.0;
  ap.setCameraCallback([&](const sitl::CameraTriggerEvent& e) {
    const double pitch = gimbal ? e.gimbal_pitch_rad : fixed_pitch;
    const sitl::CameraPose pose = sitl::cameraPoseFromBody(e.position_enu_m, e.enu_from_body, -pitch);
    const std::int32_t index = captures++;
    char name[32];
    std::snprintf(name, sizeof name, "%06d.pgm", index);
    char row[256];
    std::snprintf(row, sizeof row, "%.3f,%.4f,%.4f,%.4f,%.6f,%.6f,%.6f,%s\n", static_cast<double>(e.time_us) * 1e-6,
                  pose.position_enu_m.x(), pose.position_enu_m.y(), pose.position_enu_m.z(), pose.axis_unit.x(),
                  pose.axis_unit.y(), pose.axis_unit.z(), images ? (std::string("images/") + name).c_str() : "");
    captures_csv << row;
    for (const std::size_t f : sitl::facesCoveredByPicture(*grid, faces, pose.position_enu_m, pose.axis_unit, view)) {
      if (face_hit[f].capture >= 0) continue;
      double d = 0, ang = 0;
      sitl::faceInspectedBy(*grid, faces[f], pose.position_enu_m, pose.axis_unit, view, &d, &ang);
      face_hit[f] = {index, d, ang * 180.0 / M_PI};
      auto& vd = voxel_done[static_cast<std::size_t>(face_voxel[f])];
      if (vd == 0) vd = 1, ++inspected_voxels;
    }
    if (images || topo_detector) {
      const sitl::CameraFrame frame = camera.render(pose);
      if (images) (void)sitl::writePgm(dir + "images/" + name, frame.width_px, frame.height_px, frame.grey);
      if (topo_detector) pictures.push(frame, static_cast<std::uint32_t>(index), e.time_us, images ? std::string("images/") + name : std::string());
    }
  });

  const exec::TimeUs frame_us = static_cast<exec::TimeUs>(sched.frameUs());
  const exec::TimeUs max_us = static_cast<exec::TimeUs>(max_sim_s * 1e6);
  double frames_compute_s = 0;
  exec::TimeUs armed_us = 0;
  sitl::Vec3 last_pos = ap.positionEnu();
  const vlp16::RigidTransform lidar_mount = firmware::lidarMountInBody(params.lidar);
  sitl::SensorPose last_sensor = sensorPose(ap, lidar_mount);
  exec::TimeUs last_t = 0;
  bool was_armed = false;
  const auto wall0 = std::chrono::steady_clock::now();
  auto replans = [&]() -> std::uint64_t { return topo.planner() != nullptr ? topo.planner()->counters().iterations : 0; };
  auto progress = [&](exec::TimeUs t) {
    std::fprintf(stderr, "[sitl] %s %s t=%7.1f s inspected %zu/%zu distance %.1f m replans %llu captures %d phase %s\n",
                 scene->name.c_str(), planner.c_str(), t * 1e-6, inspected_voxels, counts.inspectable_voxels, distance_m,
                 static_cast<unsigned long long>(replans()), captures,
                 std::string(firmware::toString(topo.mission().phase())).c_str());
  };
  exec::TimeUs t = 0;
  bool done = false;
  for (std::uint64_t n = 0; t <= max_us; ++n) {
    t = static_cast<exec::TimeUs>(n) * frame_us;
    clock.setUs(t);
    ap.stepTo(t);
    const sitl::SensorPose now_sensor = sensorPose(ap, lidar_mount);
    sitl::LinearSensorTrajectory traj(static_cast<double>(last_t), last_sensor, static_cast<double>(t), now_sensor);
    lidar.emitUntil(static_cast<double>(t), traj, [&](const sitl::Vlp16Packet& p) {
      labels.push(p);
      lidar_link.a().send(p.bytes);
    });
    // How well the flight side places the LiDAR (ten times a second, half a frame back, where the
    // pose history interpolates): its sensor pose against the true one.
    if (t % 100'000 == 0 && t > 0) {
      const double ts = static_cast<double>(t) - 0.5 * static_cast<double>(frame_us);
      vlp16::RigidTransform est;
      // On the scans' scale, which the flight side's pose history keeps: µs past the hour the
      // stream began in, going on past the top of the hour (not the packets' wrapped stamps).
      const double sensor_us = ts + static_cast<double>(lidar_config.hour_offset_us);
      if (topo.poseHistory().sensorPoseAt(sensor_us, est)) {
        const sitl::SensorPose tru = traj.poseAt(ts);
        Eigen::Matrix3d r;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) r(i, j) = est.rotation[static_cast<std::size_t>(i * 3 + j)];
        const double pe = (sitl::Vec3(est.translation_m[0], est.translation_m[1], est.translation_m[2]) - tru.position_enu_m).norm();
        const double ae = Eigen::AngleAxisd(r * tru.enu_from_sensor.transpose()).angle() * 180.0 / M_PI;
        pose_error.add(pe, ae);
      }
    }
    last_sensor = now_sensor;
    last_t = t;

    const auto c0 = std::chrono::steady_clock::now();
    sched.runFrame();
    frames_compute_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();

    const sitl::Vec3 pos = ap.positionEnu();
    if (ap.armed()) {
      distance_m += (pos - last_pos).norm();
      armed_us += frame_us;
      was_armed = true;
    }
    last_pos = pos;
    if (t % 100'000 == 0) {
      // Closest approach of the flown path to the world's true surfaces, structure, obstacles and
      // ground (armed, above take-off height): the clearance the vehicle really kept, against the
      // vehicle.radius_m + safety_margin_m it plans with.
      if (ap.armed() && pos.z() >= ground_clear_z_m) {
        const double d = scene->world.distanceToSurface(pos, 4.0);
        if (d < min_clearance_m) min_clearance_m = d, min_clearance_t_s = t * 1e-6;
        if (d < params.vehicle.radius_m) closer_than_radius_s += 0.1;
      }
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
  coverage_csv << num(t * 1e-6, 1) << ',' << num(distance_m, 2) << ',' << inspected_voxels << ',' << counts.inspectable_voxels << '\n';
  progress(t);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const bool mission_ok = done && topo.mission().phase() == firmware::MissionPhase::kDone;

  char text[1024];
  std::size_t tn = topo.mapTask().describe(text);
  topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, "sitl: map " + std::string(text, tn));
  if (topo.planner() != nullptr) {
    tn = topo.planner()->describe(text);
    topo.flightLog().writeText(clock.nowUs(), log::Severity::kInfo, "sitl: planner " + std::string(text, tn));
  }
  const exec::IoStatus flushed = topo.shutdown();
  log_file.close();

  {
    std::ofstream bt(dir + "map.bt", std::ios::binary);
    topo.semanticMap().writeBinaryTree(bt);
  }
  {
    std::ofstream faces_csv(dir + "faces.csv");
    faces_csv << "i,j,k,face,inspected,capture_index,distance_m,angle_deg\n";
    for (std::size_t f = 0; f < faces.size(); ++f) {
      const auto& fc = faces[f];
      const FaceHit& h = face_hit[f];
      faces_csv << fc.voxel.i << ',' << fc.voxel.j << ',' << fc.voxel.k << ',' << sitl::faceName(fc.dir) << ','
                << (h.capture >= 0 ? 1 : 0) << ',' << h.capture << ',';
      if (h.capture >= 0) faces_csv << num(h.distance_m, 3) << ',' << num(h.angle_deg, 2);
      else faces_csv << ',';
      faces_csv << '\n';
    }
  }
  { std::ofstream(dir + "detections.json") << pictures.json(); }
  const auto& ds = pictures.scores();

  // Computation: the onboard planner's per-iteration figures (wall clock), or the baseline's
  // planning before take-off as its single iteration.
  double compute_max_s = baseline_plan_s, compute_total_s = baseline_plan_s;
  // Of an iteration, only the replanning (map snapshot of V_BN, GTSP build and solve, collision
  // snapshot, lazy first edge), without the legs planned on request while its tour is flown.
  double replan_max_s = baseline_plan_s;
  std::uint64_t replan_count = baseline ? 1 : 0;
  if (const auto* pl = topo.planner(); pl != nullptr) {
    replan_max_s = 0.0;
    for (const auto& it : pl->iterations()) {
      double s = 0.0;
      for (const auto st : {mission::Stage::kGenerate, mission::Stage::kBuild, mission::Stage::kSolve, mission::Stage::kSnapshot,
                            mission::Stage::kLazy})
        s += it.stage_s[static_cast<int>(st)];
      replan_max_s = std::max(replan_max_s, s);
    }
    compute_max_s = pl->maxIterationComputeS();
    compute_total_s = pl->totalComputeS();
    replan_count = pl->counters().iterations;
  }
  // How well the onboard map's infrastructure matches the ground truth (same voxel indices).
  std::size_t map_infra_in_truth = 0, map_infra_total = 0;
  {
    std::vector<map::InfraVoxel> mv;
    map::InfraQuery q;
    q.uninspected_only = false;
    q.require_exposed = false;
    topo.semanticMap().infrastructureVoxels(q, mv);
    for (const auto& v : mv) {
      ++map_infra_total;
      if (grid->state({v.index.i, v.index.j, v.index.k}) == sitl::VoxelState::kInfrastructure) ++map_infra_in_truth;
    }
  }
  // Inspectable voxels left uninspected, by what the onboard map says they are: unknown or free
  // (never mapped as surface: exploration), obstacle (mislabelled), BN (known, not yet flown to or
  // missed), BI (the planner booked it, but no picture meets the rule on the true surface).
  std::array<std::size_t, map::kLabelCount> left_by_label{};
  {
    std::vector<std::uint8_t> voxel_inspectable(static_cast<std::size_t>(voxel_ids), 0);
    for (std::size_t f = 0; f < faces.size(); ++f)
      if (insp[f].inspectable) voxel_inspectable[static_cast<std::size_t>(face_voxel[f])] = 1;
    for (std::size_t f = 0; f < faces.size(); ++f) {
      const auto id = static_cast<std::size_t>(face_voxel[f]);
      if (voxel_inspectable[id] == 0 || voxel_done[id] != 0) continue;
      voxel_inspectable[id] = 0;  // count each voxel once
      const map::Label l = topo.semanticMap().label(map::VoxelIndex{faces[f].voxel.i, faces[f].voxel.j, faces[f].voxel.k});
      ++left_by_label[static_cast<std::size_t>(l)];
    }
  }
  const sitl::PolarSampling polar{planner_candidates.planView(), planner_candidates.margin_position_m};
  const sitl::LeftoverReasons why_left =
      sitl::classifyLeftovers(*grid, faces, insp, voxel_done, face_voxel, topo.semanticMap(), view, planner_candidates.clearance_m,
                              params.planner.half_voxel_viewpoints, params.planner.polar_viewpoints ? &polar : nullptr,
                              planner_candidates.reach_clearance_m);
  const std::string sha = fileSha256(log_path);
  const auto& mc = topo.semanticMap().counts();
  const double inspected_pct = counts.inspectable_voxels == 0 ? 0.0 : 100.0 * inspected_voxels / counts.inspectable_voxels;
  std::ostringstream r;
  r << "{\"scene\": " << jsonString(scene->name) << ", \"object_voxels\": " << counts.infrastructure_voxels
    << ", \"inspectable_voxels\": " << counts.inspectable_voxels << ", \"inspectable_with_margin_voxels\": " << inspectable_with_margin << ", \"inspected_voxels\": " << inspected_voxels
    << ", \"flight_time_s\": " << num(armed_us * 1e-6, 2) << ", \"flight_distance_m\": " << num(distance_m, 2)
    << ", \"compute_s_max_iteration\": " << num(compute_max_s, 6) << ", \"compute_s_total\": " << num(compute_total_s, 3)
    << ", \"compute_s_max_replan\": " << num(replan_max_s, 6)
    << ", \"replans\": " << replan_count << ", \"oracle_distance_m\": " << num(oracle_distance_m, 2)
    << ", \"log_sha256\": \"" << sha << "\""
    << ", \"planner\": " << jsonString(planner) << ", \"seed\": " << seed << ", \"inspected_pct\": " << num(inspected_pct, 2)
    << ", \"time_min\": " << num(armed_us * 1e-6 / 60.0, 2)
    << ", \"distance_vs_oracle\": " << num(distance_m / oracle_distance_m, 3) << ", \"captures\": " << captures
    << ", \"mission_phase\": " << jsonString(firmware::toString(topo.mission().phase()))
    << ", \"mission_ok\": " << (mission_ok ? "true" : "false");
  if (const auto* pl = topo.planner(); pl != nullptr) {
    r << ", \"finish_reason\": " << jsonString(pl->finishReason()) << ", \"uninspectable\": [";
    const auto u = pl->uninspectable();
    for (std::size_t i = 0; i < u.size() && i < 2000; ++i) r << (i ? ", " : "") << "[" << u[i].i << ", " << u[i].j << ", " << u[i].k << "]";
    const mission::PlannerCounters& pc = pl->counters();
    r << "], \"uninspectable_count\": " << u.size() << ", \"uninspectable_by_reason\": {\"no_face\": " << pc.uninspectable_no_face
      << ", \"unmapped_face\": " << pc.uninspectable_unmapped_face << ", \"given_up\": " << pc.uninspectable_given_up
      << ", \"no_viewpoint\": " << pc.uninspectable_no_viewpoint << "}" << ", \"legs\": " << pl->counters().legs
      << ", \"frontier_legs\": " << pl->counters().frontier_legs << ", \"look_turns\": " << pl->counters().look_turns << ", \"lazy_updates\": " << pl->counters().lazy_updates << ", \"lazy_leg_failures\": " << pl->counters().lazy_leg_failures << ", \"warm_starts\": " << pl->counters().warm_starts << ", \"polar_joined_iteration\": " << pl->counters().polar_joined_iteration << ", \"crowded_builds\": " << pl->counters().crowded_builds << ", \"build_failures\": " << pl->counters().build_failures << ", \"warm_struck_left_out\": " << pl->counters().warm_struck_left_out << ", \"leg_snapshots\": " << pl->counters().leg_snapshots << ", \"leg_checks\": " << pl->counters().leg_checks << ", \"leg_check_lookups\": " << pl->counters().leg_check_lookups
      << ", \"leg_plan_failures\": " << pl->counters().leg_plan_failures << ", \"blacklisted\": " << pl->counters().blacklisted
      << ", \"reopened_voxels\": " << pl->counters().reopened_voxels
      << ", \"infrastructure_truncated\": " << pl->counters().infrastructure_truncated
      << ", \"booked_voxels\": " << pl->book().counters().voxels_inspected
      << ", \"planned_voxels\": " << pl->counters().planned_voxels << ", \"planned_voxels_hit\": " << pl->counters().planned_voxels_hit
      << ", \"planned_missed\": {\"distance\": " << pl->counters().missed_distance << ", \"cone\": " << pl->counters().missed_cone
      << ", \"fov\": " << pl->counters().missed_fov << ", \"occluded\": " << pl->counters().missed_occluded
      << ", \"other\": " << pl->counters().missed_other << ", \"other_already_inspected\": " << pl->counters().missed_already
      << ", \"other_vanished\": " << pl->counters().missed_vanished << ", \"other_face_covered\": " << pl->counters().missed_covered << "}"
      << ", \"escapes\": " << pl->counters().escapes << ", \"retreats\": " << pl->counters().retreats
      << ", \"blocked_retreats\": " << pl->counters().blocked_retreats

      << ", \"observe_legs\": " << pl->counters().observe_legs
      << ", \"budget_strikes\": " << pl->counters().budget_strikes << ", \"pockets_blacklisted\": " << pl->counters().pockets_blacklisted << ", \"stops_deferred\": " << pl->counters().stops_deferred << ", \"stops_covered_later\": " << pl->counters().stops_covered_later << ", \"solves_time_capped\": " << pl->counters().solves_time_capped << ", \"reversed_legs\": " << pl->counters().reversed_legs << ", \"voxels_given_up\": " << pl->counters().voxels_given_up << ", \"skipped\": " << pl->counters().viewpoints_skipped
      << ", \"last_leg_failure\": " << jsonString(motion::toString(pl->counters().last_leg_failure)) << ", \"leg_failures_by_reason\": {";
    bool first_reason = true;
    for (std::size_t s = 0; s < mission::kPlanStatusCount; ++s) {
      if (pl->counters().leg_failures_by_status[s] == 0) continue;
      r << (first_reason ? "" : ", ") << jsonString(motion::toString(static_cast<motion::PlanStatus>(s))) << ": " << pl->counters().leg_failures_by_status[s];
      first_reason = false;
    }
    r << "}"
      << ", \"last_lazy\": " << jsonString(motion::toString(pl->counters().last_lazy)) << ", \"iterations\": [";
    const auto its = pl->iterations();
    for (std::size_t i = 0; i < its.size(); ++i) {
      const auto& it = its[i];
      r << (i ? ", " : "") << "{\"t_s\": " << num(it.t_start_s, 1) << ", \"bn\": " << it.bn_voxels << ", \"clusters\": " << it.clusters
        << ", \"vertices\": " << it.vertices << ", \"uninspectable\": " << it.uninspectable_voxels << ", \"pending\": " << it.pending_voxels
        << ", \"deferred\": " << it.deferred_voxels << ", \"tour_m\": " << num(it.tour_cost_m, 1) << ", \"stops\": " << it.tour_viewpoints
        << ", \"lazy_rounds\": " << it.lazy_rounds << ", \"compute_s\": " << num(it.compute_s, 4) << ", \"stage_s\": [" << num(it.stage_s[0], 4) << ", " << num(it.stage_s[1], 4)
        << ", " << num(it.stage_s[2], 4) << ", " << num(it.stage_s[3], 4) << ", " << num(it.stage_s[4], 4) << ", " << num(it.stage_s[5], 4)
        << ", " << num(it.stage_s[6], 4) << ", " << num(it.stage_s[7], 4) << ", " << num(it.stage_s[8], 4) << "]"
        << ", \"frontier\": " << (it.frontier ? "true" : "false") << "}";
    }
    r << "]";
  }
  if (!baseline_note.empty()) r << ", \"baseline\": " << jsonString(baseline_note);
  r << ", \"detector\": " << (topo_detector ? "true" : "false");
  if (!topo.detectorOffReason().empty()) r << ", \"detector_off_reason\": " << jsonString(topo.detectorOffReason());
  r << ", \"detector_pictures\": " << ds.pictures
    << ", \"detections\": " << ds.boxes << ", \"detections_true\": " << ds.true_boxes << ", \"detections_false\": " << ds.false_boxes
    << ", \"false_positives_per_image\": " << num(ds.pictures ? static_cast<double>(ds.false_boxes) / ds.pictures : 0.0, 3)
    << ", \"pictures_with_cracks\": " << ds.pictures_with_cracks << ", \"pictures_with_cracks_detected\": " << ds.pictures_with_cracks_detected
    << ", \"cracks_seen\": " << ds.cracks_seen.size() << ", \"cracks_detected\": " << ds.cracks_detected.size()
    << ", \"crack_recall\": " << num(ds.cracks_seen.empty() ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(ds.cracks_detected.size()) / ds.cracks_seen.size(), 3)
    << ", \"pictures_pending\": " << pictures.pending();
  r << ", \"waypoints\": " << params.mission.waypoints.size()
    << ", \"waypoints_reached\": " << topo.mission().counters().waypoints_reached
    << ", \"leg_timeouts\": " << topo.mission().counters().leg_timeouts << ", \"legs_blocked\": " << topo.mission().counters().legs_blocked
    << ", \"touchdowns\": " << topo.mission().counters().touchdowns
    << ", \"plan_wait_s\": " << num(topo.mission().counters().plan_waits * frame_us * 1e-6, 1)
    << ", \"exposed_faces\": " << counts.exposed_faces << ", \"inspectable_faces\": " << counts.inspectable_faces
    << ", \"map_infrastructure_voxels\": " << (mc.infra_uninspected + mc.infra_inspected)
    << ", \"min_clearance_m\": " << num(min_clearance_m, 3) << ", \"min_clearance_t_s\": " << num(min_clearance_t_s, 1)
    << ", \"closer_than_radius_s\": " << num(closer_than_radius_s, 1)
    << ", \"uninspected_by_map_label\": {\"unknown\": " << left_by_label[static_cast<std::size_t>(map::Label::kUnknown)]
    << ", \"free\": " << left_by_label[static_cast<std::size_t>(map::Label::kFree)]
    << ", \"obstacle\": " << left_by_label[static_cast<std::size_t>(map::Label::kObstacle)]
    << ", \"bn\": " << left_by_label[static_cast<std::size_t>(map::Label::kInfraUninspected)]
    << ", \"bi\": " << left_by_label[static_cast<std::size_t>(map::Label::kInfraInspected)] << "}"
    << ", \"uninspected_bn_why\": {\"face_not_free\": " << why_left.face_not_free << ", \"witness_occupied\": " << why_left.witness_occupied
    << ", \"witness_unknown\": " << why_left.witness_unknown << ", \"sight_blocked\": " << why_left.sight_blocked
    << ", \"grid_only_off\": " << why_left.grid_only_off << ", \"unreachable\": " << why_left.unreachable << ", \"map_refused\": " << why_left.map_refused << ", \"map_ok\": " << why_left.map_ok << "}"
    << ", \"memory_budget_mib\": " << params.exec.memory_budget_mib
    << ", \"memory_peak_mib\": " << num(static_cast<double>(exec::globalArenaStats().peak_bytes) / (1 << 20), 1)
    << ", \"memory_refused\": " << exec::globalArenaStats().failures
    << ", \"map_share_mib\": " << params.exec.map_share_mib
    << ", \"map_memory_peak_mib\": " << num(static_cast<double>(topo.semanticMap().memory().peakBytes()) / (1 << 20), 1)
    << ", \"sensor_position_error_max_m\": " << num(pose_error.position_max_m, 4)
    << ", \"sensor_pose_samples\": " << pose_error.attitude_deg.size()
    << ", \"sensor_attitude_error_mean_deg\": " << num(pose_error.attitudeMeanDeg(), 4)
    << ", \"sensor_attitude_error_p99_deg\": " << num(pose_error.attitudeQuantileDeg(0.99), 4)
    << ", \"sensor_attitude_error_max_deg\": " << num(pose_error.attitudeQuantileDeg(1.0), 4)
    << ", \"map_infrastructure_in_truth\": " << map_infra_in_truth << ", \"map_infrastructure_listed\": " << map_infra_total
    << ", \"map_bn_voxels\": " << mc.infra_uninspected << ", \"map_bi_voxels\": " << mc.infra_inspected
    << ", \"map_obstacle_voxels\": " << mc.obstacle << ", \"map_free_voxels\": " << mc.free
    << ", \"label_lookups\": " << labels.lookedUp() << ", \"label_misses\": " << labels.misses()
    << ", \"lidar_packets\": " << lidar.stats().packets << ", \"lidar_revolution_stride\": " << lidar_config.revolution_stride << ", \"lidar_clock_start_s\": " << num(params.sitl.lidar_clock_start_s, 3) << ", \"frames_compute_s\": " << num(frames_compute_s, 3)
    << ", \"ground_z_m\": " << num(scene->ground_z_m, 3) << ", \"sim_time_s\": " << num(t * 1e-6, 2)
    << ", \"wall_time_s\": " << num(wall_s, 2) << ", \"realtime_factor\": " << num(t * 1e-6 / std::max(wall_s, 1e-9), 1)
    << "}";
  {
    std::ofstream rj(dir + "result.json");
    rj << r.str() << "\n";
  }
  if (json) std::printf("%s\n", r.str().c_str());
  else std::printf("gatsbi-sitl: %s: %s mission %s, inspected %zu of %zu inspectable voxels (%.1f %%), %.0f m in %.1f min; "
                   "%.1f s simulated in %.1f s wall; run folder %s\n",
                   scene->name.c_str(), planner.c_str(), std::string(firmware::toString(topo.mission().phase())).c_str(),
                   inspected_voxels, counts.inspectable_voxels, inspected_pct, distance_m, armed_us * 1e-6 / 60.0, t * 1e-6,
                   wall_s, out_dir.c_str());
  if (flushed != exec::IoStatus::kOk) return 1;
  return mission_ok ? 0 : 1;
}
