#include "core/motion/lazy_edges.hpp"

#include <gtest/gtest.h>

#include "core/exec/alloc_hooks.hpp"
#include "core/gtsp/instance.hpp"
#include "core/gtsp/solver.hpp"
#include "core/motion/collision_checker.hpp"
#include "core/motion/planner.hpp"

namespace gatsbi::motion {
namespace {

// Start S between A (3 m east, behind a long wall) and B (4 m west, in the open). By Euclidean
// costs the tour S -> A -> B (3 + 7) beats S -> B -> A (4 + 7); the wall makes S -> A ~14 m.
struct WallScene {
  WallScene() : grid(VoxelGrid::covering(0.5, {{-10, -10, -2}, {10, 10, 6}}, Occupancy::kFree)), checker(config()) {
    grid.fillBox({{-10, -10, -2}, {10, 10, -0.01}}, Occupancy::kOccupied);
    grid.fillBox({{1.5, -6, -2}, {1.99, 6, 6}}, Occupancy::kOccupied);
  }
  static CheckerConfig config() {
    CheckerConfig c;
    c.vehicle = {0.3, 0.2};
    return c;
  }
  VoxelGrid grid;
  CollisionChecker checker;
};

struct Tour {
  explicit Tour(const gtsp::Point3& a, const gtsp::Point3& b)
      : instance(gtsp::Capacity{8, 8, 0}), solver(gtsp::SolverConfig{gtsp::Capacity{8, 8, 0}}) {
    // Viewpoint clusters first: the start vertex takes the next free cluster id.
    EXPECT_EQ(instance.addVertex(0, a, &va), gtsp::Status::kOk);
    EXPECT_EQ(instance.addVertex(1, b, &vb), gtsp::Status::kOk);
    EXPECT_EQ(instance.addStartVertex({0, 0, 2}, &s), gtsp::Status::kOk);
    instance.makeOpenPathFromStart();
    EXPECT_EQ(solver.load(instance), gtsp::Status::kOk);
    exec::Budget budget = exec::Budget::work(20000);
    solver.solve(budget);
  }
  gtsp::Instance instance;
  gtsp::Solver solver;
  gtsp::VertexId s = 0, va = 0, vb = 0;
};

PlannerConfig plannerConfig() {
  PlannerConfig c;
  c.rrt.max_nodes = 20000;
  c.rrt.range_m = 3.0;
  c.leg_work_cap = 40000;
  return c;
}

TEST(LazyEdges, WallMakesTheEdgeUpdatedAndTheTourChange) {
  WallScene scene;
  ASSERT_EQ(scene.checker.prepare(scene.grid, {{-8, -8, 0.5}, {8, 8, 4}}), CheckerStatus::kOk);
  Tour t({3, 0, 2}, {-4, 0, 2});
  ASSERT_EQ(t.solver.bestTour()[1], t.va);  // Euclidean costs pick A first
  PointToPointPlanner planner(plannerConfig(), scene.checker);
  LazyEdgeEvaluator lazy(LazyConfig{});
  exec::Budget budget = exec::Budget::work(1'000'000);
  const std::uint64_t allocs = exec::allocationCount();
  const LazyResult r = lazy.run(t.instance, t.solver, planner, budget);
  EXPECT_EQ(exec::allocationCount(), allocs);
  ASSERT_EQ(r.outcome, LazyOutcome::kAccepted);
  ASSERT_EQ(r.decisions.size(), 2u);
  const LegDecision& first = r.decisions[0];
  EXPECT_EQ(first.verdict, LegVerdict::kUpdated);
  EXPECT_EQ(first.from, t.s);
  EXPECT_EQ(first.to, t.va);
  EXPECT_NEAR(first.euclidean_m, 3.0, 1e-9);
  EXPECT_GT(first.ratio, 1.25);
  EXPECT_GT(first.planned_m, 12.0);  // around the wall
  EXPECT_EQ(first.next_after, t.vb);  // the tour changed
  EXPECT_DOUBLE_EQ(t.instance.cost(t.s, t.va), first.planned_m);
  EXPECT_GT(first.tour_cost_after, first.tour_cost_before);
  const LegDecision& second = r.decisions[1];
  EXPECT_EQ(second.verdict, LegVerdict::kWithinDd);
  EXPECT_EQ(second.to, t.vb);
  EXPECT_EQ(r.to, t.vb);
  EXPECT_NEAR(r.planned_m, 4.0, 1e-6);  // the open leg is straight
  EXPECT_EQ(t.solver.bestTour()[1], t.vb);
}

TEST(LazyEdges, FreeFirstLegIsAcceptedAtOnce) {
  WallScene scene;
  ASSERT_EQ(scene.checker.prepare(scene.grid, {{-8, -8, 0.5}, {8, 8, 4}}), CheckerStatus::kOk);
  Tour t({-3, 1, 2}, {-4, -5, 2});
  PointToPointPlanner planner(plannerConfig(), scene.checker);
  LazyEdgeEvaluator lazy(LazyConfig{});
  exec::Budget budget = exec::Budget::work(1'000'000);
  const LazyResult r = lazy.run(t.instance, t.solver, planner, budget);
  ASSERT_EQ(r.outcome, LazyOutcome::kAccepted);
  ASSERT_EQ(r.decisions.size(), 1u);
  EXPECT_EQ(r.decisions[0].verdict, LegVerdict::kWithinDd);
  EXPECT_NEAR(r.decisions[0].ratio, 1.0, 1e-9);
}

TEST(LazyEdges, UnreachableViewpointIsReturnedForBlacklisting) {
  WallScene scene;
  // Box A in: a closed shell of walls around it.
  scene.grid.fillBox({{2.5, -1.5, 0.01}, {5.5, 1.5, 3.99}}, Occupancy::kOccupied);
  scene.grid.fillBox({{3.01, -0.99, 1.01}, {4.99, 0.99, 2.99}}, Occupancy::kFree);
  ASSERT_EQ(scene.checker.prepare(scene.grid, {{-8, -8, 0.5}, {8, 8, 4}}), CheckerStatus::kOk);
  ASSERT_TRUE(scene.checker.pointFree({4, 0, 2}));
  Tour t({4, 0, 2}, {-4, 0, 2});
  ASSERT_EQ(t.solver.bestTour()[1], t.va);
  PlannerConfig pc = plannerConfig();
  pc.leg_work_cap = 5000;
  PointToPointPlanner planner(pc, scene.checker);
  LazyEdgeEvaluator lazy(LazyConfig{});
  exec::Budget budget = exec::Budget::work(1'000'000);
  const LazyResult r = lazy.run(t.instance, t.solver, planner, budget);
  EXPECT_EQ(r.outcome, LazyOutcome::kBlacklist);
  EXPECT_EQ(r.blacklisted, t.va);
  ASSERT_EQ(r.decisions.size(), 1u);
  EXPECT_EQ(r.decisions[0].verdict, LegVerdict::kNoPath);
  EXPECT_EQ(r.decisions[0].plan_status, PlanStatus::kNoPathWithinBudget);
  EXPECT_LE(budget.workUsed(), 5000u + 100u);

  // A viewpoint in unknown space is returned at once, with the planner's reason.
  WallScene unknown_scene;
  unknown_scene.grid.fillBox({{-5, -1, 1}, {-3, 1, 3}}, Occupancy::kUnknown);
  ASSERT_EQ(unknown_scene.checker.prepare(unknown_scene.grid, {{-8, -8, 0.5}, {8, 8, 4}}), CheckerStatus::kOk);
  Tour u({-4, 0, 2}, {-6, 4, 2});
  PointToPointPlanner p2(plannerConfig(), unknown_scene.checker);
  exec::Budget b2 = exec::Budget::work(1'000'000);
  const LazyResult r2 = lazy.run(u.instance, u.solver, p2, b2);
  EXPECT_EQ(r2.outcome, LazyOutcome::kBlacklist);
  EXPECT_EQ(r2.blacklisted, u.va);
  EXPECT_EQ(r2.decisions[0].plan_status, PlanStatus::kGoalUnknown);
}

TEST(LazyEdges, SharedBudgetRunningOutIsNotABlacklist) {
  WallScene scene;
  ASSERT_EQ(scene.checker.prepare(scene.grid, {{-8, -8, 0.5}, {8, 8, 4}}), CheckerStatus::kOk);
  Tour t({3, 0, 2}, {-4, 0, 2});
  PointToPointPlanner planner(plannerConfig(), scene.checker);
  LazyEdgeEvaluator lazy(LazyConfig{});
  exec::Budget budget = exec::Budget::work(30);
  const LazyResult r = lazy.run(t.instance, t.solver, planner, budget);
  EXPECT_EQ(r.outcome, LazyOutcome::kBudgetExhausted);
  EXPECT_EQ(r.blacklisted, gtsp::kNoVertex);
}

}  // namespace
}  // namespace gatsbi::motion
