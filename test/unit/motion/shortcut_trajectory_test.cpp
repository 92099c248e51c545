#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "core/exec/budget.hpp"
#include "core/gtsp/rng.hpp"
#include "core/motion/collision_checker.hpp"
#include "core/motion/rrt_star.hpp"
#include "core/motion/shortcut.hpp"
#include "core/motion/trajectory.hpp"
#include "test/unit/motion/scenes.hpp"

namespace gatsbi::motion {
namespace {

// An L-shaped free corridor inside solid rock: the shortest path hugs the inner corner.
VoxelGrid lScene() {
  VoxelGrid g = VoxelGrid::covering(0.5, {{-2, -2, -2}, {22, 22, 6}}, Occupancy::kOccupied);
  g.fillBox({{0.01, 0.01, 0.01}, {19.99, 3.99, 3.99}}, Occupancy::kFree);
  g.fillBox({{16.01, 0.01, 0.01}, {19.99, 19.99, 3.99}}, Occupancy::kFree);
  return g;
}

TEST(Shortcut, ShortensAndStaysFree) {
  const VoxelGrid g = lScene();
  CheckerConfig cc;
  cc.vehicle = {0.3, 0.2};
  CollisionChecker checker(cc);
  ASSERT_EQ(checker.prepare(g, {{0, 0, 0}, {20, 20, 4}}), CheckerStatus::kOk);
  const Vec3 s{1.5, 2, 2}, goal{18, 18.5, 2};
  RrtConfig rc;
  rc.range_m = 2.0;
  rc.seed = 5;
  RrtStar rrt(rc, checker);
  exec::Budget b = exec::Budget::work(3000);
  const PlanResult r = rrt.plan(s, goal, b);
  ASSERT_EQ(r.status, PlanStatus::kSolved);
  Waypoints path(512);
  path.assign(rrt.path());
  ShortcutConfig sc;
  PathShortener shortener(sc, checker);
  exec::Budget sb = exec::Budget::work(100000);
  const std::uint64_t allocs = exec::allocationCount();
  const ShortcutResult res = shortener.shorten(path, sb);
  EXPECT_EQ(exec::allocationCount(), allocs);
  EXPECT_LE(res.after_m, res.before_m + 1e-9);
  EXPECT_TRUE(path[0] == s);
  EXPECT_TRUE(path[path.size() - 1] == goal);
  for (std::int32_t i = 0; i + 1 < path.size(); ++i) {
    EXPECT_TRUE(checker.segmentFree(path[i], path[i + 1]));
    const double len = distance(path[i], path[i + 1]);
    const int n = std::max(1, static_cast<int>(len / 0.02));
    for (int k = 0; k <= n; ++k) {
      const Vec3 p = lerp(path[i], path[i + 1], static_cast<double>(k) / n);
      ASSERT_GE(test::groundTruthClearanceM(g, p, 1.0), cc.vehicle.collisionRadiusM());
    }
  }
  // The taut path wraps the inner corner (16, 4) at 0.5 m; through the point of that arc on the
  // diagonal it is ~29.89 m (a hair shorter than the arc itself).
  const Vec3 corner{16.0 + 0.5 / std::sqrt(2.0), 4.0 - 0.5 / std::sqrt(2.0), 2.0};
  const double optimum = distance(s, corner) + distance(corner, goal);
  EXPECT_LE(res.after_m, 1.01 * optimum) << res.after_m << " vs " << optimum;
  EXPECT_GE(res.after_m, optimum - 0.01);
  EXPECT_LE(path.size(), 16);
  EXPECT_GT(res.checks, 0u);
  // A tiny work budget stops it early, still with a valid path.
  Waypoints again(512);
  again.assign(rrt.path());
  ShortcutConfig tiny = sc;
  tiny.max_work = 5;
  PathShortener limited(tiny, checker);
  exec::Budget lb = exec::Budget::work(100000);
  limited.shorten(again, lb);
  EXPECT_LE(lb.workUsed(), 6u);
  for (std::int32_t i = 0; i + 1 < again.size(); ++i) EXPECT_TRUE(checker.segmentFree(again[i], again[i + 1]));
}

// Clutter scenes: the tightening (step 5) starts from exactly the path steps 1-4 give, never
// lengthens it, keeps the ends and keeps clear of occupied and unknown space by an independent
// dense check against the grid.
TEST(Shortcut, TighteningNeverLengthensAndStaysClear) {
  CheckerConfig cc;
  cc.vehicle = {0.4, 0.3};
  const double radius_m = cc.vehicle.collisionRadiusM();
  double total_gain_m = 0.0;
  int compared = 0;
  for (std::uint64_t scene_seed : {21u, 22u, 23u}) {
    const VoxelGrid g = test::clutterScene(scene_seed);
    CollisionChecker checker(cc);
    ASSERT_EQ(checker.prepare(g, test::clutterBounds()), CheckerStatus::kOk);
    RrtConfig rc;
    rc.range_m = 3.0;
    rc.max_nodes = 20000;
    rc.seed = scene_seed;
    RrtStar rrt(rc, checker);
    ShortcutConfig off;
    off.tighten = false;
    off.max_work = 0;
    ShortcutConfig on = off;
    on.tighten = true;
    PathShortener plain(off, checker), tight(on, checker), again(on, checker);
    gtsp::Rng rng(scene_seed * 31);
    const Aabb& b = checker.bounds();
    const auto freePoint = [&] {
      for (;;) {
        const Vec3 p{b.min_m.x + rng.unit() * (b.max_m.x - b.min_m.x), b.min_m.y + rng.unit() * (b.max_m.y - b.min_m.y),
                     b.min_m.z + rng.unit() * (b.max_m.z - b.min_m.z)};
        if (checker.pointFree(p)) return p;
      }
    };
    for (int trial = 0; trial < 6; ++trial) {
      const Vec3 s = freePoint(), goal = freePoint();
      exec::Budget rb = exec::Budget::work(20000);
      if (rrt.plan(s, goal, rb).status != PlanStatus::kSolved) continue;
      Waypoints a(512), t(512), t2(512);
      a.assign(rrt.path());
      t.assign(rrt.path());
      t2.assign(rrt.path());
      exec::Budget ba = exec::Budget::work(1'000'000), bt = exec::Budget::work(1'000'000), bt2 = exec::Budget::work(1'000'000);
      const ShortcutResult ra = plain.shorten(a, ba);
      const std::uint64_t allocs = exec::allocationCount();
      const ShortcutResult rt = tight.shorten(t, bt);
      EXPECT_EQ(exec::allocationCount(), allocs);
      again.shorten(t2, bt2);
      ASSERT_FALSE(ra.stopped_by_budget);
      ASSERT_FALSE(rt.stopped_by_budget);
      ++compared;
      EXPECT_EQ(ra.before_tighten_m, ra.after_m);
      EXPECT_EQ(rt.before_tighten_m, ra.after_m);  // steps 1-4 are the same
      EXPECT_LE(rt.after_m, rt.before_tighten_m);
      EXPECT_LE(rt.after_m, rt.before_m);
      EXPECT_NEAR(rt.after_m, t.lengthM(), 1e-9);
      EXPECT_GE(rt.after_m, distance(s, goal) - 1e-9);
      total_gain_m += rt.before_tighten_m - rt.after_m;
      ASSERT_TRUE(t[0] == s);
      ASSERT_TRUE(t[t.size() - 1] == goal);
      // Same input, same seed: the same points.
      ASSERT_EQ(t2.size(), t.size());
      for (std::int32_t i = 0; i < t.size(); ++i) EXPECT_TRUE(t2[i] == t[i]) << i;
      for (std::int32_t i = 0; i + 1 < t.size(); ++i) {
        const double len = distance(t[i], t[i + 1]);
        const int n = std::max(1, static_cast<int>(std::ceil(len / 0.02)));
        for (int k = 0; k <= n; ++k) {
          const Vec3 p = lerp(t[i], t[i + 1], static_cast<double>(k) / n);
          ASSERT_EQ(g.at(voxelKeyOf(p, g.resolutionM())), Occupancy::kFree);
          ASSERT_GE(test::groundTruthClearanceM(g, p, 2.0), radius_m) << "edge " << i << " sample " << k;
          ASSERT_TRUE(b.contains(p));
        }
      }
    }
  }
  EXPECT_GE(compared, 10);
  EXPECT_GT(total_gain_m, 1e-3);  // the tightening does shorten some of them
}

// The tightening stops on the work budget (one unit per check, polled before every check or
// pair of checks) and still leaves a free path that is not longer than the input.
TEST(Shortcut, TighteningRespectsAWorkBudget) {
  const VoxelGrid g = test::clutterScene(22);
  CheckerConfig cc;
  cc.vehicle = {0.4, 0.3};
  CollisionChecker checker(cc);
  ASSERT_EQ(checker.prepare(g, test::clutterBounds()), CheckerStatus::kOk);
  RrtConfig rc;
  rc.range_m = 3.0;
  rc.seed = 3;
  RrtStar rrt(rc, checker);
  // A long pair with a blocked straight line, so there is something to shorten.
  gtsp::Rng rng(5);
  const Aabb& bb = checker.bounds();
  const auto freePoint = [&] {
    for (;;) {
      const Vec3 p{bb.min_m.x + rng.unit() * (bb.max_m.x - bb.min_m.x), bb.min_m.y + rng.unit() * (bb.max_m.y - bb.min_m.y),
                   bb.min_m.z + rng.unit() * (bb.max_m.z - bb.min_m.z)};
      if (checker.pointFree(p)) return p;
    }
  };
  Vec3 s = freePoint(), goal = freePoint();
  for (int tries = 0; tries < 1000 && (distance(s, goal) < 14.0 || checker.segmentFree(s, goal)); ++tries) {
    s = freePoint();
    goal = freePoint();
  }
  ASSERT_FALSE(checker.segmentFree(s, goal));
  exec::Budget rb = exec::Budget::work(20000);
  ASSERT_EQ(rrt.plan(s, goal, rb).status, PlanStatus::kSolved);
  ShortcutConfig sc;
  sc.max_work = 0;
  sc.rounds = 1;  // little before step 5, so that most budgets stop inside the tightening
  sc.random_attempts = 20;
  PathShortener shortener(sc, checker);
  Waypoints full(512);
  full.assign(rrt.path());
  exec::Budget unlimited = exec::Budget::work(1'000'000);
  const ShortcutResult converged = shortener.shorten(full, unlimited);
  ASSERT_GT(converged.checks, 50u);
  for (std::uint64_t units : {1u, 7u, 50u, 333u, 2000u, 6000u}) {
    if (units >= converged.checks) continue;
    Waypoints w(512);
    w.assign(rrt.path());
    exec::Budget b = exec::Budget::work(units);
    const ShortcutResult r = shortener.shorten(w, b);
    EXPECT_LE(b.workUsed(), units + 1) << units;
    EXPECT_TRUE(r.stopped_by_budget) << units;
    EXPECT_LE(r.after_m, r.before_m + 1e-12);
    EXPECT_GE(r.after_m, converged.after_m - 1e-9);  // a converged run with the same seed is no worse
    ASSERT_TRUE(w[0] == s);
    ASSERT_TRUE(w[w.size() - 1] == goal);
    for (std::int32_t i = 0; i + 1 < w.size(); ++i) EXPECT_TRUE(checker.segmentFree(w[i], w[i + 1])) << units;
  }
}

TEST(Trajectory, StraightLineIsTrapezoidal) {
  Trajectory traj(16);
  const std::vector<Vec3> pts{{0, 0, 1}, {10, 0, 1}};
  KinematicLimits lim;
  lim.max_speed_m_s = 2.0;
  lim.max_accel_m_s2 = 1.0;
  ASSERT_EQ(traj.build(pts, lim), TrajectoryStatus::kOk);
  EXPECT_NEAR(traj.durationS(), 7.0, 1e-9);  // 2 s up, 3 s at 2 m/s, 2 s down
  const TrajectorySample mid = traj.sample(3.5);
  EXPECT_NEAR(mid.p_m.x, 5.0, 1e-9);
  EXPECT_NEAR(mid.v_m_s.x, 2.0, 1e-9);
  const TrajectorySample start = traj.sample(0.0);
  EXPECT_NEAR(norm(start.v_m_s), 0.0, 1e-12);
  const TrajectorySample end = traj.sample(7.5);
  EXPECT_TRUE(end.finished);
  EXPECT_TRUE(end.p_m == pts.back());
  // Short segment: triangular profile, peak sqrt(a L).
  const std::vector<Vec3> shortp{{0, 0, 0}, {1, 0, 0}};
  ASSERT_EQ(traj.build(shortp, lim), TrajectoryStatus::kOk);
  EXPECT_NEAR(traj.durationS(), 2.0, 1e-9);
  EXPECT_NEAR(norm(traj.sample(1.0).v_m_s), 1.0, 1e-9);
}

TEST(Trajectory, RespectsLimitsAndFollowsThePolyline) {
  const std::vector<Vec3> pts{{0, 0, 1}, {4, 0, 1}, {4, 3, 2}, {1, 5, 2}, {1.2, 5.1, 2}, {6, 8, 3}};
  KinematicLimits lim;
  lim.max_speed_m_s = 3.0;
  lim.max_accel_m_s2 = 1.5;
  lim.corner_tolerance_m = 0.1;
  Trajectory traj(16);
  ASSERT_EQ(traj.build(pts, lim), TrajectoryStatus::kOk);
  const double dt = 1e-3;
  TrajectorySample prev = traj.sample(0.0);
  EXPECT_TRUE(prev.p_m == pts[0]);
  for (double t = dt; t < traj.durationS() + 0.5; t += dt) {
    const TrajectorySample s = traj.sample(t);
    const double speed = norm(s.v_m_s);
    EXPECT_LE(speed, lim.max_speed_m_s + 1e-9);
    // Speed changes by at most a dt (plus rounding).
    EXPECT_LE(std::abs(speed - norm(prev.v_m_s)), lim.max_accel_m_s2 * dt + 1e-6) << t;
    EXPECT_LE(distance(s.p_m, prev.p_m), lim.max_speed_m_s * dt + 1e-9);
    // On the polyline.
    double best = 1e9;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      const Vec3 ab = pts[i + 1] - pts[i];
      const double u = std::clamp(dot(s.p_m - pts[i], ab) / squaredNorm(ab), 0.0, 1.0);
      best = std::min(best, distance(s.p_m, pts[i] + ab * u));
    }
    EXPECT_LE(best, 1e-9);
    prev = s;
  }
  EXPECT_TRUE(prev.finished);
  EXPECT_TRUE(prev.p_m == pts.back());
  EXPECT_EQ(traj.waypointSpeedMS(0), 0.0);
  EXPECT_GT(traj.waypointSpeedMS(4), 0.0);  // a gentle corner is taken without stopping
  EXPECT_EQ(traj.build({}, lim), TrajectoryStatus::kEmptyPath);
  KinematicLimits bad = lim;
  bad.max_accel_m_s2 = 0.0;
  EXPECT_EQ(traj.build(pts, bad), TrajectoryStatus::kInvalidLimits);
  Trajectory small(3);
  EXPECT_EQ(small.build(pts, lim), TrajectoryStatus::kTooManyPoints);
}

}  // namespace
constexpr double kPi = 3.14159265358979323846;

