#pragma once
// Path shortening after RRT*: what the executor flies is the shortened path.
//
//  1. greedy vertex reduction: from each kept vertex jump to the farthest later vertex in sight;
//  2. random shortcuts between two points anywhere on the path (not only vertices), kept when the
//     straight piece is free and shorter than the arc it replaces;
//  3. vertex pulling: each interior vertex moves towards the chord of its neighbours as far as
//     both new edges stay free (full step, else bisection) — the path tightens around corners;
//  4. corner refinement: two extra vertices beside every corner, pulled in turn (rounder corners);
//  with 1 between the steps;
//  5. tightening until convergence (ShortcutConfig::tighten), tighten_levels times: subdivide
//     the path at a spacing that halves level by level (2 r, r, r / 2, ... for the voxel size r;
//     widened when the point capacity would overflow), pull every interior vertex towards the
//     chord of its neighbours (largest free step by bisection; only vertices whose neighbours
//     moved are tried again) until a pass gains less than tighten_tolerance_m, drop the vertices
//     whose neighbours see each other, then random shortcuts. The polyline converges to the
//     locally shortest (taut) path around the inflated obstacles, in its homotopy class.
//  Every edge of the result has been checked by the collision checker, the ends never move and the
//  length never grows (each step only accepts a change that is free and not longer).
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
  std::int32_t rounds = 3;             // repetitions of 2 + 3 while they still gain
  std::uint64_t max_work = 20000;      // segment checks per call; 0 = only the caller's budget
  std::uint64_t seed = 7;
  bool tighten = true;                 // step 5
  std::int32_t tighten_levels = 4;     // subdivision spacings 2 r, r, r / 2, r / 4
  double tighten_tolerance_m = 1e-4;   // a pass that gains less than this ends a level
};

struct ShortcutResult {
  double before_m = 0.0;
  double after_m = 0.0;
  std::int32_t points_before = 0;
  std::int32_t points_after = 0;
  std::uint64_t checks = 0;
  bool stopped_by_budget = false;
  double before_tighten_m = 0.0;  // length after steps 1-4 (equal to after_m without step 5)
  std::int32_t tighten_passes = 0;  // passes of step 5 over all levels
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
  // Vertex v moved towards the chord of its neighbours a, b as far as both edges stay free.
  struct Pull {
    Vec3 point;          // where it may go (v when nowhere)
    bool tried = false;  // the chord was far enough to try
    bool full = false;   // the whole step to the chord was free
  };
  Pull pullTowardsChord(const Vec3& a, const Vec3& v, const Vec3& b, int bisections);
  bool pullVertices(Waypoints& path);
  void pullUntilStill(Waypoints& path);
  void refineCorners(Waypoints& path);
  bool subdivide(Waypoints& path, double spacing_m);
  double tightenPass(Waypoints& path);
  void dropRedundant(Waypoints& path);
  void tighten(Waypoints& path, ShortcutResult& r);

  ShortcutConfig config_;
  const CollisionChecker& checker_;
  gtsp::Rng rng_;
  Waypoints scratch_;
  std::vector<double> cumulative_;
  std::vector<std::uint8_t> dirty_;
  exec::Budget* budget_ = nullptr;
  std::uint64_t checks_ = 0;
  mutable bool stopped_ = false;  // latched by stop()
};

}  // namespace gatsbi::motion
