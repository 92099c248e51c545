#include "core/motion/collision_checker.hpp"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "core/exec/alloc_hooks.hpp"
#include "core/gtsp/rng.hpp"
#include "core/motion/fcl_checker.hpp"
#include "test/unit/motion/scenes.hpp"

namespace gatsbi::motion {
namespace {

Vec3 randomIn(gtsp::Rng& rng, const Aabb& b) {
  return {b.min_m.x + rng.unit() * (b.max_m.x - b.min_m.x), b.min_m.y + rng.unit() * (b.max_m.y - b.min_m.y),
          b.min_m.z + rng.unit() * (b.max_m.z - b.min_m.z)};
}

TEST(SegmentBoxDistance, MatchesDenseSampling) {
  gtsp::Rng rng(3);
  for (int trial = 0; trial < 2000; ++trial) {
    const Vec3 lo{rng.unit() * 2 - 1, rng.unit() * 2 - 1, rng.unit() * 2 - 1};
    const Vec3 hi = lo + Vec3{0.1 + rng.unit(), 0.1 + rng.unit(), 0.1 + rng.unit()};
    const Vec3 p0{rng.unit() * 6 - 3, rng.unit() * 6 - 3, rng.unit() * 6 - 3};
    const Vec3 p1 = trial % 10 == 0 ? p0 : Vec3{rng.unit() * 6 - 3, rng.unit() * 6 - 3, rng.unit() * 6 - 3};
    double sampled = 1e30;
    for (int s = 0; s <= 4000; ++s) {
      const Vec3 p = lerp(p0, p1, s / 4000.0);
      const double dx = std::max({0.0, lo.x - p.x, p.x - hi.x});
      const double dy = std::max({0.0, lo.y - p.y, p.y - hi.y});
      const double dz = std::max({0.0, lo.z - p.z, p.z - hi.z});
      sampled = std::min(sampled, dx * dx + dy * dy + dz * dz);
    }
    const double exact = segmentBoxDistanceSq(p0, p1, lo, hi);
    EXPECT_LE(exact, sampled + 1e-12) << trial;
    EXPECT_NEAR(std::sqrt(exact), std::sqrt(sampled), 2e-3) << trial;
  }
}

class CheckerVsFcl : public ::testing::Test {
 protected:
  CheckerVsFcl() : grid_(test::clutterScene(11)), checker_(config()), fcl_(config().vehicle) {}
  static CheckerConfig config() {
    CheckerConfig c;
    c.vehicle = {0.4, 0.3};
    return c;
  }
  void SetUp() override {
    ASSERT_EQ(checker_.prepare(grid_, test::clutterBounds()), CheckerStatus::kOk);
    ASSERT_EQ(fcl_.build(grid_, test::clutterBounds()), CheckerStatus::kOk);
  }
  VoxelGrid grid_;
  CollisionChecker checker_;
  FclChecker fcl_;
};

TEST_F(CheckerVsFcl, PointsAreConservativeAndTight) {
  gtsp::Rng rng(5);
  int fast_free_fcl_hit = 0, fast_hit_fcl_free = 0, fcl_free = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Vec3 p = randomIn(rng, checker_.bounds());
    const bool fast = checker_.pointFree(p);
    const bool exact = fcl_.pointFree(p);
    fcl_free += exact;
    if (fast && !exact) ++fast_free_fcl_hit;
    if (!fast && exact) ++fast_hit_fcl_free;
  }
  EXPECT_EQ(fast_free_fcl_hit, 0);
  // The fast path is exact up to the 1 mm pad: it rejects almost nothing FCL accepts.
  EXPECT_LE(fast_hit_fcl_free, n / 1000);
  EXPECT_GT(fcl_free, n / 4);  // the scene is neither empty nor solid
}

TEST_F(CheckerVsFcl, SegmentsAreConservativeAndTight) {
  gtsp::Rng rng(6);
  int fast_free_fcl_hit = 0, fast_hit_fcl_free = 0, fcl_free = 0, sampled_misses = 0;
  const int n = 6000;
  for (int i = 0; i < n; ++i) {
    const Vec3 a = randomIn(rng, checker_.bounds());
    Vec3 b = a + Vec3{rng.unit() * 8 - 4, rng.unit() * 8 - 4, rng.unit() * 4 - 2};
    if (!checker_.bounds().contains(b)) b = randomIn(rng, checker_.bounds());
    const bool fast = checker_.segmentFree(a, b);
    const bool exact = fcl_.segmentFree(a, b);
    fcl_free += exact;
    if (fast && !exact) ++fast_free_fcl_hit;
    if (!fast && exact) ++fast_hit_fcl_free;
    // The swept test is stronger than spheres every r / 2: whatever it accepts, they accept.
    if (fast && !fcl_.segmentFreeSampled(a, b, 0.25)) ++sampled_misses;
  }
  EXPECT_EQ(fast_free_fcl_hit, 0);
  EXPECT_EQ(sampled_misses, 0);
  EXPECT_LE(fast_hit_fcl_free, n / 200);
  EXPECT_GT(fcl_free, n / 10);
}

TEST_F(CheckerVsFcl, SegmentsNearObstaclesAgree) {
  // Segments that graze obstacles: endpoints just outside the collision radius of a pillar.
  gtsp::Rng rng(7);
  int disagreements_unsafe = 0, tested = 0;
  for (int i = 0; i < 40000 && tested < 3000; ++i) {
    const Vec3 a = randomIn(rng, checker_.bounds());
    const double ca = test::groundTruthClearanceM(grid_, a, 2.0);
    if (ca < 0.7 || ca > 1.0) continue;
    const Vec3 b = a + Vec3{rng.unit() * 3 - 1.5, rng.unit() * 3 - 1.5, rng.unit() * 1 - 0.5};
    if (!checker_.bounds().contains(b)) continue;
    ++tested;
    if (checker_.segmentFree(a, b) && !fcl_.segmentFree(a, b)) ++disagreements_unsafe;
  }
  EXPECT_GT(tested, 500);
  EXPECT_EQ(disagreements_unsafe, 0);
}

TEST_F(CheckerVsFcl, PrepareAndQueriesDoNotAllocate) {
  gtsp::Rng rng(8);
  const std::uint64_t before = exec::allocationCount();
  ASSERT_EQ(checker_.prepare(grid_, test::clutterBounds()), CheckerStatus::kOk);  // again: a map update
  checker_.resetCounters();
  int free_count = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 a = randomIn(rng, checker_.bounds()), b = randomIn(rng, checker_.bounds());
    free_count += checker_.segmentFree(a, b);
    free_count += checker_.pointFree(a);
  }
  EXPECT_EQ(exec::allocationCount(), before);
  EXPECT_GT(free_count, 0);
  EXPECT_EQ(checker_.counters().segment_checks, 2000u);
}

