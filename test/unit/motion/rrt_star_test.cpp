#include "core/motion/rrt_star.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "core/exec/budget.hpp"
#include "core/gtsp/rng.hpp"
#include "core/motion/planner.hpp"
#include "test/unit/motion/scenes.hpp"

namespace gatsbi::motion {
namespace {

constexpr double kBody = 0.4, kMargin = 0.3, kRadius = kBody + kMargin;

// A clock that moves 1 us every time it is read: a deadline becomes a deterministic number of polls.
class TickingClock final : public exec::Clock {
 public:
  exec::TimeUs nowUs() const override { return now_++; }
  void waitUntilUs(exec::TimeUs t) override { now_ = t; }
  mutable exec::TimeUs now_ = 0;
};

CheckerConfig checkerConfig() {
  CheckerConfig c;
  c.vehicle = {kBody, kMargin};
  return c;
}

PlannerConfig plannerConfig(std::uint64_t seed = 1) {
  PlannerConfig c;
  c.rrt.max_nodes = 20000;
  c.rrt.range_m = 3.0;
  c.rrt.seed = seed;
  c.shortcut.seed = seed;
  return c;
}

class RrtScene : public ::testing::Test {
 protected:
  RrtScene() : grid_(test::clutterScene(21)), checker_(checkerConfig()) {}
  void SetUp() override { ASSERT_EQ(checker_.prepare(grid_, test::clutterBounds()), CheckerStatus::kOk); }

  Vec3 freePoint(gtsp::Rng& rng) {
    const Aabb& b = checker_.bounds();
    for (;;) {
      const Vec3 p{b.min_m.x + rng.unit() * (b.max_m.x - b.min_m.x), b.min_m.y + rng.unit() * (b.max_m.y - b.min_m.y),
                   b.min_m.z + rng.unit() * (b.max_m.z - b.min_m.z)};
      if (checker_.pointFree(p)) return p;
    }
  }
  // Dense sampling of every edge against the ground-truth grid: the whole sphere stays clear.
  void expectClear(std::span<const Vec3> path) {
    ASSERT_GE(path.size(), 1u);
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      const double len = distance(path[i], path[i + 1]);
      const int n = std::max(1, static_cast<int>(std::ceil(len / 0.02)));
      for (int s = 0; s <= n; ++s) {
        const Vec3 p = lerp(path[i], path[i + 1], static_cast<double>(s) / n);
        ASSERT_EQ(grid_.at(voxelKeyOf(p, grid_.resolutionM())), Occupancy::kFree) << "edge " << i;
        ASSERT_GE(test::groundTruthClearanceM(grid_, p, 2.0), kRadius) << "edge " << i << " sample " << s;
        ASSERT_TRUE(checker_.bounds().contains(p));
      }
    }
  }

  VoxelGrid grid_;
  CollisionChecker checker_;
};

TEST_F(RrtScene, PathsKeepClearOfOccupiedAndUnknownSpace) {
  gtsp::Rng rng(4);
  PointToPointPlanner planner(plannerConfig(), checker_);
  int solved = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Vec3 s = freePoint(rng), g = freePoint(rng);
    exec::Budget budget = exec::Budget::work(30000);
    const PlannerResult r = planner.plan(s, g, budget);
    if (!hasPath(r.status)) continue;
    ++solved;
    ASSERT_EQ(planner.path().front(), s);
    ASSERT_EQ(planner.path().back(), g);
    expectClear(planner.rrt().path());  // the tree's path ...
    expectClear(planner.path());        // ... and the shortened one
    EXPECT_LE(r.length_m, r.rrt.cost_m + 1e-9);
    EXPECT_GE(r.length_m, distance(s, g) - 1e-9);
  }
  EXPECT_GE(solved, 10);
}

