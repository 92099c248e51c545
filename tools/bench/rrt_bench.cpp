// gatsbi-bench rrt: our RRT* + shortening against OMPL 1.5 og::RRTstar + og::PathSimplifier on the
// same problems, the same R^3 bounds, the same collision checker and the same budget.
//
//   gatsbi-bench rrt [--budget-ms B] [--problems N] [--seed S] [--range-m R] [--min-blocked-m L]
//                    [--scenes LIST] [--reference] [--ompl-informed] --json FILE
//
// Scenes (--scenes, a comma-separated list of names or of the families "synthetic" and "sitl";
// default: all ten). Every map is 0.5 m voxels.
// - synthetic: a forest, a bridge with piers, a corridor, each with unknown blobs (obstacles for
//   both planners).
// - sitl: the seven procedural SITL scenes (tools/sitl/world: arch_bridge, covered_bridge,
//   box_girder_bridge, truss_bridge, steel_bridge_hills, silo, chemical_plant; scene seed = --seed,
//   so seed 1 is the demo's world). The map is the scene's exact ground-truth voxelisation at
//   0.5 m (sitl::VoxelGrid, 9 m around the structure): a voxel in any non-free state
//   (infrastructure, obstacle, enclosed) is occupied, every other one free; above the voxelised
//   region (which ends just above the world's highest triangle) the air is free; beyond it
//   sideways the map ends (unknown). No unknown space is added: this is the map the mission's
//   legs are planned on once the structure has been seen, and unknown space is an obstacle
//   exactly like occupied space, so unknown blobs only add obstacles of one more shape, which
//   the synthetic scenes already have. Planning bounds: the structure's box grown by 8 m
//   sideways and 6 m upwards, from 0.8 m above the ground plane.
//
// Problems: N seeded start/goal pairs per scene (default 8) whose straight line is blocked (a free
// straight line is solved exactly by both sides and says nothing).
// - synthetic: forest pairs anywhere below 5 m at least 20 m apart, bridge pairs anywhere around
//   the bridge at least 12 m apart (under, beside, above the deck), corridor pairs from the first
//   lane to the last.
// - sitl: the legs an inspection flight plans, from one viewpoint to another. Both ends are drawn
//   uniformly in the planning bounds and kept when they lie in the inspection band: a position the
//   vehicle may occupy (the checker's point test: collision radius clear of everything, inside
//   the bounds, so above the ground) whose distance to the nearest infrastructure voxel is
//   1.5–6 m (the CONTRACT's viewing band of 2–5 m from a face, with some slack either side); the
//   distance is to infrastructure, not to any occupied voxel, since viewpoints look at the
//   structure (a spot 3 m from a tree and 20 m from the bridge is no viewpoint). The ends are at
//   least 10 m apart (from one side of a 5–6 m wide deck or tank to the other at the nearest
//   viewing distance); there is no upper limit: a tour also has legs from one end of the
//   structure to the other. So the pairs are legs around the structure, under decks, between
//   piers and columns, over roofs, with the frequency the band's volume gives them.
// A pair is kept only when at least --min-blocked-m (default 2 m) of its straight line is blocked
// (positions the vehicle could not occupy): a line that merely grazes an obstacle is solved
// near-optimally by any planner plus shortcutting and measures nothing. --min-blocked-m 0 keeps
// every blocked pair. The synthetic pairs come from one generator in scene order (as before the
// SITL scenes were added); each SITL scene has its own, seeded by the seed and its name, so a
// --scenes subset has the same problems as the full set. Without --budget-ms the sweep is 50,
// 100, 250 ms.
//
// Fairness: both sides use CollisionChecker (OMPL through a StateValidityChecker and a
// MotionValidator wrapping it), the same steering range (--range-m, default 4 m) and goal bias
// (0.05). Each side gets the whole budget for planning plus simplification: 85 % for the search,
// the rest for shortening (ours: PathShortener; OMPL: PathSimplifier::simplify with the remaining
// time, as MoveIt's simplifySolution does). Ours, when its search has no path at 85 %, keeps
// searching for most of the rest (PlannerConfig::late_search_fraction), still inside the budget.
// Construction of the planner objects is not timed (ours preallocates its pool once; OMPL's
// RRTstar is made and setup() per problem). The cost is
// the length of the path each side would hand to the executor; every returned path is re-checked
// with FCL (capsule per edge) and a path that fails counts as unsolved.
//
// JSON: a line per problem and budget {"problem","budget_ms","ours_cost","ompl_cost","ours_solved",
// "ompl_solved",...,"scene","family"}, a summary per budget {"suite":"rrt","budget_ms",...,
// "by_family":{...},"by_scene":{...}} (median, compared pairs and solved counts per family and
// per scene), and the last line the
// overall summary {"suite":"rrt","median_cost_ratio","ours_success","ompl_success",...} with the
// collision-check rates measured in the same run: segment_checks_per_s / point_checks_per_s (fast
// checker on random forest segments up to the steering range), fcl_capsule_checks_per_s /
// fcl_sphere_checks_per_s (the FCL authority on the same queries), planner_checks_per_planning_s
// (segment checks our planner made divided by its whole planning time, search overhead included).
// Medians are over the problems both sides solved; success is the solved fraction.
//
// --reference: before the budgets, each problem is also solved by an independent, unsampled
// reference (ReferencePlanner: Lazy Theta* over the voxel centres, same checker, then shortened to
// convergence; a few ms a problem, untimed). Each problem line gets "reference_cost", each budget
// summary "median_best_known_over_ompl" (best known = the shortest of the reference and both
// sides in this run, over OMPL, median over the compared pairs: no planner's median ratio can be
// lower), "median_ours_gap_pct" and "median_ompl_gap_pct" (each side above the best known).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/Planner.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "core/exec/budget.hpp"
#include "core/gtsp/rng.hpp"
#include "core/motion/collision_checker.hpp"
#include "core/motion/fcl_checker.hpp"
#include "core/motion/occupancy.hpp"
#include "core/motion/planner.hpp"
#include "core/motion/shortcut.hpp"
#include "drivers/linux/monotonic_clock.hpp"
#include "tools/bench/bench.hpp"
#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace gatsbi::bench {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using motion::Aabb;
using motion::Occupancy;
using motion::Vec3;
using motion::VoxelGrid;

constexpr double kResolutionM = 0.5;
constexpr double kSearchFraction = 0.85;  // of the budget, both sides; the rest is for shortening
constexpr double kGoalBias = 0.05;
const motion::VehicleShape kVehicle{0.4, 0.3};

struct Scene {
  std::string name;
  VoxelGrid grid;
  Aabb bounds;
  // Start/goal sampling regions (the pair must also be free and not in straight-line sight).
  Aabb start_region;
  Aabb goal_region;
  double min_separation_m;
  std::string family = "synthetic";
  // SITL scenes: the ground truth the map was made from (the inspection band is measured to its
  // infrastructure voxels).
  std::shared_ptr<const sitl::VoxelGrid> truth;
};