TEST(Checker, UnknownSpaceIsAnObstacleAndReasonsAreNamed) {
  VoxelGrid g = VoxelGrid::covering(0.5, {{-5, -5, -1}, {5, 5, 5}}, Occupancy::kFree);
  g.set(voxelKeyOf({2.2, 0.2, 2.2}, 0.5), Occupancy::kUnknown);
  g.set(voxelKeyOf({-2.2, 0.2, 2.2}, 0.5), Occupancy::kOccupied);
  CheckerConfig c;
  c.vehicle = {0.3, 0.2};
  CollisionChecker checker(c);
  const Aabb bounds{{-4, -4, 0}, {4, 4, 4}};
  ASSERT_EQ(checker.prepare(g, bounds), CheckerStatus::kOk);
  EXPECT_EQ(checker.classify({2.2, 0.2, 2.2}), PointClass::kUnknown);
  EXPECT_EQ(checker.classify({-2.2, 0.2, 2.2}), PointClass::kOccupied);
  EXPECT_EQ(checker.classify({2.2, 0.9, 2.2}), PointClass::kTooClose);
  EXPECT_EQ(checker.classify({0, 0, 2}), PointClass::kFree);
  EXPECT_EQ(checker.classify({0, 0, 4.5}), PointClass::kOutsideBounds);
  EXPECT_EQ(checker.classify({0, std::nan(""), 2}), PointClass::kInvalid);
  EXPECT_FALSE(checker.segmentFree({1, 0.25, 2.25}, {3.5, 0.25, 2.25}));  // through the unknown voxel
  EXPECT_FALSE(checker.segmentFree({0, 0, 2}, {0, 0, 4.5}));              // leaves the bounds
  EXPECT_TRUE(checker.segmentFree({0, -3, 1}, {0, 3, 3}));
  // The map's edge: beyond the grid everything is unknown, so the sphere may not reach out.
  VoxelGrid small = VoxelGrid::covering(0.5, {{-1, -1, -1}, {1, 1, 1}}, Occupancy::kFree);
  CollisionChecker edge(c);
  ASSERT_EQ(edge.prepare(small, {{-1, -1, -1}, {1.4, 1, 1}}), CheckerStatus::kOk);  // grid: x in [-1, 1.5)
  EXPECT_TRUE(edge.pointFree({0, 0, 0}));
  EXPECT_EQ(edge.classify({1.2, 0, 0}), PointClass::kTooClose);
}

