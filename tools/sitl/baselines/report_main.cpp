// gatsbi-sitl-baselines: plans the oracle and the SIP-style route of built-in scenes (or a mesh
// file) and prints one JSON line per scene and planner.
//
//   gatsbi-sitl-baselines [--scene NAME|FILE|all] [--planner oracle|sip|both] [--seed N]
//                         [--resolution R] [--gtsp-work N] [--leg-work N] [--lazy-rounds N]
//                         [--oracle-solve covering|setcover] [--takeoff X,Y,Z]
//                         [--sip-viewpoints normal|admissible]
//
// Defaults are those of config/sitl.toml (1 m voxels, 2–5 m band, 20° cone, 30° half FOV,
// vehicle radius 0.6 m + margin 0.5 m, take-off 3 m above home) and --scene all.
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tools/sitl/baselines/baselines.hpp"

namespace {

using namespace gatsbi;

int usage() {
  std::fputs(
      "usage: gatsbi-sitl-baselines [--scene NAME|FILE|all] [--planner oracle|sip|both] [--seed N]\n"
      "                             [--resolution R] [--gtsp-work N] [--leg-work N] [--lazy-rounds N]\n"
      "                             [--oracle-solve covering|setcover] [--takeoff X,Y,Z]\n"
      "                             [--sip-viewpoints normal|admissible]\n",
      stderr);
  return 2;
}

// One JSON object, keys in insertion order.
class JsonLine {
 public:
  JsonLine& add(const char* key, const std::string& v) { return raw(key, "\"" + v + "\""); }
  JsonLine& add(const char* key, const char* v) { return add(key, std::string(v)); }
  JsonLine& add(const char* key, std::size_t v) { return raw(key, std::to_string(v)); }
  JsonLine& add(const char* key, std::uint64_t v, int) { return raw(key, std::to_string(v)); }
  JsonLine& add(const char* key, double v, int decimals) {
    if (!std::isfinite(v)) return raw(key, "null");
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return raw(key, buf);
  }
  std::string str() const { return "{" + body_ + "}"; }