constexpr const char* kSyntheticScenes[] = {"forest", "bridge", "corridor"};
// SITL scenes: voxelised this far around the structure; the planning bounds reach kSitlSideM
// sideways and kSitlHeadroomM above it (the vehicle's sphere stays inside the voxelised region).
constexpr double kSitlVoxeliseMarginM = 9.0;
constexpr double kSitlSideM = 8.0;
constexpr double kSitlHeadroomM = 6.0;
constexpr double kSitlFloorM = 0.8;  // lowest centre above the ground plane, as in the synthetic scenes
// The inspection band: distance to the nearest infrastructure voxel of a leg's ends.
constexpr double kBandMinM = 1.5;
constexpr double kBandMaxM = 6.0;
constexpr double kSitlMinSeparationM = 10.0;

Vec3 uniformIn(gtsp::Rng& rng, const Aabb& b) {
  return {b.min_m.x + rng.unit() * (b.max_m.x - b.min_m.x), b.min_m.y + rng.unit() * (b.max_m.y - b.min_m.y),
          b.min_m.z + rng.unit() * (b.max_m.z - b.min_m.z)};
}

Scene forestScene(std::uint64_t seed) {
  Scene s{"forest", VoxelGrid::covering(kResolutionM, {{-3, -3, -2}, {43, 43, 16}}, Occupancy::kFree),
          {{0, 0, 0.8}, {40, 40, 12}}, {{0, 0, 1}, {40, 40, 5}}, {{0, 0, 1}, {40, 40, 5}}, 20.0};
  s.grid.fillBox({{-3, -3, -2}, {43, 43, -0.01}}, Occupancy::kOccupied);
  gtsp::Rng rng(seed);
  std::vector<Vec3> trunks;
  for (int attempt = 0; attempt < 4000 && trunks.size() < 140; ++attempt) {
    const Vec3 c{rng.unit() * 40, rng.unit() * 40, 0};
    bool ok = true;
    for (const Vec3& t : trunks) ok = ok && motion::distance(t, c) > 2.8;
    if (!ok) continue;
    trunks.push_back(c);
    const double height = 5 + 6 * rng.unit();
    s.grid.fillCylinderZ(c.x, c.y, 0.2 + 0.3 * rng.unit(), 0.0, height, Occupancy::kOccupied);
    s.grid.fillCylinderZ(c.x, c.y, 0.9 + 1.0 * rng.unit(), height - 2.5 - 1.5 * rng.unit(), height, Occupancy::kOccupied);
  }
  for (int i = 0; i < 25; ++i) {  // bushes
    const Vec3 c{rng.unit() * 40, rng.unit() * 40, 0.5};
    s.grid.fillBox({c - Vec3{0.6, 0.6, 0.5}, c + Vec3{0.6, 0.6, 0.7}}, Occupancy::kOccupied);
  }
  for (int i = 0; i < 4; ++i) {  // not yet mapped
    const Vec3 c{5 + rng.unit() * 30, 5 + rng.unit() * 30, 2 + 6 * rng.unit()};
    s.grid.fillBox({c - Vec3{1.2, 1.2, 1.2}, c + Vec3{1.2, 1.2, 1.2}}, Occupancy::kUnknown);
  }
  return s;
}

Scene bridgeScene(std::uint64_t seed) {
  Scene s{"bridge", VoxelGrid::covering(kResolutionM, {{-3, -18, -2}, {63, 18, 22}}, Occupancy::kFree),
          {{0, -15, 0.8}, {60, 15, 18}}, {{0, -15, 1}, {60, 15, 17}}, {{0, -15, 1}, {60, 15, 17}}, 12.0};
  s.grid.fillBox({{-3, -18, -2}, {63, 18, -0.01}}, Occupancy::kOccupied);
  s.grid.fillBox({{-3, -4, 10}, {63, 4, 11.5}}, Occupancy::kOccupied);    // deck
  s.grid.fillBox({{-3, -4.2, 11.5}, {63, -3.8, 12.6}}, Occupancy::kOccupied);  // railings
  s.grid.fillBox({{-3, 3.8, 11.5}, {63, 4.2, 12.6}}, Occupancy::kOccupied);
  for (double x = 5; x < 60; x += 10) {
    s.grid.fillBox({{x - 1, -3.5, 0}, {x + 1, -1.5, 10}}, Occupancy::kOccupied);  // two columns per pier
    s.grid.fillBox({{x - 1, 1.5, 0}, {x + 1, 3.5, 10}}, Occupancy::kOccupied);
    s.grid.fillBox({{x - 1, -3.5, 5}, {x + 1, 3.5, 6}}, Occupancy::kOccupied);    // cross beam
    s.grid.fillBox({{x - 0.3, -4, 8.5}, {x + 0.3, 4, 10}}, Occupancy::kOccupied);  // bearing
  }
  for (double x = 0; x < 60; x += 2.5) s.grid.fillBox({{x, -3.9, 9.3}, {x + 0.3, 3.9, 10}}, Occupancy::kOccupied);  // girders
  gtsp::Rng rng(seed);
  for (int i = 0; i < 4; ++i) {  // shadowed, unmapped pockets under the deck
    const Vec3 c{5 + rng.unit() * 50, -2 + 4 * rng.unit(), 7 + 2 * rng.unit()};
    s.grid.fillBox({c - Vec3{1.5, 1.5, 1}, c + Vec3{1.5, 1.5, 1}}, Occupancy::kUnknown);
  }
  return s;
}

Scene corridorScene(std::uint64_t seed) {
  // A storey 30 m x 18 m, 3.5 m high: three lanes separated by walls with doors at alternating
  // ends (sometimes a second one), crates, and rooms not seen yet. Start in the first lane, goal
  // in the last.
  Scene s{"corridor", VoxelGrid::covering(kResolutionM, {{-3, -3, -2}, {33, 21, 6}}, Occupancy::kOccupied),
          {{0.5, 0.5, 0.8}, {29.5, 17.5, 2.7}}, {{0.5, 0.5, 1}, {29.5, 5.5, 2.5}}, {{0.5, 12.5, 1}, {29.5, 17.5, 2.5}}, 8.0};
  s.grid.fillBox({{0.01, 0.01, 0.01}, {29.99, 17.99, 3.49}}, Occupancy::kFree);
  gtsp::Rng rng(seed);
  for (int w = 1; w <= 2; ++w) {
    const double y = 6.0 * w;
    s.grid.fillBox({{0, y - 0.25, 0}, {30, y + 0.25, 3.5}}, Occupancy::kOccupied);
    const double door = (w % 2 == 1) ? 25.0 + 2 * rng.unit() : 1.5 + 2 * rng.unit();
    s.grid.fillBox({{door, y - 0.3, 0.01}, {door + 2.6, y + 0.3, 2.6}}, Occupancy::kFree);
    if (rng.unit() < 0.5) {  // sometimes a second door in the middle
      const double mid = 10 + 10 * rng.unit();
      s.grid.fillBox({{mid, y - 0.3, 0.01}, {mid + 2.6, y + 0.3, 2.6}}, Occupancy::kFree);
    }
  }
  for (int i = 0; i < 18; ++i) {  // crates and shelves, kept out of the doorways
    const Vec3 c{1 + rng.unit() * 28, 1 + rng.unit() * 16, 0.75};
    if (std::abs(c.y - 6) < 2.6 || std::abs(c.y - 12) < 2.6) continue;
    s.grid.fillBox({c - Vec3{0.5, 0.5, 0.75}, c + Vec3{0.5, 0.5, 0.75}}, Occupancy::kOccupied);
  }
  for (int i = 0; i < 2; ++i) {  // rooms not seen yet
    const Vec3 c{6 + rng.unit() * 18, 3 + 6.0 * static_cast<double>(rng.below(3)), 1.75};
    s.grid.fillBox({c - Vec3{1.5, 1.0, 1.75}, c + Vec3{1.5, 1.0, 1.75}}, Occupancy::kUnknown);
  }
  return s;
}