// A grid whose occupied voxels report surface faces.
class SurfaceGrid final : public OccupancyView {
 public:
  SurfaceGrid(VoxelGrid grid, VoxelKey key, std::uint8_t faces) : grid_(std::move(grid)), key_(key), faces_(faces) {}
  double resolutionM() const override { return grid_.resolutionM(); }
  Occupancy at(const VoxelKey& key) const override { return grid_.at(key); }
  std::uint8_t surfaceFaces(const VoxelKey& key) const override { return key == key_ ? faces_ : 0; }

 private:
  VoxelGrid grid_;
  VoxelKey key_;
  std::uint8_t faces_;
};

TEST(Checker, ASurfaceReachingIntoAFreeVoxelBlocksIt) {
  // Voxel (5, 0, 0) is occupied and its surface crosses its -x face: voxel (4, 0, 0), free in the
  // map, is blocked. Its +y bit points at an occupied voxel (nothing to add), its +z bit at a
  // free one.
  VoxelGrid g = VoxelGrid::covering(1.0, {{-2, -6, -6}, {12, 6, 6}}, Occupancy::kFree);
  g.set({5, 0, 0}, Occupancy::kOccupied);
  g.set({5, 1, 0}, Occupancy::kOccupied);
  CheckerConfig c;
  c.vehicle = {0.4, 0.3};  // R = 0.7 m
  const Aabb bounds{{0, -4, -4}, {10, 4, 4}};
  CollisionChecker plain(c), reach(c);
  ASSERT_EQ(plain.prepare(SurfaceGrid(g, {5, 0, 0}, 0), bounds), CheckerStatus::kOk);
  ASSERT_EQ(reach.prepare(SurfaceGrid(g, {5, 0, 0}, 0x01 | 0x02 | 0x04 | 0x10), bounds), CheckerStatus::kOk);
  EXPECT_EQ(plain.reachedVoxels(), 0);
  EXPECT_EQ(reach.reachedVoxels(), 3);  // (4, 0, 0), (6, 0, 0) and (5, 0, 1)
  EXPECT_EQ(reach.blockedVoxels(), plain.blockedVoxels() + 3);
  // 0.6 m from voxel 4, 1.6 m from voxel 5.
  EXPECT_EQ(plain.classify({3.4, 0.5, 0.5}), PointClass::kFree);
  EXPECT_EQ(reach.classify({3.4, 0.5, 0.5}), PointClass::kTooClose);
  EXPECT_EQ(reach.classify({4.5, 0.5, 0.5}), PointClass::kOccupied);
  EXPECT_EQ(reach.classify({3.2, 0.5, 0.5}), PointClass::kFree);  // 0.8 m from voxel 4
  EXPECT_TRUE(plain.segmentFree({3.4, -3, 0.5}, {3.4, 3, 0.5}));
  EXPECT_FALSE(reach.segmentFree({3.4, -3, 0.5}, {3.4, 3, 0.5}));
  EXPECT_TRUE(reach.segmentFree({3.2, -3, 0.5}, {3.2, 3, 0.5}));
  // With a smaller margin from reached voxels (0.1 m: 0.5 m in all) 0.6 m from voxel 4 is free,
  // 0.45 m is not, and the occupied voxels keep the full 0.7 m.
  c.vehicle.reach_margin_m = 0.1;
  CollisionChecker loose(c);
  ASSERT_EQ(loose.prepare(SurfaceGrid(g, {5, 0, 0}, 0x01 | 0x02 | 0x04 | 0x10), bounds), CheckerStatus::kOk);
  EXPECT_EQ(loose.classify({3.4, 0.5, 0.5}), PointClass::kFree);
  EXPECT_EQ(loose.classify({3.55, 0.5, 0.5}), PointClass::kTooClose);
  EXPECT_TRUE(loose.segmentFree({3.4, -3, 0.5}, {3.4, 3, 0.5}));
  EXPECT_EQ(loose.classify({4.5, 1.5, -0.25}), PointClass::kTooClose);  // 0.5 m from voxel (5, 1, 0), occupied
  c.vehicle.reach_margin_m = std::nan("");
  CollisionChecker bad(c);
  EXPECT_EQ(bad.prepare(g, bounds), CheckerStatus::kInvalidVehicle);
}

