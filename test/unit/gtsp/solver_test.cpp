#include "core/gtsp/solver.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "core/exec/budget.hpp"
#include "core/exec/clock.hpp"
#include "core/gtsp/gtsplib.hpp"
#include "core/gtsp/rng.hpp"
#include "test/unit/gtsp/test_util.hpp"

namespace gatsbi::gtsp {
namespace {

class SteadyClock final : public exec::Clock {
 public:
  exec::TimeUs nowUs() const override {
    return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  void waitUntilUs(exec::TimeUs) override {}
};

Capacity cap(int n, int m) {
  Capacity c;
  c.max_vertices = n;
  c.max_clusters = m;
  return c;
}

SolverConfig config(int n, int m, std::uint64_t seed = 1) {
  SolverConfig c;
  c.capacity = cap(n, m);
  c.seed = seed;
  return c;
}

// Loads a GTSP-LIB file into an instance sized for it.
struct Library {
  explicit Library(const std::string& name, int n = 256, int m = 64) : instance(cap(n, m)) {
    GtspLibProblem p;
    ok = parseGtspLib(test::readText(test::gtsplibDir() + "/" + name + ".gtsp"), p) == Status::kOk &&
         buildInstance(p, instance) == Status::kOk;
    for (const auto& row : test::readBestKnown()) {
      if (row.name == name) best_known = row.best;
    }
  }
  Instance instance;
  bool ok = false;
  double best_known = 0.0;
};

// Random points in a box, clusters of random size, Euclidean costs (the onboard reduction).
void randomEuclidean(Instance& inst, int clusters, int max_per_cluster, std::uint64_t seed) {
  Rng rng(seed);
  inst.reset(ClusterModel::kPartition);
  for (int c = 0; c < clusters; ++c) {
    const double cx = rng.unit() * 100.0, cy = rng.unit() * 100.0, cz = rng.unit() * 20.0;
    const int k = 1 + rng.below(max_per_cluster);
    for (int i = 0; i < k; ++i) {
      ASSERT_EQ(inst.addVertex(c, Point3{cx + rng.unit() * 6.0, cy + rng.unit() * 6.0, cz + rng.unit() * 3.0}), Status::kOk);
    }
  }
}

TEST(GtspSolver, SmallLibraryInstancesReachTheBestKnownOnAWorkBudget) {
  // One of each edge weight rule and layout: GEO, FULL_MATRIX (asymmetric), LOWER_DIAG_ROW,
  // UPPER_ROW, ATT, EUC_2D, UPPER_DIAG_ROW.
  for (const char* name : {"3burma14", "4br17", "5gr21", "6bayg29", "10att48", "11berlin52", "13ftv64", "20kroA100", "35si175"}) {
    Library lib(name);
    ASSERT_TRUE(lib.ok) << name;
    Solver solver(config(256, 64));
    ASSERT_EQ(solver.load(lib.instance), Status::kOk) << name;
    exec::Budget budget = exec::Budget::work(3'000'000);
    const SolveResult r = solver.solve(budget);
    ASSERT_EQ(r.status, Status::kOk) << name;
    EXPECT_EQ(lib.instance.checkTour(r.tour), Status::kOk) << name;
    EXPECT_EQ(lib.instance.tourCost(r.tour), r.cost) << name;
    EXPECT_EQ(r.cost, lib.best_known) << name;
  }
}

TEST(GtspSolver, RestartsLeaveTheDeepBasinOf35ftv170) {
  // Without restarts about half the seeds stayed at 1247 (3.5 % above 1205) for any budget; a
  // fresh construction after 20 m iterations without a new best finds the best known for all.
  Library lib("35ftv170", 256, 64);
  ASSERT_TRUE(lib.ok);
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    Solver solver(config(256, 64, seed));
    ASSERT_EQ(solver.load(lib.instance), Status::kOk);
    exec::Budget budget = exec::Budget::work(60'000'000);  // ~0.12 s on an idle core
    const SolveResult r = solver.solve(budget);
    ASSERT_EQ(lib.instance.checkTour(r.tour), Status::kOk);
    EXPECT_EQ(r.cost, lib.best_known) << "seed " << seed;
  }
}

TEST(GtspSolver, NeverBelowTheBestKnownAndAlwaysFeasible) {
  // A tour shorter than the best known would mean a wrong distance rule.
  for (const auto& row : test::readBestKnown()) {
    if (row.nodes > 200) continue;
    Library lib(row.name, 256, 64);
    ASSERT_TRUE(lib.ok) << row.name;
    Solver solver(config(256, 64));
    ASSERT_EQ(solver.load(lib.instance), Status::kOk) << row.name;
    exec::Budget budget = exec::Budget::work(100'000);
    const SolveResult r = solver.solve(budget);
    EXPECT_EQ(lib.instance.checkTour(r.tour), Status::kOk) << row.name;
    EXPECT_GE(r.cost, row.best) << row.name;
  }
}

TEST(GtspSolver, SameSeedAndWorkBudgetGiveTheSameTour) {
  Library lib("40kroa200");
  ASSERT_TRUE(lib.ok);
  std::vector<VertexId> first;
  for (int run = 0; run < 2; ++run) {
    Solver solver(config(256, 64, 7));
    ASSERT_EQ(solver.load(lib.instance), Status::kOk);
    exec::Budget budget = exec::Budget::work(400'000);
    const SolveResult r = solver.solve(budget);
    EXPECT_GE(budget.workUsed(), 400'000u);
    EXPECT_LT(budget.workUsed(), 500'000u);
    if (run == 0) {
      first.assign(r.tour.begin(), r.tour.end());
    } else {
      EXPECT_EQ(std::vector<VertexId>(r.tour.begin(), r.tour.end()), first);
    }
  }
  // A different seed explores differently (the tour may or may not differ; it stays feasible).
  Solver other(config(256, 64, 8));
  ASSERT_EQ(other.load(lib.instance), Status::kOk);
  exec::Budget budget = exec::Budget::work(400'000);
  EXPECT_EQ(lib.instance.checkTour(other.solve(budget).tour), Status::kOk);
}

TEST(GtspSolver, AnnealingScheduleIsPartOfTheWorkBudgetAndOptional) {
  // The temperature follows the fraction of the work budget used, so a work budget still gives
  // the same tour bit for bit; a constant temperature (end fraction 1) is a different search
  // and both stay feasible and no worse than the first tour.
  Library lib("89pcb442", 512, 128);
  ASSERT_TRUE(lib.ok);
  Cost first_cost = kInfiniteCost;
  std::vector<VertexId> tours[3];
  const double ends[3] = {0.01, 0.01, 1.0};
  for (int run = 0; run < 3; ++run) {
    SolverConfig c = config(512, 128, 3);
    c.accept_temperature_end = ends[run];
    Solver solver(c);
    ASSERT_EQ(solver.load(lib.instance), Status::kOk);
    exec::Budget zero = exec::Budget::work(0);
    first_cost = solver.solve(zero).cost;
    exec::Budget budget = exec::Budget::work(3'000'000);
    const SolveResult r = solver.solve(budget);
    ASSERT_EQ(lib.instance.checkTour(r.tour), Status::kOk);
    EXPECT_LE(r.cost, first_cost);
    EXPECT_GE(r.cost, lib.best_known);
    tours[run].assign(r.tour.begin(), r.tour.end());
  }
  EXPECT_EQ(tours[0], tours[1]);
}

TEST(GtspSolver, TimeBudgetIsRespected) {
  Library lib("89pcb442", 512, 128);
  ASSERT_TRUE(lib.ok);
  Solver solver(config(512, 128));
  ASSERT_EQ(solver.load(lib.instance), Status::kOk);
  SteadyClock clock;
  const exec::TimeUs t0 = clock.nowUs();
  exec::Budget budget = exec::Budget::time(clock, 100'000);
  const SolveResult r = solver.solve(budget);
  const exec::TimeUs elapsed = clock.nowUs() - t0;
  EXPECT_EQ(r.status, Status::kOk);
  EXPECT_GE(elapsed, 100'000);
  EXPECT_LT(elapsed, 100'000 + 400'000);  // generous: the machine may be busy
  EXPECT_GT(r.iterations, 0u);
}

TEST(GtspSolver, WarmStartNeverReturnsWorseThanItsSeedTour) {
  Instance inst(cap(400, 80));
  randomEuclidean(inst, 60, 5, 3);
  Solver seeder(config(400, 80, 1));
  ASSERT_EQ(seeder.load(inst), Status::kOk);
  exec::Budget short_budget = exec::Budget::work(20'000);
  const SolveResult seeded = seeder.solve(short_budget);
  const std::vector<VertexId> seed_tour(seeded.tour.begin(), seeded.tour.end());
  const double seed_cost = inst.tourCost(seed_tour);
  for (std::uint64_t work : {0ull, 1ull, 500ull, 5'000ull, 200'000ull}) {
    Solver solver(config(400, 80, 99));
    ASSERT_EQ(solver.load(inst), Status::kOk);
    ASSERT_EQ(solver.warmStart(seed_tour), Status::kOk);
    exec::Budget budget = exec::Budget::work(work);
    const SolveResult r = solver.solve(budget);
    EXPECT_EQ(inst.checkTour(r.tour), Status::kOk);
    EXPECT_LE(inst.tourCost(r.tour), seed_cost * (1.0 + 1e-12)) << work;
  }
  // An infeasible seed is refused.
  Solver solver(config(400, 80));
  ASSERT_EQ(solver.load(inst), Status::kOk);
  std::vector<VertexId> bad = seed_tour;
  bad.pop_back();
  EXPECT_EQ(solver.warmStart(bad), Status::kInvalidTour);
  bad.push_back(bad.front());
  EXPECT_EQ(solver.warmStart(bad), Status::kInvalidTour);
}

TEST(GtspSolver, ResumesAcrossCallsAndNeverGetsWorse) {
  Library lib("40d198");
  ASSERT_TRUE(lib.ok);
  Solver solver(config(256, 64));
  ASSERT_EQ(solver.load(lib.instance), Status::kOk);
  double last = kInfiniteCost;
  for (int slice = 0; slice < 5; ++slice) {
    exec::Budget budget = exec::Budget::work(50'000);
    const SolveResult r = solver.solve(budget);
    EXPECT_LE(r.cost, last);
    last = r.cost;
  }
}

TEST(GtspSolver, StartVertexLeadsTheTour) {
  Instance inst(cap(200, 50));
  randomEuclidean(inst, 30, 4, 5);
  VertexId start = kNoVertex;
  ASSERT_EQ(inst.addStartVertex(Point3{50, 50, 0}, &start), Status::kOk);
  Solver solver(config(200, 50));
  ASSERT_EQ(solver.load(inst), Status::kOk);
  exec::Budget budget = exec::Budget::work(50'000);
  const SolveResult r = solver.solve(budget);
  ASSERT_EQ(r.tour.size(), 31u);
  EXPECT_EQ(r.tour[0], start);
  EXPECT_EQ(inst.checkTour(r.tour), Status::kOk);
}

TEST(GtspSolver, LazyEdgeUpdatesReprice) {
  Instance inst(cap(200, 50));
  randomEuclidean(inst, 25, 3, 11);
  VertexId start = kNoVertex;
  ASSERT_EQ(inst.addStartVertex(Point3{0, 0, 0}, &start), Status::kOk);
  Solver solver(config(200, 50));
  ASSERT_EQ(solver.load(inst), Status::kOk);
  exec::Budget b1 = exec::Budget::work(100'000);
  SolveResult r = solver.solve(b1);
  // The first leg turns out to be blocked (RRT* finds a detour 3x as long): update, re-solve.
  for (int round = 0; round < 3; ++round) {
    const VertexId a = r.tour[0], b = r.tour[1];
    const double detour = inst.cost(a, b) * 3.0;
    ASSERT_EQ(inst.setCost(a, b, detour), Status::kOk);
    ASSERT_EQ(solver.updateCost(a, b, detour), Status::kOk);
    EXPECT_NEAR(solver.bestCost(), inst.tourCost(r.tour), 1e-9);
    exec::Budget b2 = exec::Budget::work(100'000);
    r = solver.solve(b2);
    EXPECT_EQ(inst.checkTour(r.tour), Status::kOk);
    EXPECT_NEAR(r.cost, inst.tourCost(r.tour), 1e-6);
  }
}

TEST(GtspSolver, DoesNotAllocateAfterConstruction) {
  Library lib("40kroa200");
  ASSERT_TRUE(lib.ok);
  Solver solver(config(256, 64));
  const std::uint64_t before = exec::allocationCount();
  ASSERT_EQ(solver.load(lib.instance), Status::kOk);
  exec::Budget budget = exec::Budget::work(200'000);
  const SolveResult r = solver.solve(budget);
  EXPECT_EQ(exec::allocationCount(), before);
  const std::vector<VertexId> copy(r.tour.begin(), r.tour.end());
  const std::uint64_t before_warm = exec::allocationCount();
  ASSERT_EQ(solver.warmStart(copy), Status::kOk);
  ASSERT_EQ(solver.updateCost(copy[0], copy[1], 1e6), Status::kOk);
  exec::Budget again = exec::Budget::work(50'000);
  solver.solve(again);
  EXPECT_EQ(exec::allocationCount(), before_warm);
}

TEST(GtspSolver, DegenerateInstancesGiveAReason) {
  Solver solver(config(16, 8));
  Instance inst(cap(16, 8));
  EXPECT_EQ(solver.load(inst), Status::kNoClusters);
  exec::Budget budget = exec::Budget::work(1000);
  EXPECT_EQ(solver.solve(budget).status, Status::kNotLoaded);

  // One cluster: the tour is one vertex and costs nothing.
  ASSERT_EQ(inst.addVertex(0, Point3{0, 0, 0}), Status::kOk);
  ASSERT_EQ(inst.addVertex(0, Point3{1, 0, 0}), Status::kOk);
  ASSERT_EQ(solver.load(inst), Status::kOk);
  SolveResult r = solver.solve(budget);
  EXPECT_EQ(r.status, Status::kOk);
  EXPECT_EQ(r.tour.size(), 1u);
  EXPECT_EQ(r.cost, 0.0);

  // An empty cluster.
  ASSERT_EQ(inst.setClusterCount(3), Status::kOk);
  ASSERT_EQ(inst.addVertex(2, Point3{2, 0, 0}), Status::kOk);
  EXPECT_EQ(solver.load(inst), Status::kEmptyCluster);

  // A cluster nothing can reach.
  ASSERT_EQ(inst.addVertex(1, Point3{3, 0, 0}), Status::kOk);
  ASSERT_EQ(solver.load(inst), Status::kOk);
  for (VertexId u = 0; u < inst.vertexCount(); ++u) {
    if (u != 3) {
      ASSERT_EQ(inst.setCost(u, 3, kInfiniteCost), Status::kOk);
    }
  }
  EXPECT_EQ(solver.load(inst), Status::kUnreachableCluster);

  // Every cluster reachable, yet no finite tour: A<->B and A<->C only.
  Instance tri(cap(3, 3));
  ASSERT_EQ(tri.addVertex(0, Point3{0, 0, 0}), Status::kOk);
  ASSERT_EQ(tri.addVertex(1, Point3{1, 0, 0}), Status::kOk);
  ASSERT_EQ(tri.addVertex(2, Point3{0, 1, 0}), Status::kOk);
  ASSERT_EQ(tri.setSymmetricCost(1, 2, kInfiniteCost), Status::kOk);
  Solver small(config(3, 3));
  ASSERT_EQ(small.load(tri), Status::kOk);
  exec::Budget b = exec::Budget::work(5000);
  r = small.solve(b);
  EXPECT_EQ(r.status, Status::kNoFiniteTour);
  EXPECT_EQ(r.cost, kInfiniteCost);
  EXPECT_EQ(tri.checkTour(r.tour), Status::kOk);

  // Larger than the solver was built for.
  Instance big(cap(32, 32));
  randomEuclidean(big, 20, 1, 1);
  EXPECT_EQ(solver.load(big), Status::kCapacityExceeded);
  // The covering model is CoverSolver's.
  Instance cover(cap(4, 4));
  cover.reset(ClusterModel::kCovering);
  EXPECT_EQ(solver.load(cover), Status::kWrongModel);
}

TEST(GtspSolver, AsymmetricLibraryInstance) {
  Library lib("35ftv170", 256, 64);
  ASSERT_TRUE(lib.ok);
  Solver solver(config(256, 64));
  ASSERT_EQ(solver.load(lib.instance), Status::kOk);
  exec::Budget budget = exec::Budget::work(1'000'000);
  const SolveResult r = solver.solve(budget);
  EXPECT_EQ(lib.instance.checkTour(r.tour), Status::kOk);
  EXPECT_LE(r.cost, lib.best_known * 1.02);
}

}  // namespace
}  // namespace gatsbi::gtsp