TEST_F(RrtScene, SameSeedSamePath) {
  gtsp::Rng rng(9);
  const Vec3 s = freePoint(rng), g = freePoint(rng);
  std::vector<Vec3> first;
  for (int run = 0; run < 2; ++run) {
    PointToPointPlanner planner(plannerConfig(3), checker_);
    exec::Budget budget = exec::Budget::work(15000);
    const PlannerResult r = planner.plan(s, g, budget);
    ASSERT_TRUE(hasPath(r.status));
    const std::vector<Vec3> path(planner.path().begin(), planner.path().end());
    if (run == 0) {
      first = path;
    } else {
      ASSERT_EQ(path.size(), first.size());
      for (std::size_t i = 0; i < path.size(); ++i) EXPECT_TRUE(path[i] == first[i]) << i;
    }
  }
  // The same planner object gives the same answer again (plan() restarts from the seed).
  PointToPointPlanner planner(plannerConfig(3), checker_);
  exec::Budget warm = exec::Budget::work(15000);
  planner.plan(g, s, warm);
  exec::Budget again = exec::Budget::work(15000);
  planner.plan(s, g, again);
  ASSERT_EQ(planner.path().size(), first.size());
  for (std::size_t i = 0; i < first.size(); ++i) EXPECT_TRUE(planner.path()[i] == first[i]);
}

TEST_F(RrtScene, WorkBudgetIsRespected) {
  gtsp::Rng rng(10);
  RrtConfig c = plannerConfig().rrt;
  c.try_direct = false;
  RrtStar rrt(c, checker_);
  for (const std::uint64_t units : {50u, 500u, 5000u}) {
    const Vec3 s = freePoint(rng), g = freePoint(rng);
    exec::Budget budget = exec::Budget::work(units);
    const PlanResult r = rrt.plan(s, g, budget);
    // One iteration may finish after the limit: at most its checks (k + 3) beyond it.
    EXPECT_LE(budget.workUsed(), units + static_cast<std::uint64_t>(c.max_neighbours) + 3);
    EXPECT_EQ(r.work_used, budget.workUsed());
  }
}

TEST_F(RrtScene, DeadlineIsRespected) {
  gtsp::Rng rng(11);
  TickingClock clock;
  RrtConfig c = plannerConfig().rrt;
  c.try_direct = false;
  RrtStar rrt(c, checker_);
  const Vec3 s = freePoint(rng), g = freePoint(rng);
  exec::Budget budget = exec::Budget::time(clock, 2000);
  const PlanResult r = rrt.plan(s, g, budget);
  // The clock is read once per iteration: the deadline stops the search after ~2000 polls.
  EXPECT_LE(r.iterations, 2001u);
  EXPECT_GE(r.iterations, 1900u);
  EXPECT_TRUE(budget.exhausted());

  // The planner splits a deadline between RRT* and shortening and still ends on time.
  PointToPointPlanner planner(plannerConfig(), checker_, &clock);
  exec::Budget b2 = exec::Budget::time(clock, 3000);
  const exec::TimeUs deadline = b2.deadlineUs();
  planner.plan(s, g, b2);
  EXPECT_LE(clock.now_, deadline + 2);
}

// With a deadline, a search that has used its share without finding a path keeps going in the
// time the shortening would have had (there is nothing to shorten), and still ends on time.
TEST_F(RrtScene, SearchWithoutAPathUsesTheShorteningShare) {
  gtsp::Rng rng(17);
  RrtConfig c = plannerConfig().rrt;
  RrtStar probe(c, checker_);
  Vec3 s, g;
  std::uint64_t first = 0;
  for (int tries = 0; tries < 200 && (first < 300 || first > 5000); ++tries) {
    s = freePoint(rng);
    g = freePoint(rng);
    exec::Budget work = exec::Budget::work(200000);
    const PlanResult r = probe.plan(s, g, work);
    first = r.direct ? 0 : r.first_solution_iteration;
  }
  ASSERT_GE(first, 300u);
  ASSERT_LE(first, 5000u);
  // The clock moves 1 us per read, about one read per iteration: the search's own share (85 %)
  // ends before the first solution, its share plus 80 % of the shortening's goes past it.
  const auto duration = static_cast<exec::TimeUs>(static_cast<double>(first) / 0.91);
  PlannerConfig on = plannerConfig();
  PlannerConfig off = on;
  off.late_search_fraction = 0.0;
  TickingClock clock;
  PointToPointPlanner without(off, checker_, &clock);
  exec::Budget b1 = exec::Budget::time(clock, duration);
  const PlannerResult r1 = without.plan(s, g, b1);
  EXPECT_EQ(r1.status, PlanStatus::kNoPathWithinBudget);
  EXPECT_TRUE(r1.caller_limited);
  PointToPointPlanner with(on, checker_, &clock);
  exec::Budget b2 = exec::Budget::time(clock, duration);
  const exec::TimeUs deadline = b2.deadlineUs();
  const std::uint64_t allocs = exec::allocationCount();
  const PlannerResult r2 = with.plan(s, g, b2);
  EXPECT_EQ(exec::allocationCount(), allocs);
  ASSERT_EQ(r2.status, PlanStatus::kSolved);
  EXPECT_GT(r2.rrt.iterations, r1.rrt.iterations);
  EXPECT_EQ(r2.rrt.first_solution_iteration, first);  // the same sample sequence, continued
  EXPECT_GT(r2.rrt.work_used, r1.rrt.work_used);
  EXPECT_LE(clock.now_, deadline + 2);
  expectClear(with.path());
}