TEST(Checker, OcTreeViewTreatsUnmappedAsUnknown) {
  octomap::OcTree tree(0.5);
  // Only a slab z in [0, 3) is mapped as free; one voxel in it is occupied.
  for (double x = -4; x < 4; x += 0.5)
    for (double y = -4; y < 4; y += 0.5)
      for (double z = 0.25; z < 3; z += 0.5) tree.updateNode(octomap::point3d(x + 0.25F, y + 0.25F, z), false);
  tree.updateNode(octomap::point3d(1.25F, 1.25F, 1.25F), true);
  tree.updateNode(octomap::point3d(1.25F, 1.25F, 1.25F), true);
  tree.updateInnerOccupancy();
  OcTreeView view(tree);
  EXPECT_EQ(view.at(voxelKeyOf({1.3, 1.3, 1.3}, 0.5)), Occupancy::kOccupied);
  EXPECT_EQ(view.at(voxelKeyOf({-1.3, 1.3, 1.3}, 0.5)), Occupancy::kFree);
  EXPECT_EQ(view.at(voxelKeyOf({-1.3, 1.3, 3.3}, 0.5)), Occupancy::kUnknown);
  CheckerConfig c;
  c.vehicle = {0.4, 0.2};
  CollisionChecker checker(c);
  ASSERT_EQ(checker.prepare(view, {{-3, -3, 0.5}, {3, 3, 2.5}}), CheckerStatus::kOk);
  EXPECT_TRUE(checker.pointFree({-1.5, -1.5, 1.5}));
  EXPECT_EQ(checker.classify({-1.5, -1.5, 2.5}), PointClass::kTooClose);  // unmapped above z = 3 is near
  EXPECT_FALSE(checker.segmentFree({0, 1.25, 1.25}, {2.5, 1.25, 1.25}));
  FclChecker fcl(c.vehicle);
  ASSERT_EQ(fcl.build(view, {{-3, -3, 0.5}, {3, 3, 2.5}}), CheckerStatus::kOk);
  EXPECT_FALSE(fcl.pointFree({-1.5, -1.5, 2.5}));
  EXPECT_TRUE(fcl.pointFree({-1.5, -1.5, 1.5}));
}

TEST(Checker, RejectsBadInputByValue) {
  VoxelGrid g = VoxelGrid::covering(0.5, {{-5, -5, -5}, {5, 5, 5}}, Occupancy::kFree);
  CheckerConfig c;
  c.max_cells = 1000;
  CollisionChecker checker(c);
  EXPECT_EQ(checker.prepare(g, {{-4, -4, -4}, {4, 4, 4}}), CheckerStatus::kRegionTooLarge);
  EXPECT_FALSE(checker.prepared());
  EXPECT_FALSE(checker.segmentFree({0, 0, 0}, {1, 1, 1}));
  EXPECT_EQ(checker.prepare(g, {{1, 1, 1}, {0, 0, 0}}), CheckerStatus::kInvalidBounds);
  CheckerConfig fine;
  fine.vehicle = {2.0, 2.0};
  CollisionChecker big(fine);
  EXPECT_EQ(big.prepare(g, {{-1, -1, -1}, {1, 1, 1}}), CheckerStatus::kResolutionTooFine);
}

}  // namespace
}  // namespace gatsbi::motion