// A SITL scene's ground-truth voxels as the map the bench plans on (see the header).
std::optional<Scene> sitlScene(const std::string& name, std::uint64_t seed, std::string& error) {
  sitl::SceneOptions so;
  so.seed = seed;
  sitl::Result<sitl::Scene> built = sitl::buildScene(name, so);
  if (!built) {
    error = built.error();
    return std::nullopt;
  }
  sitl::VoxeliseOptions vo;
  vo.resolution_m = kResolutionM;
  vo.margin_m = kSitlVoxeliseMarginM;
  sitl::Result<sitl::VoxelGrid> truth = sitl::VoxelGrid::build(built->world, vo);
  if (!truth) {
    error = truth.error();
    return std::nullopt;
  }
  const sitl::Aabb& infra = built->world.infrastructureAabb();
  const Aabb bounds{{infra.min_enu_m.x() - kSitlSideM, infra.min_enu_m.y() - kSitlSideM, built->ground_z_m + kSitlFloorM},
                    {infra.max_enu_m.x() + kSitlSideM, infra.max_enu_m.y() + kSitlSideM, infra.max_enu_m.z() + kSitlHeadroomM}};
  const sitl::VoxelKey lo = truth->regionMin(), hi = truth->regionMax();
  // Upwards the grid goes on past the voxelised region (which ends one voxel above the world's
  // highest triangle: nothing is up there) to cover the bounds plus the vehicle's radius.
  const std::int32_t top_k = std::max(hi.k, motion::voxelIndex(bounds.max_m.z + 2.0, kResolutionM));
  VoxelGrid grid(kResolutionM, {lo.i, lo.j, lo.k}, hi.i - lo.i + 1, hi.j - lo.j + 1, top_k - lo.k + 1, Occupancy::kFree);
  for (std::int32_t k = lo.k; k <= hi.k; ++k)
    for (std::int32_t j = lo.j; j <= hi.j; ++j)
      for (std::int32_t i = lo.i; i <= hi.i; ++i)
        if (truth->state({i, j, k}) != sitl::VoxelState::kFree) grid.set({i, j, k}, Occupancy::kOccupied);
  const Aabb covered = grid.box();
  if (!(covered.min_m.x <= bounds.min_m.x - 1.0 && covered.max_m.x >= bounds.max_m.x + 1.0 &&
        covered.min_m.y <= bounds.min_m.y - 1.0 && covered.max_m.y >= bounds.max_m.y + 1.0)) {
    error = "voxelised region does not cover the planning bounds";
    return std::nullopt;
  }
  Scene s{name, std::move(grid), bounds, bounds, bounds, kSitlMinSeparationM, "sitl",
          std::make_shared<const sitl::VoxelGrid>(std::move(*truth))};
  return s;
}

// Distance from p to the nearest infrastructure voxel (its box) of the ground truth, or +inf when
// none lies within max_m.
double infrastructureDistanceM(const sitl::VoxelGrid& truth, const Vec3& p, double max_m) {
  const double r = truth.resolution_m();
  const sitl::VoxelKey c = truth.keyOf(sitl::Vec3(p.x, p.y, p.z));
  const std::int32_t reach = static_cast<std::int32_t>(std::ceil(max_m / r)) + 1;
  double best2 = max_m * max_m;
  bool found = false;
  const auto gap = [](double x, double lo, double hi) { return x < lo ? lo - x : (x > hi ? x - hi : 0.0); };
  for (std::int32_t dk = -reach; dk <= reach; ++dk)
    for (std::int32_t dj = -reach; dj <= reach; ++dj)
      for (std::int32_t di = -reach; di <= reach; ++di) {
        const sitl::VoxelKey v{c.i + di, c.j + dj, c.k + dk};
        if (truth.state(v) != sitl::VoxelState::kInfrastructure) continue;
        const double gx = gap(p.x, v.i * r, (v.i + 1) * r), gy = gap(p.y, v.j * r, (v.j + 1) * r),
                     gz = gap(p.z, v.k * r, (v.k + 1) * r);
        const double d2 = gx * gx + gy * gy + gz * gz;
        if (d2 <= best2) {
          best2 = d2;
          found = true;
        }
      }
  return found ? std::sqrt(best2) : std::numeric_limits<double>::infinity();
}

std::uint64_t nameHash(const std::string& name) {
  std::uint64_t h = 0xCBF29CE484222325ULL;  // FNV-1a
  for (unsigned char ch : name) h = (h ^ ch) * 0x100000001B3ULL;
  return h;
}

struct Problem {
  std::string name;
  int scene = 0;
  Vec3 start, goal;
};

// The independent reference (--reference): Lazy Theta* (any-angle A*) over the voxel centres of
// the bounds, 26-connected, every edge and line of sight checked by the same checker, then our
// PathShortener with a large work budget until it converges. Not a planner anyone flies: slow,
// but with no sampling, so it says whether both sampling planners missed a shorter way.
class ReferencePlanner {
 public:
  ReferencePlanner(const motion::CollisionChecker& checker, const Aabb& bounds, double resolution_m)
      : checker_(checker), r_(resolution_m) {
    lo_ = motion::voxelKeyOf(bounds.min_m, r_);
    const motion::VoxelKey hi = motion::voxelKeyOf(bounds.max_m, r_);
    nx_ = hi.i - lo_.i + 1, ny_ = hi.j - lo_.j + 1, nz_ = hi.k - lo_.k + 1;
    const std::size_t n = static_cast<std::size_t>(nx_) * ny_ * nz_ + 2;
    free_.assign(n, 0);
    g_.resize(n), parent_.resize(n), closed_.resize(n);
  }

