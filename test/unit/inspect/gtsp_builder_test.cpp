// The two GTSP reductions on the mapped wall: feasible instances whose solved tours visit one
// vertex per cluster (paper) / cover every cluster (covering), with viewpoints that inspect what
// they claim; the covering tour is no longer than the paper's.
#include <optional>
#include <set>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "core/exec/alloc_hooks.hpp"
#include "core/gtsp/cover_solver.hpp"
#include "core/gtsp/solver.hpp"
#include "core/inspect/gtsp_builder.hpp"
#include "test/unit/inspect/planning_fixture.hpp"

namespace gatsbi::inspect {
namespace {

using gtsp::VertexId;

constexpr gtsp::Capacity kCap{600, 64, 0};

// A fresh SolverT (gtsp::Solver or gtsp::CoverSolver) loaded with the instance and given `work`
// units, or warm-started from `warm` first; its tour, checked feasible, and cost.
struct Solved {
  gtsp::Cost cost = gtsp::kInfiniteCost;
  std::vector<VertexId> tour;
};
template <class SolverT>
Solved solveFresh(const gtsp::Instance& inst, const gtsp::Capacity& cap, std::uint64_t work, std::span<const VertexId> warm = {}) {
  gtsp::SolverConfig sc;
  sc.capacity = cap;
  SolverT solver(sc);
  EXPECT_EQ(solver.load(inst), gtsp::Status::kOk);
  if (!warm.empty()) {
    EXPECT_EQ(solver.warmStart(warm), gtsp::Status::kOk);
  }
  exec::Budget budget = exec::Budget::work(work);
  const gtsp::SolveResult res = solver.solve(budget);
  EXPECT_EQ(res.status, gtsp::Status::kOk);
  EXPECT_EQ(inst.checkTour(res.tour), gtsp::Status::kOk);
  return {res.cost, std::vector<VertexId>(res.tour.begin(), res.tour.end())};
}

class Reductions : public ::testing::Test {
 protected:
  void SetUp() override {
    map_ = &test::sharedWallMap(1.0);
    cfg_ = test::wallConfig(1.0, 4);
    gen_ = std::make_unique<ViewpointGenerator>(cfg_);
    test::runToDone(*gen_, *map_);
  }
  // Checks every viewpoint of a tour inspects each face it claims, and returns the voxels covered.
  std::set<std::int32_t> checkViewpoints(const GtspBuilder& b, std::span<const VertexId> tour) {
    std::vector<Viewpoint> vps(tour.size());
    const std::size_t n = b.viewpointsOfTour(tour, vps);
    EXPECT_EQ(n + 1, tour.size());  // all but the start
    const MapOccupancy occ(*map_);
    std::set<std::int32_t> voxels;
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_GT(vps[i].pairs.size(), 0u);
      // The key names the position: a lattice point's voxel and half steps give the point back; a
      // polar sample's key finds the generator's position, which stores it.
      const std::optional<std::int32_t> pos = gen_->findPosition(vps[i].position_key);
      EXPECT_TRUE(pos && gen_->positionEnuM(*pos).isApprox(vps[i].position_enu_m));
      if (!isPolarKey(vps[i].position_key)) {
        EXPECT_TRUE(positionOf(voxelOfKey(vps[i].position_key), halfStepsOfKey(vps[i].position_key), 1.0).isApprox(vps[i].position_enu_m));
      }
      for (std::int32_t p : vps[i].pairs) {
        const FaceCandidates& f = gen_->faces()[static_cast<std::size_t>(gen_->pairs()[static_cast<std::size_t>(p)].face)];
        EXPECT_TRUE(checkFaceView(cfg_.view, 1.0, f.ref, vps[i].position_enu_m, vps[i].pose.axis_enu, occ).inspected());
        voxels.insert(f.voxel);
      }
    }
    return voxels;
  }
  const map::SemanticMap* map_ = nullptr;
  CandidateConfig cfg_;
  std::unique_ptr<ViewpointGenerator> gen_;
};

TEST_F(Reductions, PaperReductionTourVisitsOneVertexPerCluster) {
  gtsp::Instance inst(kCap);
  GtspBuilder b(kCap, cfg_);
  const std::uint64_t allocs = exec::allocationCount();
  const BuildReport r = b.build(*gen_, test::kVehicle, {Reduction::kPaper, true}, inst);
  EXPECT_EQ(exec::allocationCount(), allocs) << "build() allocated";
  ASSERT_EQ(r.status, BuildStatus::kOk);
  ASSERT_EQ(r.instance_status, gtsp::Status::kOk);
  EXPECT_EQ(inst.model(), gtsp::ClusterModel::kPartition);
  EXPECT_EQ(r.clusters, static_cast<std::int32_t>(gen_->voxels().size() - gen_->uninspectableCount()));
  EXPECT_EQ(r.deferred_voxels, 0);
  EXPECT_EQ(inst.clusterCount(), r.clusters + 1);
  EXPECT_EQ(inst.startVertex(), 0);
  // Open path: returning to the start is free.
  EXPECT_EQ(inst.cost(5, 0), 0.0);
  // Each cluster holds the distinct kept positions of its voxel, each a (position, voxel) pair.
  for (gtsp::ClusterId c = 1; c < inst.clusterCount(); ++c) {
    const std::int32_t vi = b.clusterVoxel(c);
    ASSERT_GE(vi, 0);
    EXPECT_GT(inst.clusterSize(c), 0);
    EXPECT_LE(inst.clusterSize(c), gen_->voxels()[static_cast<std::size_t>(vi)].candidates);
  }
  const Solved res = solveFresh<gtsp::Solver>(inst, kCap, 3'000'000);
  ASSERT_FALSE(res.tour.empty());
  EXPECT_EQ(res.tour[0], 0);
  EXPECT_EQ(res.tour.size(), static_cast<std::size_t>(inst.clusterCount()));
  std::set<gtsp::ClusterId> clusters;
  for (VertexId v : res.tour) clusters.insert(inst.clusterOf(v));
  EXPECT_EQ(clusters.size(), res.tour.size());
  // Each visited vertex's viewpoint inspects its cluster's voxel.
  for (VertexId v : res.tour) {
    if (v == 0) continue;
    const auto vp = b.viewpoint(v);
    ASSERT_TRUE(vp);
    ASSERT_EQ(vp->pairs.size(), 1u);
    const ViewPair& p = gen_->pairs()[static_cast<std::size_t>(vp->pairs[0])];
    EXPECT_EQ(gen_->faces()[static_cast<std::size_t>(p.face)].voxel, b.clusterVoxel(inst.clusterOf(v)));
  }
  EXPECT_EQ(checkViewpoints(b, res.tour).size(), static_cast<std::size_t>(r.clusters));
}

TEST_F(Reductions, CoveringTourCoversAllAndIsNoLongerThanThePapers) {
  gtsp::Instance paper(kCap), cover(kCap);
  GtspBuilder pb(kCap, cfg_), cb(kCap, cfg_);
  ASSERT_EQ(pb.build(*gen_, test::kVehicle, {Reduction::kPaper, true}, paper).status, BuildStatus::kOk);
  const BuildReport rc = cb.build(*gen_, test::kVehicle, {Reduction::kCovering, true}, cover);
  ASSERT_EQ(rc.status, BuildStatus::kOk);
  ASSERT_EQ(rc.instance_status, gtsp::Status::kOk);
  EXPECT_EQ(cover.model(), gtsp::ClusterModel::kCovering);
  EXPECT_EQ(cover.clusterCount(), paper.clusterCount());
  EXPECT_LT(cover.vertexCount(), paper.vertexCount());
  const Solved pr = solveFresh<gtsp::Solver>(paper, kCap, 3'000'000);
  const Solved cr = solveFresh<gtsp::CoverSolver>(cover, kCap, 3'000'000);
  ASSERT_FALSE(pr.tour.empty());
  ASSERT_FALSE(cr.tour.empty());
  EXPECT_EQ(cr.tour[0], 0);
  const std::set<std::int32_t> covered = checkViewpoints(cb, cr.tour);
  EXPECT_EQ(covered.size(), static_cast<std::size_t>(rc.clusters));
  EXPECT_LE(cr.cost, pr.cost + 1e-9) << "covering " << cr.cost << " paper " << pr.cost;

  // The guarantee: the paper tour maps to a covering tour no longer than it; warm-started, the
  // covering solver can only improve on that.
  std::vector<VertexId> mapped(static_cast<std::size_t>(cover.vertexCount()));
  const std::size_t n = cb.coveringTourFromPaper(pb, pr.tour, mapped);
  ASSERT_GT(n, 0u);
  mapped.resize(n);
  EXPECT_EQ(cover.checkTour(mapped), gtsp::Status::kOk);
  EXPECT_LE(cover.tourCost(mapped), pr.cost + 1e-9);
  EXPECT_LE(solveFresh<gtsp::CoverSolver>(cover, kCap, 1'000'000, mapped).cost, pr.cost + 1e-9);
}

TEST_F(Reductions, SmallCapacityTakesTheNearestVoxelsAndDefersTheRest) {
  constexpr gtsp::Capacity small{40, 64, 0};
  gtsp::Instance inst(small);
  GtspBuilder b(small, cfg_);
  for (const Reduction red : {Reduction::kPaper, Reduction::kCovering}) {
    const BuildReport r = b.build(*gen_, test::kVehicle, {red, false}, inst);
    ASSERT_EQ(r.status, BuildStatus::kOk);
    EXPECT_EQ(r.instance_status, gtsp::Status::kOk);
    EXPECT_GT(r.deferred_voxels, 0);
    EXPECT_GT(r.clusters, 0);
    EXPECT_LE(inst.vertexCount(), small.max_vertices);
    EXPECT_EQ(r.clusters + r.deferred_voxels + r.uninspectable_voxels, static_cast<std::int32_t>(gen_->voxels().size()));
    // The first cluster is the voxel nearest the vehicle.
    double nearest = 1e9;
    for (const auto& v : gen_->voxels()) nearest = std::min(nearest, (map_->centerOf(v.index) - test::kVehicle).norm());
    const auto& first = gen_->voxels()[static_cast<std::size_t>(b.clusterVoxel(1))];
    EXPECT_DOUBLE_EQ((map_->centerOf(first.index) - test::kVehicle).norm(), nearest);
    // Closed tour: edges back to the start are not free.
    EXPECT_GT(inst.cost(1, 0), 0.0);
  }
}

// An instance too small for every voxel's pictures is built again with at most
// crowded_shots_per_voxel per voxel: it then holds more voxels; one with room is built once.
TEST_F(Reductions, ACrowdedInstanceTakesFewerPicturesPerVoxelToReachMoreVoxels) {
  constexpr gtsp::Capacity small{40, 64, 0};
  gtsp::Instance inst(small);
  GtspBuilder b(small, cfg_);
  const BuildReport all = b.build(*gen_, test::kVehicle, {Reduction::kCovering, true, 0.0, 0}, inst);
  ASSERT_EQ(all.status, BuildStatus::kOk);
  EXPECT_FALSE(all.crowded);
  ASSERT_GT(all.deferred_voxels, 0);
  const BuildReport two = b.build(*gen_, test::kVehicle, {Reduction::kCovering, true, 0.0, 2}, inst);
  ASSERT_EQ(two.status, BuildStatus::kOk);
  EXPECT_EQ(two.instance_status, gtsp::Status::kOk);
  EXPECT_TRUE(two.crowded);
  EXPECT_GT(two.clusters, all.clusters) << "fewer pictures per voxel: more voxels in the same capacity";
  EXPECT_LE(inst.vertexCount(), small.max_vertices);
  EXPECT_EQ(two.clusters + two.deferred_voxels + two.uninspectable_voxels, static_cast<std::int32_t>(gen_->voxels().size()));
  // Each picture kept still inspects what it claims, and a solved tour covers every cluster.
  const Solved res = solveFresh<gtsp::CoverSolver>(inst, small, 2'000'000);
  EXPECT_EQ(static_cast<std::int32_t>(checkViewpoints(b, res.tour).size()), two.clusters);
  // With room for everything the crowded setting changes nothing.
  gtsp::Instance big_a(kCap), big_b(kCap);
  GtspBuilder ba(kCap, cfg_), bb(kCap, cfg_);
  const BuildReport ra = ba.build(*gen_, test::kVehicle, {Reduction::kCovering, true, 0.0, 0}, big_a);
  const BuildReport rb = bb.build(*gen_, test::kVehicle, {Reduction::kCovering, true, 0.0, 2}, big_b);
  ASSERT_EQ(ra.deferred_voxels, 0);
  EXPECT_FALSE(rb.crowded);
  EXPECT_EQ(ra.clusters, rb.clusters);
  EXPECT_EQ(big_a.vertexCount(), big_b.vertexCount());
}

TEST_F(Reductions, NotReadyNothingToInspectAndAnytimeUse) {
  GtspBuilder b(kCap, cfg_);
  gtsp::Instance inst(kCap);
  // Half way through the candidates: the paper reduction uses what is done, covering must wait.
  ViewpointGenerator g(cfg_);
  ASSERT_EQ(g.begin(*map_, test::kVehicle), BeginStatus::kOk);
  for (int i = 0; i < 10; ++i) {
    exec::Budget one = exec::Budget::work(1);
    g.step(one);
  }
  const BuildReport partial = b.build(g, test::kVehicle, {Reduction::kPaper, true}, inst);
  EXPECT_EQ(partial.status, BuildStatus::kOk);
  EXPECT_GT(partial.pending_voxels, 0);
  EXPECT_EQ(partial.clusters + partial.pending_voxels + partial.uninspectable_voxels, static_cast<std::int32_t>(g.voxels().size()));
  EXPECT_EQ(b.build(g, test::kVehicle, {Reduction::kCovering, true}, inst).status, BuildStatus::kNotReady);
  // An up-facing camera inspects nothing here: every voxel is reported, none gets a cluster.
  CandidateConfig up = cfg_;
  up.camera.mount = Mount::kUp;
  ViewpointGenerator gu(up);
  test::runToDone(gu, *map_);
  const BuildReport none = b.build(gu, test::kVehicle, {Reduction::kPaper, true}, inst);
  EXPECT_EQ(none.status, BuildStatus::kNothingToInspect);
  EXPECT_EQ(none.uninspectable_voxels, static_cast<std::int32_t>(gu.voxels().size()));
  EXPECT_EQ(b.build(*gen_, Eigen::Vector3d(NAN, 0, 0), {}, inst).status, BuildStatus::kBadStart);
  // A generator configured bigger than the builder is refused.
  CandidateConfig bigger = cfg_;
  bigger.max_voxels = 4 * cfg_.max_voxels;
  ViewpointGenerator gb(bigger);
  EXPECT_EQ(b.build(gb, test::kVehicle, {}, inst).status, BuildStatus::kCapacityMismatch);
}

}  // namespace
}  // namespace gatsbi::inspect