TEST_F(RrtScene, FailuresReturnReasonsWithoutSearching) {
  RrtStar rrt(plannerConfig().rrt, checker_);
  const auto run = [&](const Vec3& s, const Vec3& g) {
    exec::Budget budget = exec::Budget::unlimited();
    const PlanResult r = rrt.plan(s, g, budget);
    EXPECT_LE(budget.workUsed(), 1u);
    return r;
  };
  gtsp::Rng rng(12);
  const Vec3 free_a = freePoint(rng);
  // A point inside an obstacle and one inside unknown space, found from the ground truth.
  Vec3 occupied, unknown;
  bool have_occ = false, have_unk = false;
  for (int i = 0; i < 100000 && !(have_occ && have_unk); ++i) {
    const Aabb& b = checker_.bounds();
    const Vec3 p{b.min_m.x + rng.unit() * (b.max_m.x - b.min_m.x), b.min_m.y + rng.unit() * (b.max_m.y - b.min_m.y),
                 b.min_m.z + rng.unit() * (b.max_m.z - b.min_m.z)};
    const Occupancy o = grid_.at(voxelKeyOf(p, 0.5));
    if (o == Occupancy::kOccupied && !have_occ) occupied = p, have_occ = true;
    if (o == Occupancy::kUnknown && !have_unk) unknown = p, have_unk = true;
  }
  ASSERT_TRUE(have_occ && have_unk);
  EXPECT_EQ(run(occupied, free_a).status, PlanStatus::kStartInCollision);
  EXPECT_EQ(run(occupied, free_a).start_class, PointClass::kOccupied);
  EXPECT_EQ(run(unknown, free_a).status, PlanStatus::kStartInCollision);
  EXPECT_EQ(run(free_a, unknown).status, PlanStatus::kGoalUnknown);
  EXPECT_EQ(run(free_a, occupied).status, PlanStatus::kGoalInCollision);
  EXPECT_EQ(run(free_a, Vec3{50, 0, 2}).status, PlanStatus::kGoalOutsideBounds);  // beyond the map
  EXPECT_EQ(run(Vec3{0, 0, -3}, free_a).status, PlanStatus::kStartOutsideBounds);
  EXPECT_EQ(run(free_a, Vec3{0, std::nan(""), 1}).status, PlanStatus::kInvalidInput);
  const PlanResult same = run(free_a, free_a);
  EXPECT_EQ(same.status, PlanStatus::kStartEqualsGoal);
  EXPECT_TRUE(hasPath(same.status));
  EXPECT_EQ(rrt.path().size(), 1u);
  EXPECT_EQ(same.cost_m, 0.0);
  CollisionChecker unprepared(checkerConfig());
  RrtStar none(plannerConfig().rrt, unprepared);
  exec::Budget budget = exec::Budget::unlimited();
  EXPECT_EQ(none.plan(free_a, free_a, budget).status, PlanStatus::kNotPrepared);
}

