// gatsbi-bench map: synthetic VLP-16 revolutions (16 lasers at -15..+15° every 2°, 1800 azimuth
// steps, 28 800 points, 100 m range) ray-cast in a bridge scene (deck, piers, ground) from a few
// sensor poses, integrated by gatsbi::map::SemanticMap and, on the same scans in the same run, by
// plain octomap::OcTree::insertPointCloud, each in a pass of its own (ours first). Rays that hit
// nothing return a point at 130 m, which both maps carve free up to the 100 m max range. One JSON
// line per resolution, 1.0 m then 0.5 m; the last line (0.5 m) is the summary. The map's share
// (256 MiB) is reserved and touched at construction (MapConfig::tree_reserve_mib).
// Options: --resolution R (one resolution only), --ours-only (skip OctoMap, for profiling),
// --interleaved (alternate ours and OctoMap revolution by revolution, as the figures were taken
// before), --no-reserve (the pool takes chunks as the tree grows), --scalar-walk (no AVX-512 ray
// walk). Wall time and thread CPU time are both printed because the machine may be shared.
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <sys/resource.h>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <octomap/OcTree.h>

#include "core/map/semantic_map.hpp"
#include "drivers/linux/monotonic_clock.hpp"
#include "test/unit/map/map_test_util.hpp"  // the box scenes and their ray caster, shared with the map tests
#include "tools/bench/bench.hpp"