TEST(TransitYaw, StartsAndEndsOnTheStopsHeading) {
  for (const double duration_s : {0.5, 3.0, 6.0, 6.3, 20.0, 61.7}) {
    EXPECT_EQ(transitYawOffsetRad(0.0, duration_s, 1.0), 0.0) << duration_s;
    EXPECT_EQ(transitYawOffsetRad(duration_s, duration_s, 1.0), 0.0) << duration_s;
    EXPECT_EQ(transitYawOffsetRad(-1.0, duration_s, 1.0), 0.0) << duration_s;
    EXPECT_EQ(transitYawOffsetRad(duration_s + 1.0, duration_s, 1.0), 0.0) << duration_s;
    EXPECT_EQ(transitYawOffsetRad(0.5 * duration_s, duration_s, 0.0), 0.0) << duration_s;
    // Close to the end the heading is close to the stop's (no turn left to make on arrival).
    const double near_end = transitYawOffsetRad(duration_s - 1e-3, duration_s, 1.0);
    EXPECT_LT(std::min(near_end, 2.0 * kPi - near_end), 2e-3) << duration_s;
  }
  EXPECT_EQ(transitYawOffsetRad(1.0, 0.0, 1.0), 0.0);
  EXPECT_EQ(transitYawOffsetRad(1.0, 2.0, std::nan("")), 0.0);
}