TEST(RrtEnclosed, UnreachableGoalEndsWithoutHanging) {
  VoxelGrid g = VoxelGrid::covering(0.5, {{-8, -8, -1}, {8, 8, 6}}, Occupancy::kFree);
  // A closed shell around the goal.
  g.fillBox({{2, 2, 0.5}, {5, 5, 4}}, Occupancy::kOccupied);
  g.fillBox({{2.6, 2.6, 1.1}, {4.4, 4.4, 3.4}}, Occupancy::kFree);
  CheckerConfig cc;
  cc.vehicle = {0.2, 0.1};
  CollisionChecker checker(cc);
  ASSERT_EQ(checker.prepare(g, {{-6, -6, 0}, {6, 6, 5}}), CheckerStatus::kOk);
  const Vec3 start{-4, -4, 2}, goal{3.5, 3.5, 2.25};
  ASSERT_TRUE(checker.pointFree(goal));
  RrtConfig c;
  c.max_nodes = 3000;
  RrtStar rrt(c, checker);
  exec::Budget work = exec::Budget::work(2000);
  EXPECT_EQ(rrt.plan(start, goal, work).status, PlanStatus::kNoPathWithinBudget);
  // Even without any budget the pool bounds the search.
  exec::Budget unlimited = exec::Budget::unlimited();
  const PlanResult r = rrt.plan(start, goal, unlimited);
  EXPECT_EQ(r.status, PlanStatus::kPoolExhausted);
  EXPECT_TRUE(r.pool_full);
  EXPECT_EQ(r.nodes, 3000);
}

// A long box tube along x, open only at x = -2, the goal deep inside it (a roofed deck reached
// through its portal): a tree grown from outside must sample inside the tube to enter it, one
// grown from the goal leaves through the opening for any sample beyond it.
struct TubeScene {
  VoxelGrid grid = VoxelGrid::covering(0.5, {{-16, -16, -2}, {16, 16, 12}}, Occupancy::kFree);
  CollisionChecker checker{[] {
    CheckerConfig c;
    c.vehicle = {0.2, 0.1};
    return c;
  }()};
  TubeScene() {
    grid.fillBox({{-16, -16, -2}, {16, 16, -0.01}}, Occupancy::kOccupied);  // ground
    grid.fillBox({{-2, -2, 0}, {13, 2, 4}}, Occupancy::kOccupied);
    grid.fillBox({{-2.5, -1.5, 0.5}, {12.5, 1.5, 3.5}}, Occupancy::kFree);  // the bore, open at x = -2
  }
};

TEST(RrtTube, TheTreeFromTheGoalFindsTheWayOutOfADeepTube) {
  TubeScene scene;
  ASSERT_EQ(scene.checker.prepare(scene.grid, {{-14, -14, 0.5}, {14, 14, 10}}), CheckerStatus::kOk);
  const Vec3 start{-10, -9, 3}, goal{11, 0, 2};
  ASSERT_TRUE(scene.checker.pointFree(start));
  ASSERT_TRUE(scene.checker.pointFree(goal));
  int one_tree = 0, two_trees = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    PlannerConfig on = plannerConfig(seed);
    on.rrt.max_nodes = 4000;
    on.reverse_search_fraction = 1.0 / 3.0;  // the mission's, for rrt_reverse_ratio 0.5
    PlannerConfig off = on;
    off.reverse_search_fraction = 0.0;
    PointToPointPlanner without(off, scene.checker);
    exec::Budget b1 = exec::Budget::work(6000);
    const PlannerResult r1 = without.plan(start, goal, b1);
    EXPECT_FALSE(r1.reversed);
    if (hasPath(r1.status)) ++one_tree;

    PointToPointPlanner with(on, scene.checker);
    exec::Budget b2 = exec::Budget::work(6000);
    const PlannerResult r2 = with.plan(start, goal, b2);
    if (!hasPath(r2.status)) continue;
    ++two_trees;
    EXPECT_TRUE(r2.reversed);
    const auto path = with.path();
    ASSERT_GE(path.size(), 2u);
    EXPECT_EQ(path.front(), start);  // flown from the start, though searched from the goal
    EXPECT_EQ(path.back(), goal);
    for (std::size_t i = 1; i < path.size(); ++i) EXPECT_TRUE(scene.checker.segmentFree(path[i - 1], path[i]));
    EXPECT_NEAR(r2.length_m, polylineLengthM(path), 1e-9);
  }
  EXPECT_LE(one_tree, 1);
  EXPECT_GE(two_trees, 5);
  // With a clock: the second tree runs in the second part of the search's time, and the whole
  // query still ends by the deadline.
  PlannerConfig on = plannerConfig(1);
  on.rrt.max_nodes = 4000;
  on.reverse_search_fraction = 1.0 / 3.0;
  TickingClock clock;
  PointToPointPlanner timed(on, scene.checker, &clock);
  exec::Budget budget = exec::Budget::time(clock, 8000);
  const exec::TimeUs deadline = budget.deadlineUs();
  const PlannerResult r = timed.plan(start, goal, budget);
  ASSERT_TRUE(hasPath(r.status));
  EXPECT_TRUE(r.reversed);
  EXPECT_EQ(timed.path().front(), start);
  EXPECT_EQ(timed.path().back(), goal);
  EXPECT_LE(clock.now_, deadline + 2);
}