 private:
  JsonLine& raw(const char* key, const std::string& v) {
    if (!body_.empty()) body_ += ", ";
    body_ += "\"" + std::string(key) + "\": " + v;
    return *this;
  }
  std::string body_;
};

void printLine(const std::string& scene, const char* planner, const sitl::baselines::BaselinePlan& p, double plan_s,
               double plan_cpu_s, std::size_t object_voxels, std::size_t inspectable_voxels) {
  const auto& r = p.report;
  JsonLine j;
  j.add("scene", scene).add("planner", planner).add("status", sitl::baselines::toString(p.status));
  j.add("stops", r.stops).add("length_m", r.length_m, 2).add("expected_inspected_voxels", r.expected_inspected_voxels);
  j.add("inspectable_voxels", inspectable_voxels).add("plan_s", plan_s, 3).add("plan_cpu_s", plan_cpu_s, 3).add("object_voxels", object_voxels);
  j.add("expected_inspectable_voxels", r.expected_inspectable_voxels).add("expected_faces", r.expected_faces);
  j.add("unreachable_voxels", r.unreachable_voxels).add("viewpoints", r.viewpoints);
  j.add("skipped_viewpoints", r.skipped_viewpoints).add("skipped_inside_or_below", r.skipped_inside_or_below);
  j.add("skipped_no_clearance", r.skipped_no_clearance).add("sip_back_normal", r.sip_back_normal).add("sip_tilted", r.sip_tilted).add("skipped_stops", r.skipped_stops);
  j.add("collisions", r.collisions).add("unsafe_legs", r.unsafe_legs).add("gtsp_vertices", r.gtsp_vertices);
  j.add("set_cover_size", r.set_cover_size).add("set_cover_tour_m", r.set_cover_tour_m, 2);
  j.add("first_tour_m", r.first_tour_m, 2).add("final_tour_m", r.final_tour_m, 2);
  j.add("legs_planned", r.legs_planned).add("legs_direct", r.legs_direct).add("legs_failed", r.legs_failed);
  j.add("legs_fallback", r.legs_fallback).add("lazy_updates", r.lazy_updates).add("lazy_rounds", r.lazy_rounds);
  j.add("gtsp_work", r.gtsp_work_used, 0).add("motion_work", r.motion_work_used, 0);
  if (!p.ok()) j.add("detail", p.detail);
  std::printf("%s\n", j.str().c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_arg = "all", planner = "both";
  std::uint64_t seed = 1;
  double resolution_m = 1.0;
  sitl::baselines::BaselineOptions o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "gatsbi-sitl-baselines: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--scene") scene_arg = value();
    else if (a == "--planner") planner = value();
    else if (a == "--seed") seed = std::strtoull(value().c_str(), nullptr, 10);
    else if (a == "--resolution") resolution_m = std::strtod(value().c_str(), nullptr);
    else if (a == "--gtsp-work") o.gtsp_work_units = std::strtoull(value().c_str(), nullptr, 10);
    else if (a == "--leg-work") o.leg_work_units = std::strtoull(value().c_str(), nullptr, 10);
    else if (a == "--lazy-rounds") o.lazy_rounds = std::atoi(value().c_str());
    else if (a == "--sip-viewpoints") {
      const std::string v = value();
      if (v == "normal") o.sip_viewpoints = sitl::baselines::SipViewpoints::kNormal;
      else if (v == "admissible") o.sip_viewpoints = sitl::baselines::SipViewpoints::kAdmissible;
      else return usage();
    }
    else if (a == "--takeoff") {
      double x = 0, y = 0, z = 0;
      if (std::sscanf(value().c_str(), "%lf,%lf,%lf", &x, &y, &z) != 3) return usage();
      o.takeoff_enu_m = sitl::Vec3(x, y, z);
    }
    else if (a == "--oracle-solve") {
      const std::string v = value();
      if (v == "covering") o.oracle_solve = sitl::baselines::OracleSolve::kCovering;
      else if (v == "setcover") o.oracle_solve = sitl::baselines::OracleSolve::kSetCoverTsp;
      else return usage();
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else return usage();
  }
  if (planner != "oracle" && planner != "sip" && planner != "both") return usage();
  o.seed = seed;

  std::vector<std::string> scenes;
  if (scene_arg == "all")
    for (const auto& s : sitl::builtInScenes()) scenes.emplace_back(s.name);
  else scenes.push_back(scene_arg);

  int rc = 0;
  for (const std::string& name : scenes) {
    auto scene = sitl::buildScene(name, {.seed = seed});
    if (!scene) {
      std::fprintf(stderr, "gatsbi-sitl-baselines: scene '%s': %s\n", name.c_str(), scene.error().c_str());
      return 2;
    }
    auto grid = sitl::VoxelGrid::build(scene->world, {.resolution_m = resolution_m});
    if (!grid) {
      std::fprintf(stderr, "gatsbi-sitl-baselines: scene '%s': %s\n", name.c_str(), grid.error().c_str());
      return 2;
    }
    const auto faces = grid->exposedFaces();
    const auto insp = sitl::computeInspectable(*grid, faces, {.view = o.view, .clearance_m = o.clearanceM()});
    const auto counts = sitl::countInspectable(*grid, faces, insp);
    for (const char* which : {"oracle", "sip"}) {
      if (planner != "both" && planner != which) continue;
      const auto t0 = std::chrono::steady_clock::now();
      const std::clock_t c0 = std::clock();
      const auto plan = std::string(which) == "oracle" ? sitl::baselines::planOracleRoute(*scene, *grid, o)
                                                       : sitl::baselines::planSipRoute(*scene, *grid, o);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
      printLine(scene->name, which, plan, s, cpu, counts.infrastructure_voxels, counts.inspectable_voxels);
      if (!plan.ok()) rc = 1;
    }
  }
  return rc;
}