namespace gatsbi::bench {
namespace {

// CPU time of this thread: the machine may be shared, so the figures carry it beside wall time.
double threadCpuS() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Minor page faults of this process so far (first touches of fresh heap pages).
long minorFaults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

constexpr double kPi = 3.14159265358979323846;
constexpr int kLasers = 16;
constexpr int kAzimuthSteps = 1800;
constexpr double kMaxRangeM = 100.0;
constexpr double kNoReturnM = 130.0;

using map::test::SceneBox;

// A 90 m three-span bridge: deck 10 m wide at 10-11.5 m, four piers, ground at z = 0, and two
// obstacle boxes (a building and a tree stand-in) near it.
std::vector<SceneBox> bridgeScene() {
  std::vector<SceneBox> s;
  s.push_back({{-45, -5, 10}, {45, 5, 11.5}, true});
  for (double x : {-30.0, -10.0, 10.0, 30.0}) s.push_back({{x - 1.0, -4, 0}, {x + 1.0, 4, 10}, true});
  s.push_back({{-20, 25, 0}, {-5, 40, 12}, false});
  s.push_back({{15, -30, 0}, {19, -26, 8}, false});
  return s;
}

struct Revolution {
  Eigen::Vector3d origin;
  std::vector<Eigen::Vector3f> points;
  std::vector<map::PointClass> classes;
  octomap::Pointcloud cloud;
};

std::vector<Revolution> makeRevolutions() {
  const auto scene = bridgeScene();
  // Poses along a pass beside and under the bridge, two revolutions each (the second with the
  // azimuths shifted by a fraction of a step, as a spinning sensor gives).
  const std::vector<Eigen::Vector3d> poses = {{-35, -14, 6}, {-15, -12, 7}, {0, -10, 5}, {20, -12, 7}, {5, 0, 5}, {-20, 14, 8}};
  std::vector<Revolution> revs;
  for (std::size_t p = 0; p < poses.size(); ++p) {
    for (int r = 0; r < 2; ++r) {
      Revolution rev;
      rev.origin = poses[p];
      rev.points.reserve(kLasers * kAzimuthSteps);
      for (int s = 0; s < kAzimuthSteps; ++s) {
        const double az = (s + 0.37 * r) * 2.0 * kPi / kAzimuthSteps;
        for (int l = 0; l < kLasers; ++l) {
          const double el = (-15.0 + 2.0 * l) * kPi / 180.0;
          const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
          bool infra = false;
          double t = map::test::castRay(scene, true, rev.origin, d, infra);
          if (!std::isfinite(t)) t = kNoReturnM;
          const Eigen::Vector3d pt = rev.origin + t * d;
          rev.points.emplace_back(pt.cast<float>());
          const bool ground = pt.z() < 0.05;
          rev.classes.push_back(infra ? map::PointClass::kInfrastructure : (ground || t < kNoReturnM ? map::PointClass::kObstacle : map::PointClass::kUnknown));
          rev.cloud.push_back(static_cast<float>(pt.x()), static_cast<float>(pt.y()), static_cast<float>(pt.z()));
        }
      }
      revs.push_back(std::move(rev));
    }
  }
  return revs;
}

struct Result {
  double resolution_m = 0;
  double ours_s = 0, octomap_s = 0;
  double ours_cpu_s = 0, octomap_cpu_s = 0;
  double worst_revolution_ms = 0, worst_revolution_cpu_ms = 0;
  std::size_t points = 0, revolutions = 0;
  double peak_map_mib = 0, octomap_mib = 0, map_taken_mib = 0;
  std::uint64_t reductions = 0;
  long ours_faults = 0;
  bool interleaved = false;
  std::uint64_t compared = 0, mismatched = 0;
  std::uint64_t free_updates = 0, occupied_updates = 0;
};

Result runResolution(double res, const std::vector<Revolution>& revs, linux_io::MonotonicClock& clock, bool with_octomap, bool interleaved, bool reserve, bool vector_walk) {
  Result out;
  out.resolution_m = res;
  map::MapConfig cfg;
  cfg.resolution_m = res;
  cfg.max_range_m = kMaxRangeM;
  // A share with room for the 0.5 m map (its tree peaks near 140 MiB here, below the reduction
  // marks), all of it reserved and touched at construction as a real-time deployment would.
  cfg.memory_mib = 256;
  cfg.tree_reserve_mib = reserve ? cfg.memory_mib : 0.0;
  cfg.vector_walk = vector_walk;
  map::SemanticMap ours(cfg);
  octomap::OcTree plain(res);
  plain.setProbHit(cfg.prob_hit);
  plain.setProbMiss(cfg.prob_miss);
  plain.setClampingThresMin(cfg.clamp_min);
  plain.setClampingThresMax(cfg.clamp_max);
  // Ours and OctoMap each integrate all revolutions in a pass of their own (ours first), so that
  // neither is timed with the other's tree in the caches and TLB; --interleaved alternates them
  // revolution by revolution instead (how the figures were taken before).
  const auto runOurs = [&](const Revolution& rev) {
    const long f0 = minorFaults();
    const double c0 = threadCpuS();
    const exec::TimeUs t0 = clock.nowUs();
    const map::ScanStats st = ours.integrateScan({rev.origin, rev.points, rev.classes});
    const exec::TimeUs t1 = clock.nowUs();
    const double c1 = threadCpuS();
    out.ours_faults += minorFaults() - f0;
    out.free_updates += st.free_updates;
    out.occupied_updates += st.occupied_updates;
    out.ours_cpu_s += c1 - c0;
    out.ours_s += (t1 - t0) * 1e-6;
    out.worst_revolution_ms = std::max(out.worst_revolution_ms, (t1 - t0) * 1e-3);
    out.worst_revolution_cpu_ms = std::max(out.worst_revolution_cpu_ms, (c1 - c0) * 1e3);
    out.points += rev.points.size();
    ++out.revolutions;
  };
  const auto runPlain = [&](const Revolution& rev) {
    const double c1 = threadCpuS();
    const exec::TimeUs t1 = clock.nowUs();
    plain.insertPointCloud(rev.cloud, octomap::point3d(static_cast<float>(rev.origin.x()), static_cast<float>(rev.origin.y()), static_cast<float>(rev.origin.z())),
                           kMaxRangeM);
    const exec::TimeUs t2 = clock.nowUs();
    const double c2 = threadCpuS();
    out.octomap_cpu_s += c2 - c1;
    out.octomap_s += (t2 - t1) * 1e-6;
  };
  if (interleaved) {
    for (const Revolution& rev : revs) {
      runOurs(rev);
      if (with_octomap) runPlain(rev);
    }
  } else {
    for (const Revolution& rev : revs) runOurs(rev);
    if (with_octomap) {
      for (const Revolution& rev : revs) runPlain(rev);
    }
  }
  // Peak in use (scratch + chunks holding the tree); the share taken from the heap, reserve
  // included, beside it.
  const map::MemoryStats mem = ours.memory();
  out.peak_map_mib = static_cast<double>(mem.scratch_bytes + mem.peak_used_tree_bytes) / (1024.0 * 1024.0);
  out.map_taken_mib = static_cast<double>(mem.peakBytes()) / (1024.0 * 1024.0);
  out.reductions = ours.counters().reductions;
  out.interleaved = interleaved;
  out.octomap_mib = static_cast<double>(plain.memoryUsage()) / (1024.0 * 1024.0);
  // Occupancy classification of every voxel OctoMap knows (pruned leaves checked voxel by voxel
  // up to 8³, at their centre beyond), and the known volumes must agree too.
  for (auto it = plain.begin_leafs(), end = plain.end_leafs(); it != end; ++it) {
    const bool occ = plain.isNodeOccupied(*it);
    const unsigned size = 1u << (16 - it.getDepth());
    const octomap::OcTreeKey k0 = it.getIndexKey();
    const unsigned step = size > 8 ? size / 2 : 1;
    for (unsigned dz = 0; dz < size; dz += step) {
      for (unsigned dy = 0; dy < size; dy += step) {
        for (unsigned dx = 0; dx < size; dx += step) {
          const map::VoxelIndex v = map::indexOf(octomap::OcTreeKey(static_cast<octomap::key_type>(k0[0] + dx), static_cast<octomap::key_type>(k0[1] + dy),
                                                                    static_cast<octomap::key_type>(k0[2] + dz)));
          const map::Label l = ours.label(v);
          const bool ours_occ = l == map::Label::kObstacle || l == map::Label::kInfraUninspected || l == map::Label::kInfraInspected;
          ++out.compared;
          if (l == map::Label::kUnknown || ours_occ != occ) ++out.mismatched;
        }
      }
    }
  }
  return out;
}

std::string toJson(const Result& r, bool summary) {
  const double pps = r.points / r.ours_s, opps = r.points / r.octomap_s;
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "{%s\"resolution_m\": %.2f, \"points_per_s\": %.0f, \"octomap_points_per_s\": %.0f, \"speedup\": %.2f, "
                "\"revolution_ms\": %.2f, \"octomap_revolution_ms\": %.2f, \"revolution_cpu_ms\": %.2f, \"octomap_revolution_cpu_ms\": %.2f, \"speedup_cpu\": %.2f, \"worst_revolution_ms\": %.2f, \"worst_revolution_cpu_ms\": %.2f, \"peak_map_mib\": %.2f, \"map_taken_mib\": %.2f, \"reductions\": %" PRIu64 ", \"page_faults_per_rev\": %.0f, \"interleaved\": %s, "
                "\"octomap_mib\": %.2f, \"free_updates_per_rev\": %.0f, \"occupied_updates_per_rev\": %.0f, \"revolutions\": %zu, \"points\": %zu, \"voxels_compared\": %" PRIu64 ", \"voxels_mismatched\": %" PRIu64 "}",
                summary ? "\"suite\": \"map\", " : "", r.resolution_m, pps, opps, pps / opps, 1e3 * r.ours_s / r.revolutions,
                1e3 * r.octomap_s / r.revolutions, 1e3 * r.ours_cpu_s / r.revolutions, 1e3 * r.octomap_cpu_s / r.revolutions,
                r.octomap_cpu_s / r.ours_cpu_s, r.worst_revolution_ms, r.worst_revolution_cpu_ms, r.peak_map_mib, r.map_taken_mib, r.reductions, static_cast<double>(r.ours_faults) / r.revolutions, r.interleaved ? "true" : "false", r.octomap_mib, static_cast<double>(r.free_updates) / r.revolutions,
                static_cast<double>(r.occupied_updates) / r.revolutions, r.revolutions, r.points, r.compared,
                r.mismatched);
  return buf;
}

}  // namespace

