#include "core/gtsp/cover_solver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>
#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "core/exec/budget.hpp"
#include "core/gtsp/rng.hpp"
#include "core/gtsp/solver.hpp"

namespace gatsbi::gtsp {
namespace {

Capacity cap(int n, int m, int memberships = 0) {
  Capacity c;
  c.max_vertices = n;
  c.max_clusters = m;
  c.max_memberships = memberships;
  return c;
}

SolverConfig config(const Capacity& c, std::uint64_t seed = 1) {
  SolverConfig s;
  s.capacity = c;
  s.seed = seed;
  return s;
}

// An inspection-like scene: voxels (clusters) and viewpoints that see the voxels within range.
struct Scene {
  std::vector<Point3> voxels;
  std::vector<Point3> views;
  std::vector<std::vector<ClusterId>> sees;
};

Scene makeScene(int voxels, int views, double range_m, std::uint64_t seed) {
  Rng rng(seed);
  Scene s;
  for (int i = 0; i < voxels; ++i) s.voxels.push_back({rng.unit() * 100, rng.unit() * 100, rng.unit() * 10});
  for (int i = 0; i < views + voxels; ++i) {
    // The last `voxels` viewpoints sit next to one voxel each, so every voxel is seen.
    Point3 p = i < views ? Point3{rng.unit() * 100, rng.unit() * 100, rng.unit() * 10}
                         : Point3{s.voxels[i - views].x_m + 1, s.voxels[i - views].y_m, s.voxels[i - views].z_m};
    std::vector<ClusterId> seen;
    for (int v = 0; v < voxels; ++v) {
      const double dx = p.x_m - s.voxels[v].x_m, dy = p.y_m - s.voxels[v].y_m, dz = p.z_m - s.voxels[v].z_m;
      if (std::sqrt(dx * dx + dy * dy + dz * dz) <= range_m) seen.push_back(v);
    }
    if (seen.empty()) continue;
    s.views.push_back(p);
    s.sees.push_back(seen);
  }
  return s;
}

void buildCovering(const Scene& s, Instance& inst) {
  inst.reset(ClusterModel::kCovering);
  for (std::size_t i = 0; i < s.views.size(); ++i) ASSERT_EQ(inst.addCoveringVertex(s.sees[i], s.views[i]), Status::kOk);
}

// The mission planner's shape: the scene's covering instance, a start vertex at (50, 50, 5), a
// cost per visit, an open path from the start. Returns the start vertex.
VertexId buildOpenPath(const Scene& s, Instance& inst, double visit_m) {
  buildCovering(s, inst);
  VertexId start = kNoVertex;
  EXPECT_EQ(inst.addStartVertex(Point3{50, 50, 5}, &start), Status::kOk);
  EXPECT_EQ(inst.addVisitCost(visit_m), Status::kOk);
  EXPECT_EQ(inst.makeOpenPathFromStart(), Status::kOk);
  return start;
}

void buildPartition(const Scene& s, Instance& inst) {
  inst.reset(ClusterModel::kPartition);
  for (std::size_t i = 0; i < s.views.size(); ++i) {
    for (ClusterId c : s.sees[i]) ASSERT_EQ(inst.addVertex(c, s.views[i]), Status::kOk);
  }
}

TEST(GtspCoverSolver, ToursCoverEveryClusterAndBeatThePartitionReduction) {
  const Scene scene = makeScene(60, 150, 15.0, 4);
  Instance covering(cap(400, 64, 8000));
  buildCovering(scene, covering);
  ASSERT_EQ(covering.validate(), Status::kOk);
  CoverSolver cover(config(cap(400, 64, 8000)));
  ASSERT_EQ(cover.load(covering), Status::kOk);
  exec::Budget b1 = exec::Budget::work(2'000'000);
  const SolveResult rc = cover.solve(b1);
  ASSERT_EQ(rc.status, Status::kOk);
  EXPECT_EQ(covering.checkTour(rc.tour), Status::kOk);
  EXPECT_NEAR(rc.cost, covering.tourCost(rc.tour), 1e-6);

  Instance partition(cap(4000, 64));
  buildPartition(scene, partition);
  Solver solver(config(cap(4000, 64)));
  ASSERT_EQ(solver.load(partition), Status::kOk);
  exec::Budget b2 = exec::Budget::work(2'000'000);
  const SolveResult rp = solver.solve(b2);
  ASSERT_EQ(rp.status, Status::kOk);
  EXPECT_LT(rc.tour.size(), rp.tour.size());
  EXPECT_LE(rc.cost, rp.cost);
}

TEST(GtspCoverSolver, DeterministicWarmStartableAndAllocationFree) {
  const Scene scene = makeScene(40, 100, 15.0, 9);
  Instance inst(cap(200, 64, 4000));
  buildCovering(scene, inst);
  std::vector<VertexId> first;
  for (int run = 0; run < 2; ++run) {
    CoverSolver solver(config(cap(200, 64, 4000), 5));
    ASSERT_EQ(solver.load(inst), Status::kOk);
    exec::Budget budget = exec::Budget::work(300'000);
    const SolveResult r = solver.solve(budget);
    if (run == 0) {
      first.assign(r.tour.begin(), r.tour.end());
    } else {
      EXPECT_EQ(std::vector<VertexId>(r.tour.begin(), r.tour.end()), first);
    }
  }
  const double seed_cost = inst.tourCost(first);
  CoverSolver solver(config(cap(200, 64, 4000), 77));
  const std::uint64_t before = exec::allocationCount();
  ASSERT_EQ(solver.load(inst), Status::kOk);
  ASSERT_EQ(solver.warmStart(first), Status::kOk);
  for (std::uint64_t work : {0ull, 100ull, 20'000ull}) {
    exec::Budget budget = exec::Budget::work(work);
    const SolveResult r = solver.solve(budget);
    EXPECT_LE(inst.tourCost(r.tour), seed_cost * (1.0 + 1e-12));
    EXPECT_EQ(inst.checkTour(r.tour), Status::kOk);
  }
  EXPECT_EQ(exec::allocationCount(), before);
}

TEST(GtspCoverSolver, PartialWarmStartKeepsTheOrderAndRepairsTheRest) {
  // The receding horizon's warm start: what is left of the previous tour, in its order, then
  // repaired to cover the clusters it does not.
  const Scene scene = makeScene(40, 100, 15.0, 11);
  Instance inst(cap(256, 64, 4000));
  const VertexId start = buildOpenPath(scene, inst, 0.0);
  CoverSolver solver(config(cap(256, 64, 4000), 3));
  const VertexId order[] = {7, 3, 7, -1, 90, start, 12, 1000};  // a repeat, out of range, the start
  EXPECT_EQ(solver.warmStartPartial(order), Status::kNotLoaded);
  ASSERT_EQ(solver.load(inst), Status::kOk);
  const std::uint64_t before = exec::allocationCount();
  ASSERT_EQ(solver.warmStartPartial(order), Status::kOk);
  EXPECT_EQ(exec::allocationCount(), before);
  ASSERT_TRUE(solver.hasTour());
  const std::vector<VertexId> tour(solver.bestTour().begin(), solver.bestTour().end());
  EXPECT_EQ(inst.checkTour(tour), Status::kOk);
  EXPECT_NEAR(solver.bestCost(), inst.tourCost(tour), 1e-6);
  ASSERT_EQ(tour.front(), start);
  // 7, 3, 90, 12 in that order, each once (repairs may sit between them).
  std::vector<VertexId> kept;
  for (const VertexId v : tour) {
    if (v == 7 || v == 3 || v == 90 || v == 12) kept.push_back(v);
  }
  EXPECT_EQ(kept, (std::vector<VertexId>{7, 3, 90, 12}));
  // Solving goes on from there and never returns anything worse.
  const double seeded = solver.bestCost();
  exec::Budget budget = exec::Budget::work(50'000);
  const SolveResult r = solver.solve(budget);
  ASSERT_EQ(r.status, Status::kOk);
  EXPECT_LE(r.cost, seeded + 1e-9);
  EXPECT_EQ(inst.checkTour(r.tour), Status::kOk);
  // An empty order is a plain construction from the start.
  ASSERT_EQ(solver.load(inst), Status::kOk);
  EXPECT_EQ(solver.warmStartPartial({}), Status::kOk);
  EXPECT_EQ(inst.checkTour(solver.bestTour()), Status::kOk);
  // The partition model has no repair that keeps an order.
  Instance partition(cap(4000, 64));
  buildPartition(scene, partition);
  Solver paper(config(cap(4000, 64)));
  ASSERT_EQ(paper.load(partition), Status::kOk);
  EXPECT_EQ(paper.warmStartPartial(order), Status::kWrongModel);
}

TEST(GtspCoverSolver, AVisitCostPrefersFewerStopsThatSeeMore) {
  // Two clusters: each has a private viewpoint on the way (1 m and 2 m out), and one viewpoint a
  // little further covers both. By distance the two private stops win (open path 1 + 1 = 2 m vs
  // 2.5 m); with a 3 m cost per stop the single stop wins (2.5 + 3 vs 2 + 6).
  for (const double visit_m : {0.0, 3.0}) {
    Instance inst(cap(8, 4, 16));
    inst.reset(ClusterModel::kCovering);
    const ClusterId c0[] = {0}, c1[] = {1}, both[] = {0, 1};
    ASSERT_EQ(inst.addCoveringVertex(c0, Point3{1, 0, 0}), Status::kOk);
    ASSERT_EQ(inst.addCoveringVertex(c1, Point3{2, 0, 0}), Status::kOk);
    VertexId shared = kNoVertex, start = kNoVertex;
    ASSERT_EQ(inst.addCoveringVertex(both, Point3{0, 2.5, 0}, &shared), Status::kOk);
    ASSERT_EQ(inst.addStartVertex(Point3{0, 0, 0}, &start), Status::kOk);
    ASSERT_EQ(inst.addVisitCost(visit_m), Status::kOk);
    ASSERT_EQ(inst.makeOpenPathFromStart(), Status::kOk);
    CoverSolver solver(config(cap(8, 4, 16)));
    ASSERT_EQ(solver.load(inst), Status::kOk);
    exec::Budget budget = exec::Budget::work(100'000);
    const SolveResult r = solver.solve(budget);
    ASSERT_EQ(inst.checkTour(r.tour), Status::kOk);
    if (visit_m == 0.0) {
      EXPECT_EQ(r.tour.size(), 3u);
    } else {
      ASSERT_EQ(r.tour.size(), 2u);
      EXPECT_EQ(r.tour[1], shared);
    }
  }
}

TEST(GtspCoverSolver, CachedTourEdgesAndMirroredCostsStayTrue) {
  // The solver caches its tour's edge costs and, on an open path (mirrored but for edges into
  // the start), reads an insertion's costs from the inserted vertex's row. With the check on it
  // compares each cached value with the matrix wherever it reads one: through construction,
  // warm starts, long solves (perturbation, rejection, 2-opt), lazy edge updates that keep the
  // costs mirrored and one that does not.
  const Scene scene = makeScene(50, 120, 15.0, 21);
  Instance inst(cap(400, 64, 8000));
  buildOpenPath(scene, inst, 4.0);
  ASSERT_TRUE(inst.isSymmetricAwayFromStart());
  SolverConfig c = config(cap(400, 64, 8000), 9);
  c.cover_check_cache = true;
  CoverSolver solver(c);
  ASSERT_EQ(solver.load(inst), Status::kOk);
  std::uint64_t compared = 0;
  for (std::uint64_t work : {100'000ull, 400'000ull}) {
    exec::Budget budget = exec::Budget::work(work);
    const SolveResult r = solver.solve(budget);
    ASSERT_EQ(r.status, Status::kOk);
    EXPECT_EQ(inst.checkTour(r.tour), Status::kOk);
    EXPECT_NEAR(r.cost, inst.tourCost(r.tour), 1e-6);
    EXPECT_EQ(solver.cacheChecks().wrong, 0u);
    EXPECT_GT(solver.cacheChecks().compared, compared);
    compared = solver.cacheChecks().compared;
  }
  // Lazy updates: a tour edge made longer both ways (still mirrored), then one direction only.
  const std::vector<VertexId> tour(solver.bestTour().begin(), solver.bestTour().end());
  ASSERT_GE(tour.size(), 4u);
  const VertexId a = tour[1], b = tour[2], e = tour[3];
  for (const auto& [from, to, cost] : {std::tuple{a, b, inst.cost(a, b) + 30.0}, std::tuple{b, a, inst.cost(a, b) + 30.0},
                                       std::tuple{b, e, inst.cost(b, e) + 50.0}}) {
    ASSERT_EQ(inst.setCost(from, to, cost), Status::kOk);
    ASSERT_EQ(solver.updateCost(from, to, cost), Status::kOk);
    exec::Budget budget = exec::Budget::work(200'000);
    const SolveResult r = solver.solve(budget);
    EXPECT_EQ(inst.checkTour(r.tour), Status::kOk);
    EXPECT_NEAR(r.cost, inst.tourCost(r.tour), 1e-6);
    EXPECT_EQ(solver.cacheChecks().wrong, 0u);
  }
  EXPECT_FALSE(inst.isSymmetricAwayFromStart());
  ASSERT_EQ(solver.warmStartPartial(tour), Status::kOk);
  exec::Budget budget = exec::Budget::work(200'000);
  EXPECT_EQ(inst.checkTour(solver.solve(budget).tour), Status::kOk);
  EXPECT_EQ(solver.cacheChecks().wrong, 0u);
  EXPECT_GT(solver.cacheChecks().compared, compared);
}

TEST(GtspCoverSolver, StartVertexAndDegenerateInputs) {
  const Scene scene = makeScene(20, 40, 20.0, 2);
  Instance inst(cap(100, 32, 2000));
  buildCovering(scene, inst);
  VertexId start = kNoVertex;
  ASSERT_EQ(inst.addStartVertex(Point3{0, 0, 0}, &start), Status::kOk);
  CoverSolver solver(config(cap(100, 32, 2000)));
  ASSERT_EQ(solver.load(inst), Status::kOk);
  exec::Budget budget = exec::Budget::work(100'000);
  SolveResult r = solver.solve(budget);
  ASSERT_FALSE(r.tour.empty());
  EXPECT_EQ(r.tour[0], start);
  EXPECT_EQ(inst.checkTour(r.tour), Status::kOk);

  // One vertex that covers everything: a tour of one vertex, cost 0.
  Instance one(cap(4, 4));
  one.reset(ClusterModel::kCovering);
  const ClusterId all[] = {0, 1, 2};
  ASSERT_EQ(one.addCoveringVertex(all, Point3{0, 0, 0}), Status::kOk);
  CoverSolver small(config(cap(4, 4)));
  ASSERT_EQ(small.load(one), Status::kOk);
  exec::Budget b = exec::Budget::work(1000);
  r = small.solve(b);
  EXPECT_EQ(r.tour.size(), 1u);
  EXPECT_EQ(r.cost, 0.0);

  // An empty cluster, the wrong model, no clusters.
  Instance gap(cap(4, 4));
  gap.reset(ClusterModel::kCovering);
  ASSERT_EQ(gap.setClusterCount(3), Status::kOk);
  const ClusterId c02[] = {0, 2};
  ASSERT_EQ(gap.addCoveringVertex(c02, Point3{0, 0, 0}), Status::kOk);
  EXPECT_EQ(small.load(gap), Status::kEmptyCluster);
  Instance part(cap(4, 4));
  EXPECT_EQ(small.load(part), Status::kWrongModel);
  part.reset(ClusterModel::kCovering);
  EXPECT_EQ(small.load(part), Status::kNoClusters);
}

}  // namespace
}  // namespace gatsbi::gtsp
