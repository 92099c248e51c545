// gatsbi-bench rrt: our RRT* + shortening against OMPL 1.5 og::RRTstar + og::PathSimplifier on the
// same problems, the same R^3 bounds, the same collision checker and the same budget.
//
//   gatsbi-bench rrt [--budget-ms B] [--problems N] [--seed S] [--range-m R] [--min-blocked-m L]
//                    [--ompl-informed] --json FILE
//
// Problems: three synthetic scenes at 0.5 m (a forest, a bridge with piers, a corridor), each with
// N seeded start/goal pairs (default 8) whose straight line is blocked (a free straight line is
// solved exactly by both sides and says nothing): forest pairs anywhere below 5 m at least 20 m
// apart, bridge pairs anywhere around the bridge at least 12 m apart (under, beside, above the
// deck), corridor pairs from the first lane to the last. A pair is kept only when at least
// --min-blocked-m (default 2 m) of its straight line is blocked (positions the vehicle could not
// occupy): a line that merely grazes an obstacle is solved near-optimally by any planner plus
// shortcutting and measures nothing. --min-blocked-m 0 keeps every blocked pair. Unknown blobs are part of every scene: they are
// obstacles for both planners. Without --budget-ms the sweep is 50, 100, 250 ms.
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
// "ompl_solved",...}, a summary per budget {"suite":"rrt","budget_ms",...}, and the last line the
// overall summary {"suite":"rrt","median_cost_ratio","ours_success","ompl_success",...} with the
// collision-check rates measured in the same run: segment_checks_per_s / point_checks_per_s (fast
// checker on random forest segments up to the steering range), fcl_capsule_checks_per_s /
// fcl_sphere_checks_per_s (the FCL authority on the same queries), planner_checks_per_planning_s
// (segment checks our planner made divided by its whole planning time, search overhead included).
// Medians are over the problems both sides solved; success is the solved fraction.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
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
#include "drivers/linux/monotonic_clock.hpp"
#include "tools/bench/bench.hpp"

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
};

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

struct Problem {
  std::string name;
  int scene = 0;
  Vec3 start, goal;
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

  std::vector<Scene> scenes;
  scenes.push_back(forestScene(seed));
  scenes.push_back(bridgeScene(seed + 1));
  scenes.push_back(corridorScene(seed + 2));
  motion::CheckerConfig cc;
  cc.vehicle = kVehicle;
  std::vector<std::unique_ptr<motion::CollisionChecker>> checkers;
  std::vector<std::unique_ptr<motion::FclChecker>> fcls;
  for (const Scene& s : scenes) {
    checkers.push_back(std::make_unique<motion::CollisionChecker>(cc));
    fcls.push_back(std::make_unique<motion::FclChecker>(kVehicle));
    if (checkers.back()->prepare(s.grid, s.bounds) != motion::CheckerStatus::kOk ||
        fcls.back()->build(s.grid, s.bounds) != motion::CheckerStatus::kOk) {
      std::fprintf(stderr, "gatsbi-bench rrt: scene %s does not prepare\n", s.name.c_str());
      return 1;
    }
  }

  // Problems: seeded free pairs, far enough apart, straight line blocked.
  std::vector<Problem> problems;
  gtsp::Rng prng(seed * 7919 + 17);
  for (std::size_t si = 0; si < scenes.size(); ++si) {
    const Scene& s = scenes[si];
    const motion::CollisionChecker& c = *checkers[si];
    int made = 0;
    for (int attempt = 0; attempt < 200000 && made < per_scene; ++attempt) {
      const Vec3 a = uniformIn(prng, s.start_region), b = uniformIn(prng, s.goal_region);
      if (motion::distance(a, b) < s.min_separation_m || !c.pointFree(a) || !c.pointFree(b) || c.segmentFree(a, b)) continue;
      const double step = 0.05;
      const int samples = static_cast<int>(std::ceil(motion::distance(a, b) / step));
      int blocked = 0;
      for (int k = 0; k <= samples; ++k) blocked += !c.pointFree(motion::lerp(a, b, static_cast<double>(k) / samples));
      if (blocked * step < min_blocked_m) continue;
      char name[64];
      std::snprintf(name, sizeof name, "%s-%02d", s.name.c_str(), made);
      problems.push_back({name, static_cast<int>(si), a, b});
      ++made;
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
               std::to_string(m.iterations) + ", \"ours_segment_checks\": " + std::to_string(o.checks) + "}");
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
    out.line("{\"suite\": \"rrt\", \"budget_ms\": " + num(budget_ms, 0) + ", \"problems\": " + std::to_string(n) +
             ", \"median_cost_ratio\": " + num(med, 4) + ", \"ours_success\": " + num(static_cast<double>(ours_solved) / n, 4) +
             ", \"ompl_success\": " + num(static_cast<double>(ompl_solved) / n, 4) + ", \"compared\": " +
             std::to_string(ratios.size()) + "}");
  }
  const double med = median(all_ratios);
  const double load_after = loadAverage();
  const double in_planner_rate = planner_check_s > 0 ? static_cast<double>(planner_checks) / planner_check_s : 0.0;
  std::printf("overall: median cost ratio %.3f (worst budget %.3f), success ours %d/%d, OMPL %d/%d; load %.2f -> %.2f\n", med,
              worst_median, all_ours, all_runs, all_ompl, all_runs, load_before, load_after);
  std::string budgets = "[";
  for (std::size_t i = 0; i < budgets_ms.size(); ++i) budgets += (i ? ", " : "") + num(budgets_ms[i], 0);
  budgets += "]";
  out.line("{\"suite\": \"rrt\", \"median_cost_ratio\": " + num(med, 4) + ", \"ours_success\": " +
           num(static_cast<double>(all_ours) / std::max(all_runs, 1), 4) + ", \"ompl_success\": " +
           num(static_cast<double>(all_ompl) / std::max(all_runs, 1), 4) + ", \"budgets_ms\": " + budgets +
           ", \"worst_budget_median_cost_ratio\": " + num(worst_median, 4) + ", \"problems\": " + std::to_string(problems.size()) +
           ", \"resolution_m\": " + num(kResolutionM, 2) + ", \"collision_radius_m\": " + num(kVehicle.collisionRadiusM(), 2) +
           ", \"range_m\": " + num(range_m, 2) + ", \"min_blocked_m\": " + num(min_blocked_m, 2) + ", \"ompl_informed\": " + (ompl_informed ? "true" : "false") +
           ", \"segment_checks_per_s\": " + num(fast_rate, 0) + ", \"point_checks_per_s\": " + num(fast_point_rate, 0) +
           ", \"planner_checks_per_planning_s\": " + num(in_planner_rate, 0) + ", \"fcl_capsule_checks_per_s\": " +
           num(fcl_capsule_rate, 0) + ", \"fcl_sphere_checks_per_s\": " + num(fcl_sphere_rate, 0) + ", \"load_avg_before\": " +
           num(load_before, 2) + ", \"load_avg_after\": " + num(load_after, 2) + "}");
  return 0;
}

}  // namespace gatsbi::bench