int runMap(const Args& args) {
  JsonLines out(args.option("--json"));
  if (!out.ok()) {
    std::fprintf(stderr, "gatsbi-bench map: cannot write --json file\n");
    return 2;
  }
  const std::vector<Revolution> revs = makeRevolutions();
  linux_io::MonotonicClock clock;
  std::vector<double> resolutions = {1.0, 0.5};
  const std::string only = args.option("--resolution");
  if (!only.empty()) resolutions = {std::atof(only.c_str())};
  for (std::size_t i = 0; i < resolutions.size(); ++i) {
    const Result r = runResolution(resolutions[i], revs, clock, !args.flag("--ours-only"), args.flag("--interleaved"), !args.flag("--no-reserve"), !args.flag("--scalar-walk"));
    std::printf("map %.2f m: ours %.2f ms/rev (cpu %.2f; %.0f pts/s, worst %.2f ms), octomap %.2f ms/rev (cpu %.2f; %.0f pts/s), speedup %.2f, peak map %.2f MiB (octomap %.2f MiB), "
                "%" PRIu64 "/%" PRIu64 " voxels differ\n",
                r.resolution_m, 1e3 * r.ours_s / r.revolutions, 1e3 * r.ours_cpu_s / r.revolutions, r.points / r.ours_s, r.worst_revolution_ms,
                1e3 * r.octomap_s / r.revolutions, 1e3 * r.octomap_cpu_s / r.revolutions, r.points / r.octomap_s, r.octomap_s / r.ours_s, r.peak_map_mib, r.octomap_mib, r.mismatched, r.compared);
    out.line(toJson(r, i + 1 == resolutions.size()));
  }
  return 0;
}

}  // namespace gatsbi::bench