TEST(TransitYaw, NeverTurnsFasterThanTheRate) {
  for (const double duration_s : {1.0, 4.0, 6.2, 6.3, 12.0, 40.0}) {
    for (const double rate : {0.3, 1.0, 1.5}) {
      const double dt = 1e-3;
      for (double t = 0.0; t < duration_s; t += dt) {
        double d = std::fabs(transitYawOffsetRad(t + dt, duration_s, rate) - transitYawOffsetRad(t, duration_s, rate));
        d = std::min(d, 2.0 * kPi - d);  // across the wrap at 2 pi
        ASSERT_LE(d, rate * dt * (1.0 + 1e-9) + 1e-12) << duration_s << " " << rate << " " << t;
      }
    }
  }
}

TEST(TransitYaw, ALongLegLooksAllRoundAShortOneOutAndBack) {
  // 20 s at 1 rad/s: 3 whole turns, every heading passed.
  bool seen[36] = {};
  for (double t = 0.0; t < 20.0; t += 0.01) {
    const double o = transitYawOffsetRad(t, 20.0, 1.0);
    ASSERT_GE(o, 0.0);
    ASSERT_LT(o, 2.0 * kPi);
    seen[static_cast<int>(o / (2.0 * kPi) * 36.0)] = true;
  }
  for (int b = 0; b < 36; ++b) EXPECT_TRUE(seen[b]) << b;
  // 3 s: out to 1.5 rad at mid-leg, the same way back.
  EXPECT_NEAR(transitYawOffsetRad(1.5, 3.0, 1.0), 1.5, 1e-12);
  EXPECT_NEAR(transitYawOffsetRad(1.0, 3.0, 1.0), transitYawOffsetRad(2.0, 3.0, 1.0), 1e-12);
}

}  // namespace gatsbi::motion