  // Length of the shortened reference path, NaN when none was found.
  double plan(const Vec3& start, const Vec3& goal, std::uint64_t seed) {
    const std::int32_t start_id = nodes(), goal_id = nodes() + 1;
    start_ = start, goal_ = goal;
    std::fill(g_.begin(), g_.end(), std::numeric_limits<double>::infinity());
    std::fill(closed_.begin(), closed_.end(), 0);
    heap_.clear();
    const auto h = [&](std::int32_t id) { return motion::distance(at(id), goal); };
    const auto push = [&](std::int32_t id, double g, std::int32_t parent) {
      g_[static_cast<std::size_t>(id)] = g;
      parent_[static_cast<std::size_t>(id)] = parent;
      heap_.push_back({g + h(id), g, id});
      std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
    };
    push(start_id, 0.0, start_id);
    bool found = false;
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
      const Entry e = heap_.back();
      heap_.pop_back();
      const std::size_t s = static_cast<std::size_t>(e.id);
      if (closed_[s] || e.g > g_[s]) continue;
      // Lazy Theta*: the line of sight to the parent was assumed; check it now, else take the
      // best closed neighbour the vertex sees.
      if (e.id != start_id && !checker_.segmentFree(at(parent_[s]), at(e.id))) {
        double best = std::numeric_limits<double>::infinity();
        std::int32_t best_parent = -1;
        forNeighbours(e.id, [&](std::int32_t n) {
          if (!closed_[static_cast<std::size_t>(n)]) return;
          const double c = g_[static_cast<std::size_t>(n)] + motion::distance(at(n), at(e.id));
          if (c < best && checker_.segmentFree(at(n), at(e.id))) best = c, best_parent = n;
        });
        if (best_parent < 0) continue;  // reached only through a blocked line: not a vertex
        g_[s] = best, parent_[s] = best_parent;
      }
      closed_[s] = 1;
      if (e.id == goal_id) {
        found = true;
        break;
      }
      const std::int32_t via = parent_[s];
      forNeighbours(e.id, [&](std::int32_t n) {
        if (closed_[static_cast<std::size_t>(n)]) return;
        const double c = g_[static_cast<std::size_t>(via)] + motion::distance(at(via), at(n));
        if (c < g_[static_cast<std::size_t>(n)]) push(n, c, via);
      });
    }
    if (!found) return std::nan("");
    std::vector<Vec3> rev;
    for (std::int32_t id = goal_id; id != start_id; id = parent_[static_cast<std::size_t>(id)]) rev.push_back(at(id));
    rev.push_back(start);
    motion::Waypoints path(4096);
    for (auto it = rev.rbegin(); it != rev.rend(); ++it) path.push(*it);
    motion::ShortcutConfig sc;
    sc.max_points = 4096;
    sc.max_work = 0;
    sc.random_attempts = 2000;
    sc.rounds = 10;
    sc.tighten_levels = 5;
    sc.seed = seed;
    motion::PathShortener shortener(sc, checker_);
    exec::Budget budget = exec::Budget::work(2'000'000);
    shortener.shorten(path, budget);
    return path.lengthM();
  }

 private:
  struct Entry {
    double f, g;
    std::int32_t id;
    bool operator>(const Entry& o) const { return f > o.f || (f == o.f && id > o.id); }
  };
  std::int32_t nodes() const { return nx_ * ny_ * nz_; }
  Vec3 at(std::int32_t id) const {
    if (id == nodes()) return start_;
    if (id == nodes() + 1) return goal_;
    const std::int32_t i = id % nx_, j = (id / nx_) % ny_, k = id / (nx_ * ny_);
    return motion::voxelCentre({lo_.i + i, lo_.j + j, lo_.k + k}, r_);
  }
  bool isFree(std::int32_t id) {
    std::uint8_t& f = free_[static_cast<std::size_t>(id)];
    if (f == 0) f = checker_.pointFree(at(id)) ? 1 : 2;
    return f == 1;
  }
  // The 26 lattice neighbours that are free, plus the goal next to the goal's voxel; the start's
  // neighbours are its voxel's and their neighbours.
  template <class F>
  void forNeighbours(std::int32_t id, F&& f) {
    const motion::VoxelKey c = motion::voxelKeyOf(at(id), r_);
    const motion::VoxelKey gk = motion::voxelKeyOf(goal_, r_);
    const bool lattice = id < nodes();
    for (std::int32_t dk = -1; dk <= 1; ++dk)
      for (std::int32_t dj = -1; dj <= 1; ++dj)
        for (std::int32_t di = -1; di <= 1; ++di) {
          if (lattice && di == 0 && dj == 0 && dk == 0) continue;
          const std::int32_t i = c.i + di - lo_.i, j = c.j + dj - lo_.j, k = c.k + dk - lo_.k;
          if (i < 0 || j < 0 || k < 0 || i >= nx_ || j >= ny_ || k >= nz_) continue;
          const std::int32_t n = i + nx_ * (j + ny_ * k);
          if (isFree(n)) f(n);
        }
    if (lattice && std::abs(c.i - gk.i) <= 1 && std::abs(c.j - gk.j) <= 1 && std::abs(c.k - gk.k) <= 1) f(nodes() + 1);
  }

  const motion::CollisionChecker& checker_;
  double r_;
  motion::VoxelKey lo_;
  std::int32_t nx_ = 0, ny_ = 0, nz_ = 0;
  Vec3 start_, goal_;
  std::vector<std::uint8_t> free_, closed_;
  std::vector<double> g_;
  std::vector<std::int32_t> parent_;
  std::vector<Entry> heap_;
};

struct Tally {
  std::string family, scene;
  double ratio = 0.0;  // NaN unless both solved
  bool ours_solved = false, ompl_solved = false;
};

// ---- OMPL adapters around our checker ----
class Validity final : public ob::StateValidityChecker {
 public:
  Validity(const ob::SpaceInformationPtr& si, const motion::CollisionChecker& c) : ob::StateValidityChecker(si), c_(c) {}
  bool isValid(const ob::State* s) const override {
    const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    return c_.pointFree({v[0], v[1], v[2]});
  }

 private:
  const motion::CollisionChecker& c_;
};

class Motion final : public ob::MotionValidator {
 public:
  Motion(const ob::SpaceInformationPtr& si, const motion::CollisionChecker& c) : ob::MotionValidator(si), c_(c) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool ok = c_.segmentFree(at(s1), at(s2));
    ok ? ++valid_ : ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last_valid) const override {
    const Vec3 a = at(s1), b = at(s2);
    const int n = std::max(1, static_cast<int>(std::ceil(motion::distance(a, b) / (0.25 * kResolutionM))));
    Vec3 prev = a;
    for (int i = 1; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      const Vec3 p = motion::lerp(a, b, t);
      if (!c_.segmentFree(prev, p)) {
        const double good = static_cast<double>(i - 1) / n;
        if (last_valid.first != nullptr) si_->getStateSpace()->interpolate(s1, s2, good, last_valid.first);
        last_valid.second = good;
        ++invalid_;
        return false;
      }
      prev = p;
    }
    ++valid_;
    return true;
  }

 private:
  static Vec3 at(const ob::State* s) {
    const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    return {v[0], v[1], v[2]};
  }
  const motion::CollisionChecker& c_;
};

struct Outcome {
  bool solved = false;
  double cost_m = 0.0;
  double ms = 0.0;
  double search_cost_m = 0.0;  // before shortening
  std::uint64_t checks = 0;
  std::int64_t nodes = 0;
  std::uint64_t iterations = 0;
};