TEST(RrtPocket, ShortStepsLetATreeGrowInAPocketNarrowerThanItsRange) {
  // A closed room whose free interior leaves the vehicle's centre 2 m each way, in 28 x 28 x 10 m of
  // bounds (arch_bridge's searches from goals under the deck grew 1 to 6 nodes in 10 000
  // iterations). A tree rooted inside grows only from the few samples that fall inside the room:
  // every 4 m step towards any other hits a wall. Retried at a quarter of its length, a failed
  // step adds a node 1 m towards the sample, and the tree spreads through the room.
  VoxelGrid g = VoxelGrid::covering(0.5, {{-16, -16, -2}, {16, 16, 12}}, Occupancy::kFree);
  g.fillBox({{-16, -16, -2}, {16, 16, -0.01}}, Occupancy::kOccupied);
  g.fillBox({{-2, -2, 0}, {2, 2, 4}}, Occupancy::kOccupied);
  g.fillBox({{-1.5, -1.5, 0.5}, {1.5, 1.5, 3.5}}, Occupancy::kFree);
  CheckerConfig cc;
  cc.vehicle = {0.3, 0.2};
  CollisionChecker checker(cc);
  ASSERT_EQ(checker.prepare(g, {{-14, -14, 0.5}, {14, 14, 10}}), CheckerStatus::kOk);
  const Vec3 inside{-0.5, 0.5, 1.5}, outside{-10, 9, 5};
  ASSERT_TRUE(checker.pointFree(inside));
  RrtConfig c;
  c.range_m = 4.0;
  c.max_nodes = 4000;
  RrtStar plain(c, checker);
  exec::Budget b1 = exec::Budget::work(3000);
  const PlanResult r1 = plain.plan(inside, outside, b1);
  EXPECT_EQ(r1.status, PlanStatus::kNoPathWithinBudget);
  c.short_step_fraction = 0.25;
  RrtStar stepping(c, checker);
  exec::Budget b2 = exec::Budget::work(3000);
  const PlanResult r2 = stepping.plan(inside, outside, b2);
  EXPECT_EQ(r2.status, PlanStatus::kNoPathWithinBudget);  // closed: no way out either way
  EXPECT_LT(r1.nodes, 12);                // 7 here
  EXPECT_GE(r2.nodes, 2 * r1.nodes + 4);  // 21 here
}

