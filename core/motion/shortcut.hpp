#pragma once
// Path shortening after RRT*: what the executor flies is the shortened path.
//
//  1. greedy vertex reduction: from each kept vertex jump to the farthest later vertex in sight;
//  2. random shortcuts between two points anywhere on the path (not only vertices), kept when the
//     straight piece is free and shorter than the arc it replaces;
//  3. vertex pulling: each interior vertex moves towards the chord of its neighbours as far as
//     both new edges stay free (full step, else bisection) — the path tightens around corners;
//  4. corner refinement: two extra vertices beside every corner, pulled in turn (rounder corners);
//  with 1 between the steps. Every edge of the result has been checked by the collision checker, the ends
//  never move and the length never grows.
//
// Budget: one work unit per segment check, charged to the caller's Budget (polled every check)
// and capped by ShortcutConfig::max_work. Deterministic for a seed. No allocation after the
// constructor (scratch for max_points).
#include <cstdint>

#include "core/exec/budget.hpp"
#include "core/gtsp/rng.hpp"
#include "core/motion/collision_checker.hpp"
#include "core/motion/waypoints.hpp"

namespace gatsbi::motion {

struct ShortcutConfig {
  std::int32_t max_points = 512;
  std::int32_t random_attempts = 200;
  std::int32_t pull_passes = 8;
  std::int32_t rounds = 3;        // repetitions of 2 + 3 while they still gain
  std::uint64_t max_work = 4000;  // segment checks per call; 0 = only the caller's budget
  std::uint64_t seed = 7;
};

struct ShortcutResult {
  double before_m = 0.0;
  double after_m = 0.0;
  std::int32_t points_before = 0;
  std::int32_t points_after = 0;
  std::uint64_t checks = 0;
  bool stopped_by_budget = false;
};

class PathShortener {
 public:
  PathShortener(const ShortcutConfig& config, const CollisionChecker& checker);
  // `path` must be collision-free edge by edge (as the planner returns it).
  ShortcutResult shorten(Waypoints& path, exec::Budget& budget);

 private:
  bool check(const Vec3& a, const Vec3& b);
  bool stop() const;
  void reduceVertices(Waypoints& path);
  bool randomShortcut(Waypoints& path);
  bool pullVertices(Waypoints& path);
  void pullUntilStill(Waypoints& path);
  void refineCorners(Waypoints& path);

  ShortcutConfig config_;
  const CollisionChecker& checker_;
  gtsp::Rng rng_;
  Waypoints scratch_;
  std::vector<double> cumulative_;
  exec::Budget* budget_ = nullptr;
  std::uint64_t checks_ = 0;
  bool stopped_ = false;
};

}  // namespace gatsbi::motion