std::string num(double v, int decimals = 3) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string triple(const Vec3& v) { return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]"; }

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool verifyWithFcl(const motion::FclChecker& fcl, std::span<const Vec3> path, const Vec3& s, const Vec3& g) {
  if (path.size() < 2 || !(path.front() == s) || motion::distance(path.back(), g) > 1e-6) return false;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    if (!fcl.segmentFree(path[i], path[i + 1])) return false;
  }
  return true;
}

double loadAverage() {
  double l[1] = {0.0};
  return getloadavg(l, 1) == 1 ? l[0] : std::nan("");
}

}  // namespace

int runRrt(const Args& args) {
  const std::string json_path = args.option("--json");
  const int per_scene = std::max(1, std::atoi(args.option("--problems", "8").c_str()));
  const std::uint64_t seed = std::strtoull(args.option("--seed", "1").c_str(), nullptr, 10);
  const double range_m = std::atof(args.option("--range-m", "4").c_str());
  const bool ompl_informed = args.flag("--ompl-informed");
  const bool with_reference = args.flag("--reference");
  const double min_blocked_m = std::atof(args.option("--min-blocked-m", "2").c_str());
  std::vector<double> budgets_ms;
  if (!args.option("--budget-ms").empty()) {
    budgets_ms.push_back(std::atof(args.option("--budget-ms").c_str()));
    if (!(budgets_ms[0] > 0.0)) {
      std::fprintf(stderr, "gatsbi-bench rrt: --budget-ms must be a positive number of milliseconds\n");
      return 2;
    }
  } else {
    budgets_ms = {50.0, 100.0, 250.0};
  }
  if (!(range_m > 0.0)) {
    std::fprintf(stderr, "gatsbi-bench rrt: --range-m must be positive\n");
    return 2;
  }
  JsonLines out(json_path);
  if (!out.ok()) {
    std::fprintf(stderr, "gatsbi-bench rrt: cannot write %s\n", json_path.c_str());
    return 2;
  }
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(seed);
  linux_io::MonotonicClock clock;
  const double load_before = loadAverage();

  // Which scenes: names and families, comma-separated.
  std::vector<std::string> sitl_names;
  for (const sitl::SceneInfo& info : sitl::builtInScenes()) sitl_names.emplace_back(info.name);
  std::set<std::string> selected;
  {
    const std::string list = args.option("--scenes", "all");
    std::size_t from = 0;
    while (from <= list.size()) {
      const std::size_t comma = std::min(list.find(',', from), list.size());
      const std::string word = list.substr(from, comma - from);
      from = comma + 1;
      if (word.empty()) continue;
      const bool synthetic = word == "synthetic" || word == "all", sitl_family = word == "sitl" || word == "all";
      if (synthetic) selected.insert(std::begin(kSyntheticScenes), std::end(kSyntheticScenes));
      if (sitl_family) selected.insert(sitl_names.begin(), sitl_names.end());
      if (synthetic || sitl_family) continue;
      if (std::find(std::begin(kSyntheticScenes), std::end(kSyntheticScenes), word) == std::end(kSyntheticScenes) &&
          std::find(sitl_names.begin(), sitl_names.end(), word) == sitl_names.end()) {
        std::string known = "synthetic, sitl, all";
        for (const char* n : kSyntheticScenes) known += std::string(", ") + n;
        for (const std::string& n : sitl_names) known += ", " + n;
        std::fprintf(stderr, "gatsbi-bench rrt: unknown scene '%s' in --scenes (known: %s)\n", word.c_str(), known.c_str());
        return 2;
      }
      selected.insert(word);
    }
    if (selected.empty()) {
      std::fprintf(stderr, "gatsbi-bench rrt: --scenes names no scene\n");
      return 2;
    }
  }

  // The synthetic scenes are always built (they are cheap; the forest also hosts the
  // collision-check rates and the synthetic problems come from one generator in scene order), the
  // SITL scenes when selected.
  std::vector<Scene> scenes;
  scenes.push_back(forestScene(seed));
  scenes.push_back(bridgeScene(seed + 1));
  scenes.push_back(corridorScene(seed + 2));
  for (const std::string& name : sitl_names) {
    if (selected.count(name) == 0) continue;
    std::string error;
    const exec::TimeUs t0 = clock.nowUs();
    std::optional<Scene> s = sitlScene(name, seed, error);
    if (!s) {
      std::fprintf(stderr, "gatsbi-bench rrt: scene %s: %s\n", name.c_str(), error.c_str());
      return 1;
    }
    std::printf("scene %s: ground truth %zu infrastructure / %zu obstacle / %zu enclosed voxels at %.2f m, bounds "
                "[%.1f %.1f %.1f] - [%.1f %.1f %.1f] (%.0f ms)\n",
                name.c_str(), s->truth->count(sitl::VoxelState::kInfrastructure), s->truth->count(sitl::VoxelState::kObstacle),
                s->truth->count(sitl::VoxelState::kEnclosed), kResolutionM, s->bounds.min_m.x, s->bounds.min_m.y,
                s->bounds.min_m.z, s->bounds.max_m.x, s->bounds.max_m.y, s->bounds.max_m.z,
                1e-3 * static_cast<double>(clock.nowUs() - t0));
    scenes.push_back(std::move(*s));
  }
  motion::CheckerConfig cc;
  cc.vehicle = kVehicle;
  std::vector<std::unique_ptr<motion::CollisionChecker>> checkers;
  std::vector<std::unique_ptr<motion::FclChecker>> fcls;
  for (const Scene& s : scenes) {
    checkers.push_back(std::make_unique<motion::CollisionChecker>(cc));
    fcls.push_back(std::make_unique<motion::FclChecker>(kVehicle));
    const bool fcl_needed = selected.count(s.name) != 0 || &s == &scenes[0];
    if (checkers.back()->prepare(s.grid, s.bounds) != motion::CheckerStatus::kOk ||
        (fcl_needed && fcls.back()->build(s.grid, s.bounds) != motion::CheckerStatus::kOk)) {
      std::fprintf(stderr, "gatsbi-bench rrt: scene %s does not prepare\n", s.name.c_str());
      return 1;
    }
  }

  // Problems: seeded free pairs, far enough apart, straight line blocked by at least min_blocked_m.
  const auto acceptable = [&](const Scene& s, const motion::CollisionChecker& c, const Vec3& a, const Vec3& b) {
    if (motion::distance(a, b) < s.min_separation_m || !c.pointFree(a) || !c.pointFree(b) || c.segmentFree(a, b)) return false;
    const double step = 0.05;
    const int samples = static_cast<int>(std::ceil(motion::distance(a, b) / step));
    int blocked = 0;
    for (int k = 0; k <= samples; ++k) blocked += !c.pointFree(motion::lerp(a, b, static_cast<double>(k) / samples));
    return blocked * step >= min_blocked_m;
  };
  std::vector<Problem> problems;
  gtsp::Rng prng(seed * 7919 + 17);
  for (std::size_t si = 0; si < scenes.size(); ++si) {
    const Scene& s = scenes[si];
    const motion::CollisionChecker& c = *checkers[si];
    std::vector<Problem> made;
    if (!s.truth) {
      for (int attempt = 0; attempt < 200000 && static_cast<int>(made.size()) < per_scene; ++attempt) {
        const Vec3 a = uniformIn(prng, s.start_region), b = uniformIn(prng, s.goal_region);
        if (acceptable(s, c, a, b)) made.push_back({"", static_cast<int>(si), a, b});
      }
    } else {
      // The inspection band (header): free for the vehicle, 1.5-6 m from the infrastructure.
      gtsp::Rng rng(seed * 7919 + 17 + nameHash(s.name));
      const auto bandPoint = [&](Vec3& out) {
        for (int tries = 0; tries < 100000; ++tries) {
          const Vec3 p = uniformIn(rng, s.start_region);
          if (!c.pointFree(p)) continue;
          const double d = infrastructureDistanceM(*s.truth, p, kBandMaxM);
          if (d >= kBandMinM && d <= kBandMaxM) {
            out = p;
            return true;
          }
        }
        return false;
      };
      for (int attempt = 0; attempt < 20000 && static_cast<int>(made.size()) < per_scene; ++attempt) {
        Vec3 a, b;
        if (!bandPoint(a) || !bandPoint(b)) break;
        if (acceptable(s, c, a, b)) made.push_back({"", static_cast<int>(si), a, b});
      }
    }
    if (selected.count(s.name) == 0) continue;
    if (static_cast<int>(made.size()) < per_scene)
      std::printf("scene %s: only %zu of %d problems found\n", s.name.c_str(), made.size(), per_scene);
    for (std::size_t k = 0; k < made.size(); ++k) {
      char name[96];
      std::snprintf(name, sizeof name, "%s-%02zu", s.name.c_str(), k);
      made[k].name = name;
      problems.push_back(made[k]);
    }
  }

  // Collision-check rates at 0.5 m on the forest: random segments up to the steering range.
  double fast_rate = 0.0, fcl_capsule_rate = 0.0, fcl_sphere_rate = 0.0, fast_point_rate = 0.0;
  {
    const motion::CollisionChecker& c = *checkers[0];
    const motion::FclChecker& f = *fcls[0];
    gtsp::Rng r(99);
    const int n = 400000;
    std::vector<Vec3> a(n), b(n);
    for (int i = 0; i < n; ++i) {
      a[static_cast<std::size_t>(i)] = uniformIn(r, scenes[0].bounds);
      Vec3 dir{r.unit() * 2 - 1, r.unit() * 2 - 1, r.unit() * 2 - 1};
      const double l = motion::norm(dir);
      Vec3 e = a[static_cast<std::size_t>(i)] + dir * (r.unit() * range_m / std::max(l, 1e-9));
      if (!scenes[0].bounds.contains(e)) e = a[static_cast<std::size_t>(i)];
      b[static_cast<std::size_t>(i)] = e;
    }
    int free_count = 0;
    exec::TimeUs t0 = clock.nowUs();
    for (int i = 0; i < n; ++i) free_count += c.segmentFree(a[static_cast<std::size_t>(i)], b[static_cast<std::size_t>(i)]);
    fast_rate = n / (1e-6 * static_cast<double>(clock.nowUs() - t0));
    t0 = clock.nowUs();
    for (int i = 0; i < n; ++i) free_count += c.pointFree(a[static_cast<std::size_t>(i)]);
    fast_point_rate = n / (1e-6 * static_cast<double>(clock.nowUs() - t0));
    const int nf = 20000;
    t0 = clock.nowUs();
    for (int i = 0; i < nf; ++i) free_count += f.segmentFree(a[static_cast<std::size_t>(i)], b[static_cast<std::size_t>(i)]);
    fcl_capsule_rate = nf / (1e-6 * static_cast<double>(clock.nowUs() - t0));
    t0 = clock.nowUs();
    for (int i = 0; i < nf; ++i) free_count += f.pointFree(a[static_cast<std::size_t>(i)]);
    fcl_sphere_rate = nf / (1e-6 * static_cast<double>(clock.nowUs() - t0));
    std::printf("collision checks (forest, 0.5 m, segments 0..%.1f m, R = %.2f m): fast %.2f M seg/s, %.2f M pt/s; "
                "FCL capsule %.0f seg/s, FCL sphere %.0f pt/s (free %d)\n",
                range_m, kVehicle.collisionRadiusM(), fast_rate * 1e-6, fast_point_rate * 1e-6, fcl_capsule_rate,
                fcl_sphere_rate, free_count);
  }

  motion::PlannerConfig pc;
  pc.rrt.max_nodes = 400'000;
  pc.rrt.range_m = range_m;
  pc.rrt.goal_bias = kGoalBias;
  pc.rrt.seed = seed;
  pc.shortcut.seed = seed;
  pc.shortcut_time_fraction = 1.0 - kSearchFraction;
  std::vector<std::unique_ptr<motion::PointToPointPlanner>> ours;
  for (std::size_t si = 0; si < scenes.size(); ++si) ours.push_back(std::make_unique<motion::PointToPointPlanner>(pc, *checkers[si], &clock));

  std::vector<ob::SpaceInformationPtr> sis;
  for (std::size_t si = 0; si < scenes.size(); ++si) {
    auto space = std::make_shared<ob::RealVectorStateSpace>(3);
    ob::RealVectorBounds b(3);
    const Aabb& bb = scenes[si].bounds;
    b.setLow(0, bb.min_m.x), b.setHigh(0, bb.max_m.x);
    b.setLow(1, bb.min_m.y), b.setHigh(1, bb.max_m.y);
    b.setLow(2, bb.min_m.z), b.setHigh(2, bb.max_m.z);
    space->setBounds(b);
    auto si_ptr = std::make_shared<ob::SpaceInformation>(space);
    si_ptr->setStateValidityChecker(std::make_shared<Validity>(si_ptr, *checkers[si]));
    si_ptr->setMotionValidator(std::make_shared<Motion>(si_ptr, *checkers[si]));
    si_ptr->setStateValidityCheckingResolution(0.25 * kResolutionM / space->getMaximumExtent());
    si_ptr->setup();
    sis.push_back(si_ptr);
  }

  // The reference lengths (--reference), once per problem: they do not depend on the budget.
  std::vector<double> reference_m(problems.size(), std::nan(""));
  if (with_reference) {
    std::vector<std::unique_ptr<ReferencePlanner>> refs(scenes.size());
    for (std::size_t pi = 0; pi < problems.size(); ++pi) {
      const Problem& p = problems[pi];
      const std::size_t si = static_cast<std::size_t>(p.scene);
      if (!refs[si]) refs[si] = std::make_unique<ReferencePlanner>(*checkers[si], scenes[si].bounds, kResolutionM);
      const exec::TimeUs t0 = clock.nowUs();
      reference_m[pi] = refs[si]->plan(p.start, p.goal, seed);
      std::printf("reference %-22s %8s m (straight %.2f m, %.0f ms)\n", p.name.c_str(), num(reference_m[pi], 2).c_str(),
                  motion::distance(p.start, p.goal), 1e-3 * static_cast<double>(clock.nowUs() - t0));
    }
  }

  std::vector<double> all_ratios;
  int all_runs = 0, all_ours = 0, all_ompl = 0;
  double worst_median = 0.0;
  std::uint64_t planner_checks = 0;
  double planner_check_s = 0.0;
  std::printf("%-12s %7s %10s %10s %7s %7s %8s %8s %8s %8s %8s\n", "problem", "budget", "ours_m", "ompl_m", "ratio", "ours_ms",
              "ompl_ms", "our_it", "ompl_it", "our_nod", "ompl_nod");
  for (const double budget_ms : budgets_ms) {
    std::vector<double> ratios;
    int ours_solved = 0, ompl_solved = 0;
    std::vector<Tally> per_problem;  // for the breakdown by family and by scene
    // With --reference, over the compared pairs: best known (reference or either planner in this
    // run) / OMPL, the lowest median ratio any planner could reach; and each side's gap to it.
    std::vector<double> best_over_ompl, ours_gap_pct, ompl_gap_pct;
    for (std::size_t pi = 0; pi < problems.size(); ++pi) {
      const Problem& p = problems[pi];
      const std::size_t si = static_cast<std::size_t>(p.scene);
      Outcome o, m;
      m.cost_m = std::nan("");
      m.search_cost_m = std::nan("");
      const auto runOurs = [&] {
        const std::uint64_t checks0 = checkers[si]->counters().segment_checks;
        const exec::TimeUs t0 = clock.nowUs();
        exec::Budget budget = exec::Budget::time(clock, static_cast<exec::TimeUs>(budget_ms * 1000.0));
        const motion::PlannerResult r = ours[si]->plan(p.start, p.goal, budget);
        o.ms = 1e-3 * static_cast<double>(clock.nowUs() - t0);
        o.checks = checkers[si]->counters().segment_checks - checks0;
        o.nodes = r.rrt.nodes;
        o.solved = motion::hasPath(r.status) && verifyWithFcl(*fcls[si], ours[si]->path(), p.start, p.goal);
        o.cost_m = o.solved ? r.length_m : std::nan("");
        o.search_cost_m = motion::hasPath(r.status) ? r.rrt.cost_m : std::nan("");
        o.iterations = r.rrt.iterations;
        planner_checks += o.checks;
        planner_check_s += 1e-3 * o.ms;
      };
      const auto runOmpl = [&] {
        auto pdef = std::make_shared<ob::ProblemDefinition>(sis[si]);
        ob::ScopedState<> start(sis[si]->getStateSpace()), goal(sis[si]->getStateSpace());
        start[0] = p.start.x, start[1] = p.start.y, start[2] = p.start.z;
        goal[0] = p.goal.x, goal[1] = p.goal.y, goal[2] = p.goal.z;
        pdef->setStartAndGoalStates(start, goal);
        pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(sis[si]));
        auto planner = std::make_shared<og::RRTstar>(sis[si]);
        planner->setRange(range_m);
        planner->setGoalBias(kGoalBias);
        if (ompl_informed) planner->setInformedSampling(true);
        planner->setProblemDefinition(pdef);
        planner->setup();
        og::PathSimplifier simplifier(sis[si]);
        const exec::TimeUs t0 = clock.nowUs();
        const ob::PlannerStatus st = planner->solve(ob::timedPlannerTerminationCondition(kSearchFraction * budget_ms * 1e-3));
        if (st == ob::PlannerStatus::EXACT_SOLUTION) {
          og::PathGeometric path(*pdef->getSolutionPath()->as<og::PathGeometric>());
          m.search_cost_m = path.length();
          const double left_s = std::max(0.0, budget_ms * 1e-3 - 1e-6 * static_cast<double>(clock.nowUs() - t0));
          simplifier.simplify(path, ob::timedPlannerTerminationCondition(left_s));
          m.ms = 1e-3 * static_cast<double>(clock.nowUs() - t0);
          std::vector<Vec3> pts;
          for (std::size_t i = 0; i < path.getStateCount(); ++i) {
            const double* v = path.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
            pts.push_back({v[0], v[1], v[2]});
          }
          m.solved = verifyWithFcl(*fcls[si], pts, p.start, p.goal);
          m.cost_m = m.solved ? path.length() : std::nan("");
        } else {
          m.ms = 1e-3 * static_cast<double>(clock.nowUs() - t0);
        }
        m.iterations = planner->numIterations();
        if (std::getenv("GATSBI_RRT_DEBUG") != nullptr) {
          const auto* mv = sis[si]->getMotionValidator().get();
          std::printf("  ompl motion checks valid %u invalid %u\n", mv->getValidMotionCount(), mv->getInvalidMotionCount());
          sis[si]->getMotionValidator()->resetMotionCounter();
        }
        ob::PlannerData data(sis[si]);
        planner->getPlannerData(data);
        m.nodes = static_cast<std::int64_t>(data.numVertices());
      };
      // Alternate who goes first so that a noisy neighbour hurts both alike.
      if (pi % 2 == 0) {
        runOurs();
        runOmpl();
      } else {
        runOmpl();
        runOurs();
      }
      ours_solved += o.solved;
      ompl_solved += m.solved;
      const double ratio = (o.solved && m.solved && m.cost_m > 0) ? o.cost_m / m.cost_m : std::nan("");
      if (std::isfinite(ratio)) ratios.push_back(ratio);
      per_problem.push_back({scenes[si].family, scenes[si].name, ratio, o.solved, m.solved});
      if (std::isfinite(ratio) && std::isfinite(reference_m[pi])) {
        const double best = std::min({reference_m[pi], o.cost_m, m.cost_m});
        best_over_ompl.push_back(best / m.cost_m);
        ours_gap_pct.push_back(100.0 * (o.cost_m / best - 1.0));
        ompl_gap_pct.push_back(100.0 * (m.cost_m / best - 1.0));
      }
      std::printf("%-12s %7.0f %10s %10s %7s %7.1f %8.1f %8llu %8llu %8lld %8lld\n", p.name.c_str(), budget_ms,
                  num(o.cost_m, 2).c_str(), num(m.cost_m, 2).c_str(), num(ratio, 3).c_str(), o.ms, m.ms,
                  static_cast<unsigned long long>(o.iterations), static_cast<unsigned long long>(m.iterations),
                  static_cast<long long>(o.nodes), static_cast<long long>(m.nodes));
      out.line("{\"problem\": \"" + p.name + "\", \"budget_ms\": " + num(budget_ms, 0) + ", \"ours_cost\": " + num(o.cost_m) +
               ", \"ompl_cost\": " + num(m.cost_m) + ", \"ours_solved\": " + (o.solved ? "true" : "false") +
               ", \"ompl_solved\": " + (m.solved ? "true" : "false") + ", \"cost_ratio\": " + num(ratio, 4) +
               ", \"straight_m\": " + num(motion::distance(p.start, p.goal)) + ", \"ours_search_cost\": " + num(o.search_cost_m) +
               ", \"ompl_search_cost\": " + num(m.search_cost_m) + ", \"ours_ms\": " + num(o.ms, 2) + ", \"ompl_ms\": " +
               num(m.ms, 2) + ", \"ours_nodes\": " + std::to_string(o.nodes) + ", \"ompl_nodes\": " +
               std::to_string(m.nodes) + ", \"ours_iterations\": " + std::to_string(o.iterations) + ", \"ompl_iterations\": " +
               std::to_string(m.iterations) + ", \"ours_segment_checks\": " + std::to_string(o.checks) +
               (with_reference ? ", \"reference_cost\": " + num(reference_m[pi]) : std::string()) + ", \"scene\": \"" +
               scenes[si].name + "\", \"family\": \"" + scenes[si].family + "\", \"start\": " + triple(p.start) +
               ", \"goal\": " + triple(p.goal) + "}");
    }
    const int n = static_cast<int>(problems.size());
    const double med = median(ratios);
    worst_median = std::max(worst_median, std::isfinite(med) ? med : 1e9);
    all_ratios.insert(all_ratios.end(), ratios.begin(), ratios.end());
    all_runs += n;
    all_ours += ours_solved;
    all_ompl += ompl_solved;
    std::printf("budget %.0f ms: median cost ratio ours/OMPL %.3f over %zu pairs, success ours %d/%d, OMPL %d/%d\n", budget_ms,
                med, ratios.size(), ours_solved, n, ompl_solved, n);
    // Breakdown: each family, then each scene, in the order the problems came.
    std::vector<std::string> families, scene_names;
    for (const Tally& t : per_problem) {
      if (std::find(families.begin(), families.end(), t.family) == families.end()) families.push_back(t.family);
      if (std::find(scene_names.begin(), scene_names.end(), t.scene) == scene_names.end()) scene_names.push_back(t.scene);
    }
    const auto group = [&](const std::vector<std::string>& keys, bool by_family, const char* label) {
      std::string json = "{";
      for (const std::string& key : keys) {
        std::vector<double> rs;
        int count = 0, ours_ok = 0, ompl_ok = 0;
        for (const Tally& t : per_problem) {
          if ((by_family ? t.family : t.scene) != key) continue;
          ++count;
          ours_ok += t.ours_solved;
          ompl_ok += t.ompl_solved;
          if (std::isfinite(t.ratio)) rs.push_back(t.ratio);
        }
        const double m = median(rs);
        std::printf("  %-6s %-20s median %s over %2zu pairs, solved ours %2d/%d, OMPL %2d/%d\n", label, key.c_str(),
                    num(m, 3).c_str(), rs.size(), ours_ok, count, ompl_ok, count);
        json += std::string(json.size() > 1 ? ", " : "") + "\"" + key + "\": {\"median_cost_ratio\": " + num(m, 4) +
                ", \"compared\": " + std::to_string(rs.size()) + ", \"problems\": " + std::to_string(count) +
                ", \"ours_solved\": " + std::to_string(ours_ok) + ", \"ompl_solved\": " + std::to_string(ompl_ok) + "}";
      }
      return json + "}";
    };
    const std::string by_family = group(families, true, "family");
    const std::string by_scene = group(scene_names, false, "scene");
    std::string reference_fields;
    if (with_reference) {
      std::printf("  reference: median best-known/OMPL %s (the floor for any planner), gap to best known: ours median %s %% "
                  "(max %s %%), OMPL median %s %%\n",
                  num(median(best_over_ompl), 3).c_str(), num(median(ours_gap_pct), 2).c_str(),
                  num(ours_gap_pct.empty() ? std::nan("") : *std::max_element(ours_gap_pct.begin(), ours_gap_pct.end()), 2).c_str(),
                  num(median(ompl_gap_pct), 2).c_str());
      reference_fields = ", \"median_best_known_over_ompl\": " + num(median(best_over_ompl), 4) +
                         ", \"median_ours_gap_pct\": " + num(median(ours_gap_pct), 3) + ", \"median_ompl_gap_pct\": " +
                         num(median(ompl_gap_pct), 3);
    }
    out.line("{\"suite\": \"rrt\", \"budget_ms\": " + num(budget_ms, 0) + ", \"problems\": " + std::to_string(n) +
             ", \"median_cost_ratio\": " + num(med, 4) + ", \"ours_success\": " + num(static_cast<double>(ours_solved) / n, 4) +
             ", \"ompl_success\": " + num(static_cast<double>(ompl_solved) / n, 4) + ", \"compared\": " +
             std::to_string(ratios.size()) + ", \"by_family\": " + by_family + ", \"by_scene\": " + by_scene + reference_fields + "}");
  }
  const double med = median(all_ratios);
  const double load_after = loadAverage();
  const double in_planner_rate = planner_check_s > 0 ? static_cast<double>(planner_checks) / planner_check_s : 0.0;
  std::printf("overall: median cost ratio %.3f (worst budget %.3f), success ours %d/%d, OMPL %d/%d; load %.2f -> %.2f\n", med,
              worst_median, all_ours, all_runs, all_ompl, all_runs, load_before, load_after);
  std::string budgets = "[";
  for (std::size_t i = 0; i < budgets_ms.size(); ++i) budgets += (i ? ", " : "") + num(budgets_ms[i], 0);
  budgets += "]";
  std::string scene_list = "[";
  for (const Scene& sc : scenes) {
    if (selected.count(sc.name) == 0) continue;
    scene_list += std::string(scene_list.size() > 1 ? ", " : "") + "\"" + sc.name + "\"";
  }
  scene_list += "]";
  out.line("{\"suite\": \"rrt\", \"median_cost_ratio\": " + num(med, 4) + ", \"ours_success\": " +
           num(static_cast<double>(all_ours) / std::max(all_runs, 1), 4) + ", \"ompl_success\": " +
           num(static_cast<double>(all_ompl) / std::max(all_runs, 1), 4) + ", \"budgets_ms\": " + budgets +
           ", \"worst_budget_median_cost_ratio\": " + num(worst_median, 4) + ", \"problems\": " + std::to_string(problems.size()) +
           ", \"resolution_m\": " + num(kResolutionM, 2) + ", \"collision_radius_m\": " + num(kVehicle.collisionRadiusM(), 2) +
           ", \"range_m\": " + num(range_m, 2) + ", \"scenes\": " + scene_list + ", \"min_blocked_m\": " + num(min_blocked_m, 2) + ", \"ompl_informed\": " + (ompl_informed ? "true" : "false") +
           ", \"segment_checks_per_s\": " + num(fast_rate, 0) + ", \"point_checks_per_s\": " + num(fast_point_rate, 0) +
           ", \"planner_checks_per_planning_s\": " + num(in_planner_rate, 0) + ", \"fcl_capsule_checks_per_s\": " +
           num(fcl_capsule_rate, 0) + ", \"fcl_sphere_checks_per_s\": " + num(fcl_sphere_rate, 0) + ", \"load_avg_before\": " +
           num(load_before, 2) + ", \"load_avg_after\": " + num(load_after, 2) + "}");
  return 0;
}

}  // namespace gatsbi::bench