TEST_F(RrtScene, AnOrdinaryLegIsSearchedFromTheStartOnly) {
  // The search from the goal's share is on top: a leg the start's tree solves comes out exactly as
  // it would from one tree on the rest of the budget, and the share is not spent.
  gtsp::Rng rng(21);
  PlannerConfig c = plannerConfig();
  c.rrt.try_direct = false;
  PlannerConfig one = c;
  c.reverse_search_fraction = 1.0 / 3.0;
  PointToPointPlanner planner(c, checker_);
  PointToPointPlanner single(one, checker_);
  int solved = 0;
  for (int i = 0; i < 10; ++i) {
    const Vec3 s = freePoint(rng), g = freePoint(rng);
    exec::Budget budget = exec::Budget::work(30000);
    const PlannerResult r = planner.plan(s, g, budget);
    exec::Budget budget_one = exec::Budget::work(20000);
    const PlannerResult r1 = single.plan(s, g, budget_one);
    ASSERT_EQ(r.status, r1.status);
    if (!hasPath(r.status)) continue;
    ++solved;
    EXPECT_FALSE(r.reversed);
    EXPECT_EQ(budget.workUsed(), budget_one.workUsed());
    ASSERT_EQ(planner.path().size(), single.path().size());
    for (std::size_t k = 0; k < planner.path().size(); ++k) EXPECT_EQ(planner.path()[k], single.path()[k]);
    EXPECT_EQ(planner.path().front(), s);
    EXPECT_EQ(planner.path().back(), g);
  }
  EXPECT_GE(solved, 8);
}

TEST_F(RrtScene, PlanningDoesNotAllocate) {
  gtsp::Rng rng(13);
  PointToPointPlanner planner(plannerConfig(), checker_);
  const Vec3 s = freePoint(rng), g = freePoint(rng);
  exec::Budget warm = exec::Budget::work(1000);
  planner.plan(s, g, warm);
  const std::uint64_t before = exec::allocationCount();
  exec::Budget budget = exec::Budget::work(20000);
  const PlannerResult r = planner.plan(s, g, budget);
  EXPECT_EQ(exec::allocationCount(), before);
  EXPECT_TRUE(hasPath(r.status));
  EXPECT_GT(r.rrt.nodes, 100);
}

TEST_F(RrtScene, MoreWorkNeverCostsMoreAndResumeContinues) {
  gtsp::Rng rng(14);
  RrtConfig c = plannerConfig().rrt;
  c.try_direct = false;
  RrtStar rrt(c, checker_);
  Vec3 s, g;
  do {
    s = freePoint(rng), g = freePoint(rng);
  } while (distance(s, g) < 12.0);
  double previous = 1e30;
  for (const std::uint64_t units : {4000u, 8000u, 16000u, 32000u}) {
    exec::Budget budget = exec::Budget::work(units);
    const PlanResult r = rrt.plan(s, g, budget);
    if (!hasPath(r.status)) continue;
    EXPECT_LE(r.cost_m, previous + 1e-9);
    previous = r.cost_m;
  }
  exec::Budget more = exec::Budget::work(20000);
  const PlanResult resumed = rrt.resume(more);
  ASSERT_TRUE(hasPath(resumed.status));
  EXPECT_LE(resumed.cost_m, previous + 1e-9);
}

TEST(RrtEmpty, ConvergesTowardsTheStraightLine) {
  VoxelGrid g = VoxelGrid::covering(0.5, {{-12, -12, -2}, {12, 12, 8}}, Occupancy::kFree);
  CheckerConfig cc;
  CollisionChecker checker(cc);
  ASSERT_EQ(checker.prepare(g, {{-10, -10, 0}, {10, 10, 6}}), CheckerStatus::kOk);
  RrtConfig c;
  c.try_direct = false;  // make it search
  c.range_m = 3.0;
  RrtStar rrt(c, checker);
  const Vec3 s{-8, -8, 1}, goal{8, 8, 5};
  exec::Budget budget = exec::Budget::work(60000);
  const PlanResult r = rrt.plan(s, goal, budget);
  ASSERT_EQ(r.status, PlanStatus::kSolved);
  EXPECT_LE(r.cost_m, 1.03 * distance(s, goal));
  EXPECT_LT(r.cost_m, r.first_solution_cost_m + 1e-9);
  c.try_direct = true;
  RrtStar direct(c, checker);
  exec::Budget b2 = exec::Budget::work(10);
  const PlanResult d = direct.plan(s, goal, b2);
  EXPECT_TRUE(d.direct);
  EXPECT_DOUBLE_EQ(d.cost_m, distance(s, goal));
  EXPECT_EQ(direct.path().size(), 2u);
}

}  // namespace
}  // namespace gatsbi::motion
