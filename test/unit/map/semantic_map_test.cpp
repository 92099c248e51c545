// Unit tests of gatsbi::map::SemanticMap: indexing, ray integration, segmentation, every planner
// query, inspection bookkeeping, exports and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <octomap/OcTree.h>

#include "core/map/semantic_map.hpp"
#include "test/unit/map/map_test_util.hpp"

namespace gatsbi::map {
namespace {

using test::occupiedLabel;

float lo(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

MapConfig config(double res = 1.0) {
  MapConfig c;
  c.resolution_m = res;
  c.memory_mib = 32;
  c.ray_bitset_mib = 1;
  c.batch_updates = 1 << 14;
  c.max_points_per_pass = 1 << 14;
  return c;
}

ScanStats integrate(SemanticMap& m, const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3f>& pts,
                    const std::vector<PointClass>& cls = {}) {
  return m.integrateScan(ScanInput{origin, pts, cls});
}

// ---------------------------------------------------------------------------------------------
// Indexing

TEST(MapIndex, KeysAreIndicesOffsetByTwoToTheFifteen) {
  EXPECT_EQ(keyOf({0, 0, 0}), octomap::OcTreeKey(32768, 32768, 32768));
  EXPECT_EQ(keyOf({-32768, 32767, -1}), octomap::OcTreeKey(0, 65535, 32767));
  EXPECT_EQ(indexOf(octomap::OcTreeKey(0, 65535, 32767)), (VoxelIndex{-32768, 32767, -1}));
  for (std::int32_t i : {-32768, -1000, -1, 0, 1, 777, 32767}) {
    const VoxelIndex v{i, -i - 1, i / 2};
    ASSERT_TRUE(indexInMap(v));
    EXPECT_EQ(indexOf(keyOf(v)), v);
  }
  EXPECT_FALSE(indexInMap({32768, 0, 0}));
  EXPECT_FALSE(indexInMap({0, -32769, 0}));
}

TEST(MapIndex, VoxelSpansHalfOpenIntervalAsOctomap) {
  for (double res : {0.1, 0.25, 0.5, 1.0, 2.0}) {
    octomap::OcTree tree(res);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-300.0, 300.0);
    for (int n = 0; n < 2000; ++n) {
      // Random points, and points exactly on voxel boundaries.
      const double x = n % 2 ? u(rng) : std::round(u(rng)) * res;
      const Eigen::Vector3d p(x, -x * 0.5, x + res);
      const auto v = indexAt(p, res);
      ASSERT_TRUE(v);
      const octomap::OcTreeKey k = tree.coordToKey(octomap::point3d(0, 0, 0));
      (void)k;
      EXPECT_EQ(keyOf(*v), tree.coordToKey(p.x(), p.y(), p.z())) << "res " << res << " x " << x;
      const Eigen::Vector3d c = centerOf(*v, res);
      const octomap::point3d oc = tree.keyToCoord(keyOf(*v));
      EXPECT_NEAR(c.x(), oc.x(), 1e-4);
      EXPECT_NEAR(c.z(), oc.z(), 1e-4);
    }
    // voxel (i) spans [i r, (i+1) r)
    EXPECT_EQ(indexAt(Eigen::Vector3d(0.0, 0.0, 0.0), res)->i, 0);
    EXPECT_EQ(indexAt(Eigen::Vector3d(-1e-9, 0.0, 0.0), res)->i, -1);
    EXPECT_EQ(indexAt(Eigen::Vector3d(3 * res + 1e-9, 0.0, 0.0), res)->i, 3);
  }
  EXPECT_FALSE(indexAt(Eigen::Vector3d(40000.0, 0, 0), 1.0));
  EXPECT_FALSE(indexAt(Eigen::Vector3d(std::nan(""), 0, 0), 1.0));
}

TEST(MapConfigTest, OutOfRangeSettingsAreClampedAndReported) {
  MapConfig c;
  c.resolution_m = 0.01;
  c.max_range_m = -5;
  SemanticMap m(c);
  EXPECT_DOUBLE_EQ(m.resolutionM(), 0.1);
  EXPECT_GE(m.config().max_range_m, 1.0);
  EXPECT_NE(m.configProblems().find("resolution_m"), std::string::npos);
  EXPECT_NE(m.configProblems().find("max_range_m"), std::string::npos);
  SemanticMap ok(config());
  EXPECT_TRUE(ok.configProblems().empty()) << ok.configProblems();
}

// ---------------------------------------------------------------------------------------------
// Ray integration

TEST(MapIntegrate, RayFreesTraversedVoxelsAndOccupiesEndpoint) {
  SemanticMap m(config(1.0));
  const ScanStats s = integrate(m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(10.5f, 0.5f, 0.5f)});
  EXPECT_EQ(s.status, ScanStatus::kOk);
  EXPECT_EQ(s.free_updates, 10u);
  EXPECT_EQ(s.occupied_updates, 1u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(m.label({i, 0, 0}), Label::kFree) << i;
    EXPECT_FLOAT_EQ(*m.logOdds({i, 0, 0}), lo(0.4));
  }
  EXPECT_EQ(m.label({10, 0, 0}), Label::kObstacle);
  EXPECT_FLOAT_EQ(*m.logOdds({10, 0, 0}), lo(0.7));
  EXPECT_EQ(m.label({11, 0, 0}), Label::kUnknown);
  EXPECT_EQ(m.label({5, 1, 0}), Label::kUnknown);
  EXPECT_EQ(m.counts().free, 10u);
  EXPECT_EQ(m.counts().obstacle, 1u);
}

TEST(MapIntegrate, EachVoxelUpdatedAtMostOncePerScan) {
  SemanticMap m(config(1.0));
  // Three returns in the same voxel, along nearly the same ray.
  integrate(m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(10.2f, 0.5f, 0.5f), Eigen::Vector3f(10.5f, 0.6f, 0.5f), Eigen::Vector3f(10.8f, 0.4f, 0.5f)});
  EXPECT_FLOAT_EQ(*m.logOdds({10, 0, 0}), lo(0.7));
  EXPECT_FLOAT_EQ(*m.logOdds({4, 0, 0}), lo(0.4));
  // A voxel that is an endpoint of one ray and crossed by another is occupied, not both.
  SemanticMap m2(config(1.0));
  integrate(m2, {0.5, 0.5, 0.5}, {Eigen::Vector3f(5.5f, 0.5f, 0.5f), Eigen::Vector3f(9.5f, 0.5f, 0.5f)});
  EXPECT_FLOAT_EQ(*m2.logOdds({5, 0, 0}), lo(0.7));
}

TEST(MapIntegrate, RepeatedScansClamp) {
  SemanticMap m(config(1.0));
  for (int n = 0; n < 30; ++n) integrate(m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(6.5f, 0.5f, 0.5f)});
  EXPECT_FLOAT_EQ(*m.logOdds({6, 0, 0}), lo(0.971));
  EXPECT_FLOAT_EQ(*m.logOdds({2, 0, 0}), lo(0.1192));
  // Clamped free voxels prune into blocks, labels unchanged.
  EXPECT_EQ(m.label({1, 0, 0}), Label::kFree);
  EXPECT_EQ(m.recountLabels(), m.counts());
  EXPECT_TRUE(m.tree().countsConsistent());
}

TEST(MapIntegrate, ReturnsBeyondMaxRangeCarveFreeSpaceOnly) {
  MapConfig c = config(1.0);
  c.max_range_m = 5.0;
  SemanticMap m(c);
  const ScanStats s = integrate(m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(20.5f, 0.5f, 0.5f)});
  EXPECT_EQ(s.beyond_max_range, 1u);
  EXPECT_EQ(s.occupied_updates, 0u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(m.label({i, 0, 0}), Label::kFree) << i;
  for (int i = 5; i < 22; ++i) EXPECT_EQ(m.label({i, 0, 0}), Label::kUnknown) << i;
}

TEST(MapIntegrate, NoReturnBeamsCarveFreeSpaceAndOccupyNothing) {
  SemanticMap m(config(1.0));
  const std::vector<Eigen::Vector3f> pts = {Eigen::Vector3f(6.5f, 0.5f, 0.5f), Eigen::Vector3f(0.5f, 8.5f, 0.5f)};
  const std::vector<PointClass> cls = {PointClass::kNoReturn, PointClass::kObstacle};
  const ScanStats s = m.integrateScan(ScanInput{Eigen::Vector3d(0.5, 0.5, 0.5), pts, cls});
  EXPECT_EQ(s.no_return, 1u);
  EXPECT_EQ(s.occupied_updates, 1u);  // the obstacle's return only
  for (int i = 0; i < 6; ++i) EXPECT_EQ(m.label({i, 0, 0}), Label::kFree) << i;
  EXPECT_EQ(m.label({6, 0, 0}), Label::kUnknown) << "the beam's end is not a surface";
  EXPECT_EQ(m.label({0, 8, 0}), Label::kObstacle);
  EXPECT_EQ(m.counters().no_return, 1u);
}

TEST(MapIntegrate, ObstacleSeenLaterAsFreeBecomesFree) {
  SemanticMap m(config(1.0));
  integrate(m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(5.5f, 0.5f, 0.5f)});
  ASSERT_EQ(m.label({5, 0, 0}), Label::kObstacle);
  for (int n = 0; n < 4; ++n) integrate(m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(9.5f, 0.5f, 0.5f)});
  EXPECT_EQ(m.label({5, 0, 0}), Label::kFree);
  EXPECT_EQ(m.recountLabels(), m.counts());
}

TEST(MapIntegrate, PinnedSurfaceVoxelsStayOccupiedWhenRaysPassThrough) {
  // A thin surface crossing voxel (5, 0, 0): two scans hit it, later scans pass through it.
  const auto run = [](int pin_hits, PointClass cls, int hits, int pin_obstacle_hits = 0) {
    MapConfig c = config(1.0);
    c.pin_infrastructure_hits = pin_hits;
    c.pin_obstacle_hits = pin_obstacle_hits;
    auto m = std::make_unique<SemanticMap>(c);
    for (int n = 0; n < hits; ++n) integrate(*m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(5.5f, 0.5f, 0.5f)}, {cls});
    for (int n = 0; n < 12; ++n) integrate(*m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(9.5f, 0.5f, 0.5f)}, {PointClass::kObstacle});
    EXPECT_EQ(m->recountLabels(), m->counts());
    return m;
  };
  // OctoMap's rule (0): the misses free it.
  EXPECT_EQ(run(0, PointClass::kInfrastructure, 2)->label({5, 0, 0}), Label::kFree);
  // Pinned after two hit scans: it stays BN, and the misses are counted.
  const auto pinned = run(2, PointClass::kInfrastructure, 2);
  EXPECT_EQ(pinned->label({5, 0, 0}), Label::kInfraUninspected);
  EXPECT_EQ(pinned->counters().pinned_voxels, 1u);
  EXPECT_EQ(pinned->counters().pinned_misses, 12u);
  // One hit is not enough for a pin of two.
  EXPECT_EQ(run(2, PointClass::kInfrastructure, 1)->label({5, 0, 0}), Label::kFree);
  // Obstacles follow their own setting: off, they free; at 2, they stay.
  const auto obstacle = run(2, PointClass::kObstacle, 3);
  EXPECT_EQ(obstacle->label({5, 0, 0}), Label::kFree);
  EXPECT_EQ(obstacle->counters().pinned_voxels, 0u);
  const auto pinned_obstacle = run(0, PointClass::kObstacle, 2, 2);
  EXPECT_EQ(pinned_obstacle->label({5, 0, 0}), Label::kObstacle);
  EXPECT_EQ(pinned_obstacle->counters().pinned_voxels, 2u);  // and the far obstacle the later scans hit
  EXPECT_EQ(run(0, PointClass::kInfrastructure, 2, 2)->label({5, 0, 0}), Label::kFree);  // infrastructure: its own setting
  // Out of range: reported and off.
  MapConfig bad = config(1.0);
  bad.pin_infrastructure_hits = -1;
  bad.pin_obstacle_hits = 101;
  SemanticMap m(bad);
  EXPECT_NE(m.configProblems().find("pin_infrastructure_hits"), std::string::npos);
  EXPECT_NE(m.configProblems().find("pin_obstacle_hits"), std::string::npos);
  EXPECT_EQ(m.config().pin_infrastructure_hits, 0);
  EXPECT_EQ(m.config().pin_obstacle_hits, 0);
}

TEST(MapIntegrate, APinOfOneTakesAHitAfterManyMisses) {
  // Voxel (5, 0, 0) is carved free by 12 scans passing through it (a surface crossing only its
  // corner), then one scan hits it.
  const auto run = [](int pin_hits, PointClass cls) {
    MapConfig c = config(1.0);
    c.pin_infrastructure_hits = pin_hits;
    c.pin_obstacle_hits = pin_hits;
    auto m = std::make_unique<SemanticMap>(c);
    for (int n = 0; n < 12; ++n) integrate(*m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(9.5f, 0.5f, 0.5f)}, {PointClass::kObstacle});
    EXPECT_EQ(m->label({5, 0, 0}), Label::kFree);
    integrate(*m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(5.5f, 0.5f, 0.5f)}, {cls});
    EXPECT_EQ(m->recountLabels(), m->counts());
    return m;
  };
  // OctoMap's rule and a pin of two: one hit after twelve misses stays free.
  EXPECT_EQ(run(0, PointClass::kInfrastructure)->label({5, 0, 0}), Label::kFree);
  EXPECT_EQ(run(2, PointClass::kObstacle)->label({5, 0, 0}), Label::kFree);
  // A pin of one: occupied and pinned, and later passes do not free it.
  for (PointClass cls : {PointClass::kInfrastructure, PointClass::kObstacle}) {
    auto m = run(1, cls);
    EXPECT_EQ(m->label({5, 0, 0}), cls == PointClass::kInfrastructure ? Label::kInfraUninspected : Label::kObstacle);
    for (int n = 0; n < 5; ++n) integrate(*m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(9.5f, 0.5f, 0.5f)}, {PointClass::kObstacle});
    EXPECT_NE(m->label({5, 0, 0}), Label::kFree);
    EXPECT_GE(m->counters().pinned_misses, 5u);
    EXPECT_EQ(m->recountLabels(), m->counts());
  }
}

TEST(MapIntegrate, ASurfaceRunningThroughAFaceBlocksTheFreeNeighbourForClearance) {
  // A corrugated wall, y and z in [-10, 11), seen from (0.5, 0.5, 0.5): in every 1 m of height
  // it leans from x = wall_x to wall_x + slope_m, so each voxel (5, j, k) holds a strip of it
  // spread along x; the rays carve x < 5 free. From x = 5.02 the strip runs towards voxel 4's side
  // (0.02 m from the face) and may go on into (4, j, k), which no ray has hit.
  const auto run = [](double band, float wall_x, float slope_m = 0.15f) {
    MapConfig c = config(1.0);
    c.pin_infrastructure_hits = 1;
    c.pin_obstacle_hits = 1;
    c.surface_face_band = band;
    auto m = std::make_unique<SemanticMap>(c);
    std::vector<Eigen::Vector3f> pts;
    for (int a = -100; a < 110; ++a)
      for (int b = -100; b < 110; ++b) {
        const float z = 0.05f + 0.1f * static_cast<float>(b);
        pts.emplace_back(wall_x + slope_m * (z - std::floor(z)), 0.05f + 0.1f * static_cast<float>(a), z);
      }
    integrate(*m, {0.5, 0.5, 0.5}, pts, std::vector<PointClass>(pts.size(), PointClass::kInfrastructure));
    EXPECT_EQ(m->recountLabels(), m->counts());
    return m;
  };
  const Eigen::Vector3d p(3.5, 0.5, 0.5);  // 0.5 m from voxel 4's box, 1.5 m from the wall's voxels
  const auto off = run(0.0, 5.02f);
  const auto near = run(0.125, 5.02f);
  const auto middle = run(0.125, 5.4f);
  const auto far_side = run(0.125, 5.8f);
  const auto flat = run(0.125, 5.02f, 0.0f);  // flat beside the face: hit where it is, not beyond
  // Occupancy is OctoMap's either way; only the face bits differ.
  EXPECT_EQ(off->counts(), near->counts());
  EXPECT_EQ(near->label({4, 0, 0}), Label::kFree);
  EXPECT_EQ(near->label({5, 0, 0}), Label::kInfraUninspected);
  // Along the wall every face but the two x faces is crossed (the hits fill the voxel's y and z).
  const std::uint8_t along = faceBit(Face::kPosY) | faceBit(Face::kNegY) | faceBit(Face::kPosZ) | faceBit(Face::kNegZ);
  EXPECT_EQ(off->surfaceFaces({5, 0, 0}), 0);
  EXPECT_EQ(near->surfaceFaces({5, 0, 0}), along | faceBit(Face::kNegX));
  EXPECT_EQ(middle->surfaceFaces({5, 0, 0}), along);
  EXPECT_EQ(far_side->surfaceFaces({5, 0, 0}), along | faceBit(Face::kPosX));
  EXPECT_EQ(flat->surfaceFaces({5, 0, 0}), along);
  EXPECT_EQ(near->surfaceFaces({4, 0, 0}), 0);  // free voxels carry none
  // Clearance: the ball around p meets voxel 4.
  EXPECT_TRUE(off->isKnownFree(p, 0.6));
  EXPECT_FALSE(near->isKnownFree(p, 0.6));
  EXPECT_TRUE(near->isKnownFree(p, 0.6, 0.45));   // kept 0.45 m from where a surface may be: free
  EXPECT_FALSE(near->isKnownFree(p, 0.6, 0.55));
  EXPECT_FALSE(near->isKnownFree(p, 0.6, 5.0));   // never more than the clearance itself
  EXPECT_TRUE(middle->isKnownFree(p, 0.6));
  EXPECT_TRUE(far_side->isKnownFree(p, 0.6));
  EXPECT_TRUE(flat->isKnownFree(p, 0.6));
  // A ball that stops short of voxel 4 is free whatever the band.
  EXPECT_TRUE(near->isKnownFree({3.0, 0.5, 0.5}, 0.6));
  // A later hit inside voxel 4 makes it occupied like any other.
  integrate(*near, {0.5, 0.5, 0.5}, {Eigen::Vector3f(4.6f, 0.5f, 0.5f)}, {PointClass::kInfrastructure});
  EXPECT_EQ(near->label({4, 0, 0}), Label::kInfraUninspected);
  EXPECT_EQ(near->surfaceFaces({4, 0, 0}), 0);
  // Out of range: at most half a voxel.
  MapConfig bad = config(1.0);
  bad.surface_face_band = 0.7;
  SemanticMap clamped(bad);
  EXPECT_NE(clamped.configProblems().find("surface_face_band"), std::string::npos);
  EXPECT_DOUBLE_EQ(clamped.config().surface_face_band, 0.5);
}

// ---------------------------------------------------------------------------------------------
// Segmentation

TEST(MapSegmentation, SourceLabelsGeofenceAndGround) {
  MapConfig c = config(1.0);
  c.segmentation.ground_height_m = 0.3;
  GeofencePrism prism;
  prism.polygon_xy_m = {{8, -2}, {12, -2}, {12, 2}, {8, 2}};
  prism.z_min_m = 0;
  prism.z_max_m = 5;
  c.segmentation.infrastructure_prisms.push_back(prism);
  SemanticMap m(c);
  const Eigen::Vector3d o(0.5, 0.5, 2.5);
  const std::vector<Eigen::Vector3f> pts = {
      {-5.5f, 0.5f, 2.5f},   // source: infrastructure
      {10.5f, 0.5f, 2.5f},   // unknown source, inside the prism: infrastructure
      {10.5f, 1.5f, 4.5f},   // source says obstacle inside the prism: obstacle
      {0.5f, -6.5f, 2.5f},   // unknown, outside: obstacle
      {0.5f, 6.5f, 0.1f},    // source infrastructure but below the ground height: obstacle
  };
  const std::vector<PointClass> cls = {PointClass::kInfrastructure, PointClass::kUnknown, PointClass::kObstacle, PointClass::kUnknown,
                                       PointClass::kInfrastructure};
  const ScanStats s = integrate(m, o, pts, cls);
  EXPECT_EQ(s.ground_points, 1u);
  EXPECT_EQ(m.labelAt({-5.5, 0.5, 2.5}), Label::kInfraUninspected);
  EXPECT_EQ(m.labelAt({10.5, 0.5, 2.5}), Label::kInfraUninspected);
  EXPECT_EQ(m.labelAt({10.5, 1.5, 4.5}), Label::kObstacle);
  EXPECT_EQ(m.labelAt({0.5, -6.5, 2.5}), Label::kObstacle);
  EXPECT_EQ(m.labelAt({0.5, 6.5, 0.1}), Label::kObstacle);
  EXPECT_EQ(m.counts().infra_uninspected, 2u);
}

TEST(MapSegmentation, GroundDropModeInsertsNothingButCarves) {
  MapConfig c = config(1.0);
  c.segmentation.ground_height_m = 0.5;
  c.segmentation.ground_mode = GroundMode::kDrop;
  SemanticMap m(c);
  integrate(m, {0.5, 0.5, 5.5}, {Eigen::Vector3f(0.5f, 0.5f, 0.2f)});
  EXPECT_EQ(m.labelAt({0.5, 0.5, 0.2}), Label::kUnknown);
  EXPECT_EQ(m.labelAt({0.5, 0.5, 3.5}), Label::kFree);
}

TEST(MapSegmentation, PrismPolygonIsPointInPolygon) {
  SegmentationConfig sc;
  GeofencePrism l_shape;  // an L, concave
  l_shape.polygon_xy_m = {{0, 0}, {10, 0}, {10, 2}, {2, 2}, {2, 10}, {0, 10}};
  l_shape.z_min_m = -1;
  l_shape.z_max_m = 1;
  sc.infrastructure_prisms.push_back(l_shape);
  GeofencePrism bad;
  bad.polygon_xy_m = {{0, 0}, {1, 1}};
  sc.infrastructure_prisms.push_back(bad);
  Segmenter seg(sc);
  EXPECT_EQ(seg.prismCount(), 1u);
  EXPECT_EQ(seg.rejectedPrisms(), 1u);
  EXPECT_TRUE(seg.insideAnyPrism({1, 1, 0}));
  EXPECT_TRUE(seg.insideAnyPrism({8, 1, 0}));
  EXPECT_TRUE(seg.insideAnyPrism({1, 8, 0}));
  EXPECT_FALSE(seg.insideAnyPrism({5, 5, 0}));
  EXPECT_FALSE(seg.insideAnyPrism({1, 1, 2}));
}

// ---------------------------------------------------------------------------------------------
// Queries on a small mapped room: a wall (obstacle) at x = 10 and a pier (infrastructure).

class MappedScene : public ::testing::Test {
 protected:
  void SetUp() override {
    MapConfig c = config(0.5);
    c.max_range_m = 40;
    map_ = std::make_unique<SemanticMap>(c);
    // Faces off the voxel borders, so that returns fall clearly inside their voxels.
    scene_ = {{{10.2, -20, 0}, {11.2, 20, 10}, false}, {{2.2, 4.2, 0}, {4.2, 6.2, 8}, true}};
    std::mt19937 rng(3);
    for (int n = 0; n < 12; ++n) {
      const Eigen::Vector3d o(0.3 + 0.2 * n, -2.1 + 0.1 * n, 3.2);
      const test::TestScan s = test::randomScan(scene_, true, o, 40000, 60.0, rng);
      map_->integrateScan(s.input());
    }
  }
  std::unique_ptr<SemanticMap> map_;
  std::vector<test::SceneBox> scene_;
};

// isKnownFree against the definition, voxel by voxel, at positions all over the scanned scene (its
// lookups start each descent where the last one left the tree: that must not change an answer).
bool knownFreeByDefinition(const SemanticMap& m, const Eigen::Vector3d& p, double c, double reach) {
  const double res = m.config().resolution_m;
  if (!forEachVoxelInBall(p, c, res, [&](VoxelIndex v) { return m.label(v) == Label::kFree; })) return false;
  if (m.config().surface_face_band <= 0.0) return true;
  const double r2 = reach * reach;
  return forEachVoxelInBall(p, reach + res, res, [&](VoxelIndex n) {
    if (boxDistanceSq(p, n, res) <= r2) return true;
    const std::uint8_t faces = m.surfaceFaces(n);
    for (int f = 0; f < 6; ++f)
      if ((faces & (1u << f)) && boxDistanceSq(p, neighbour(n, f), res) <= r2) return false;
    return true;
  });
}

TEST_F(MappedScene, KnownFreeAgreesWithTheLabelsInItsBall) {
  MapConfig c = config(0.5);
  c.max_range_m = 40;
  c.surface_face_band = 0.0625;
  SemanticMap banded(c);
  std::mt19937 rng(3);
  for (int n = 0; n < 12; ++n) {
    const Eigen::Vector3d o(0.3 + 0.2 * n, -2.1 + 0.1 * n, 3.2);
    banded.integrateScan(test::randomScan(scene_, true, o, 40000, 60.0, rng).input());
  }
  int free_seen = 0, not_free_seen = 0;
  for (const SemanticMap* m : {map_.get(), &banded}) {
    for (double x = -2.0; x < 14.0; x += 0.37)
      for (double y = -6.0; y < 9.0; y += 0.41)
        for (double z = 0.3; z < 9.0; z += 0.53)
          for (const double r : {0.0, 0.6, 1.1}) {
            const Eigen::Vector3d p(x, y, z);
            const bool expected = knownFreeByDefinition(*m, p, r, r * 0.7);
            ASSERT_EQ(m->isKnownFree(p, r, r * 0.7), expected) << p.transpose() << " r " << r;
            (expected ? free_seen : not_free_seen) += 1;
          }
  }
  EXPECT_GT(free_seen, 1000);
  EXPECT_GT(not_free_seen, 1000);
}

TEST_F(MappedScene, KnownFreeWithClearance) {
  EXPECT_TRUE(map_->isKnownFree({5.0, -3.0, 3.0}, 0.0));
  EXPECT_TRUE(map_->isKnownFree({5.0, -3.0, 3.0}, 1.0));
  EXPECT_FALSE(map_->isKnownFree({9.3, -3.0, 3.0}, 1.0));   // wall within 1 m
  EXPECT_TRUE(map_->isKnownFree({8.7, -3.0, 3.0}, 0.5));
  EXPECT_FALSE(map_->isKnownFree({15.0, 0.0, 3.0}, 0.0));   // behind the wall: unknown is not free
  EXPECT_FALSE(map_->isKnownFree({10.5, 0.0, 3.0}, 0.0));   // inside the wall
  EXPECT_FALSE(map_->isKnownFree({std::nan(""), 0.0, 3.0}, 0.0));
}

TEST_F(MappedScene, LineOfSight) {
  EXPECT_TRUE(map_->lineOfSight({1.0, -2.0, 3.0}, {8.0, -6.0, 5.0}));
  EXPECT_FALSE(map_->lineOfSight({1.0, -2.0, 3.0}, {12.0, -2.0, 3.0}));  // through the wall
  EXPECT_FALSE(map_->lineOfSight({1.0, 0.0, 3.0}, {3.0, 8.0, 3.0}));     // through the pier
  // To the pier's face voxel: blocked by its own voxel unless told to ignore it.
  const VoxelIndex face = *map_->indexAt({3.0, 4.2, 3.0});
  ASSERT_EQ(map_->label(face), Label::kInfraUninspected);
  EXPECT_FALSE(map_->lineOfSight({3.0, 1.0, 3.0}, {3.0, 4.1, 3.0}));
  EXPECT_TRUE(map_->lineOfSight({3.0, 1.0, 3.0}, {3.0, 4.1, 3.0}, face));
  EXPECT_FALSE(map_->lineOfSight({1.0, -2.0, 3.0}, {30.0, -2.0, 3.0}));  // unknown beyond
}

TEST_F(MappedScene, DistanceToNearestOccupied) {
  // The wall's face (x = 10.2) lies in voxels starting at x = 10.0 (x index 20 at 0.5 m).
  // (z = 5: the ground's top voxels end at z = 0.5, 4.5 m below.)
  EXPECT_NEAR(map_->distanceToNearestOccupied({7.0, -3.0, 5.0}, 10.0), 3.0, 1e-9);
  EXPECT_NEAR(map_->distanceToNearestOccupied({6.0, -3.0, 5.0}, 10.0), 4.0, 1e-9);
  EXPECT_EQ(map_->distanceToNearestOccupied({7.0, -3.0, 5.0}, 2.0), SemanticMap::kNoObstacle);
  EXPECT_DOUBLE_EQ(map_->distanceToNearestOccupied({10.2, -3.0, 3.0}, 5.0), 0.0);
  // Against a brute force over the voxels around.
  const Eigen::Vector3d p(5.3, 2.1, 2.7);
  double brute = SemanticMap::kNoObstacle;
  for (int k = -20; k <= 20; ++k) {
    for (int j = -20; j <= 20; ++j) {
      for (int i = -20; i <= 20; ++i) {
        const VoxelIndex v = *map_->indexAt(p + Eigen::Vector3d(i, j, k) * 0.5);
        if (!occupiedLabel(map_->label(v))) continue;
        const Eigen::Vector3d lo_m = minCornerOf(v, 0.5), hi_m = lo_m + Eigen::Vector3d::Constant(0.5);
        const Eigen::Vector3d q = p.cwiseMax(lo_m).cwiseMin(hi_m);
        brute = std::min(brute, (q - p).norm());
      }
    }
  }
  EXPECT_NEAR(map_->distanceToNearestOccupied(p, 9.0), brute, 1e-9);
}

TEST_F(MappedScene, BnVoxelsWithExposedFaces) {
  std::vector<InfraVoxel> bn;
  ASSERT_GT(map_->infrastructureVoxels(InfraQuery{}, bn), 10u);
  for (const InfraVoxel& v : bn) {
    EXPECT_EQ(map_->label(v.index), Label::kInfraUninspected);
    ASSERT_NE(v.exposed_faces, 0);
    for (int f = 0; f < 6; ++f) {
      if (v.exposed_faces & (1 << f)) {
        EXPECT_EQ(map_->label(neighbour(v.index, f)), Label::kFree);
      }
    }
  }
  // The pier's -y face (y = 4.0, facing the scans) is exposed on voxels of row j = 8.
  bool seen_neg_y = false;
  for (const InfraVoxel& v : bn) seen_neg_y = seen_neg_y || (v.index.j == 8 && (v.exposed_faces & faceBit(Face::kNegY)));
  EXPECT_TRUE(seen_neg_y);
  // The contract's rule (not occupied) exposes at least as many faces.
  std::vector<InfraVoxel> bn2;
  InfraQuery q2;
  q2.exposure = FaceExposure::kNeighbourNotOccupied;
  map_->infrastructureVoxels(q2, bn2);
  EXPECT_GE(bn2.size(), bn.size());
  // Region filter and capacity.
  std::vector<InfraVoxel> few;
  InfraQuery q3;
  q3.max_voxels = 3;
  EXPECT_EQ(map_->infrastructureVoxels(q3, few), 3u);
}

TEST_F(MappedScene, MarkFacesInspectedMovesBnToBi) {
  std::vector<InfraVoxel> bn;
  map_->infrastructureVoxels(InfraQuery{}, bn);
  ASSERT_FALSE(bn.empty());
  const LabelCounts before = map_->counts();
  const InfraVoxel v = bn.front();
  EXPECT_EQ(map_->markFacesInspected(v.index, v.exposed_faces), MarkResult::kMarked);
  EXPECT_EQ(map_->label(v.index), Label::kInfraInspected);
  EXPECT_EQ(map_->counts().infra_uninspected, before.infra_uninspected - 1);
  EXPECT_EQ(map_->counts().infra_inspected, before.infra_inspected + 1);
  EXPECT_EQ(map_->markFacesInspected(v.index, v.exposed_faces), MarkResult::kNoChange);
  EXPECT_EQ(map_->markFacesInspected(*map_->indexAt({5.0, -3.0, 3.0}), 1), MarkResult::kNotInfrastructure);
  EXPECT_EQ(map_->markFacesInspected({40000, 0, 0}, 1), MarkResult::kBadIndex);
  // BI voxels leave the BN list, stay in the full list with their faces.
  std::vector<InfraVoxel> after, all;
  map_->infrastructureVoxels(InfraQuery{}, after);
  EXPECT_EQ(after.size(), bn.size() - 1);
  InfraQuery qa;
  qa.uninspected_only = false;
  map_->infrastructureVoxels(qa, all);
  bool found = false;
  for (const InfraVoxel& a : all) found = found || (a.index == v.index && a.inspected_faces == v.exposed_faces);
  EXPECT_TRUE(found);
  EXPECT_EQ(map_->recountLabels(), map_->counts());
}

TEST_F(MappedScene, ClearFacesInspectedMovesBiBackToBnWhenNoFaceIsLeft) {
  std::vector<InfraVoxel> bn;
  map_->infrastructureVoxels(InfraQuery{}, bn);
  ASSERT_FALSE(bn.empty());
  const LabelCounts before = map_->counts();
  const InfraVoxel v = bn.front();
  const std::uint8_t two = static_cast<std::uint8_t>((1u << 0) | (1u << 4));
  ASSERT_EQ(map_->markFacesInspected(v.index, two), MarkResult::kMarked);
  // One face cleared: still BI by the other.
  EXPECT_EQ(map_->clearFacesInspected(v.index, 1u << 0), MarkResult::kMarked);
  EXPECT_EQ(map_->label(v.index), Label::kInfraInspected);
  EXPECT_EQ(map_->clearFacesInspected(v.index, 1u << 0), MarkResult::kNoChange);
  // The last one cleared: BN again, counted so.
  EXPECT_EQ(map_->clearFacesInspected(v.index, two), MarkResult::kMarked);
  EXPECT_EQ(map_->label(v.index), Label::kInfraUninspected);
  EXPECT_EQ(map_->counts(), before);
  EXPECT_EQ(map_->clearFacesInspected(*map_->indexAt({5.0, -3.0, 3.0}), 1), MarkResult::kNotInfrastructure);
  EXPECT_EQ(map_->clearFacesInspected({40000, 0, 0}, 1), MarkResult::kBadIndex);
  EXPECT_EQ(map_->recountLabels(), map_->counts());
}

TEST_F(MappedScene, RegionExtractCoversOccupiedAndUnknown) {
  AabbEnu box{{6.0, -6.0, 1.0}, {14.0, 2.0, 6.0}};
  std::vector<RegionBox> boxes;
  ASSERT_EQ(map_->extractRegion(box, 100000, boxes), RegionStatus::kComplete);
  ASSERT_FALSE(boxes.empty());
  double occ_vol = 0, unk_vol = 0;
  for (const RegionBox& b : boxes) {
    EXPECT_TRUE((b.min_m.array() >= box.min_m.array() - 1e-9).all());
    EXPECT_TRUE((b.max_m.array() <= box.max_m.array() + 1e-9).all());
    const double vol = (b.max_m - b.min_m).prod();
    (b.unknown ? unk_vol : occ_vol) += vol;
  }
  // Brute force over the 0.5 m voxels of the box.
  double occ_b = 0, unk_b = 0;
  for (double z = 1.25; z < 6.0; z += 0.5) {
    for (double y = -5.75; y < 2.0; y += 0.5) {
      for (double x = 6.25; x < 14.0; x += 0.5) {
        const Label l = map_->labelAt({x, y, z});
        if (l == Label::kUnknown) unk_b += 0.125;
        if (occupiedLabel(l)) occ_b += 0.125;
      }
    }
  }
  EXPECT_NEAR(occ_vol, occ_b, 1e-6);
  EXPECT_NEAR(unk_vol, unk_b, 1e-6);
  EXPECT_GT(occ_vol, 0.0);
  EXPECT_GT(unk_vol, 0.0);
  std::vector<RegionBox> few;
  EXPECT_EQ(map_->extractRegion(box, 2, few), RegionStatus::kTruncated);
  EXPECT_EQ(few.size(), 2u);
  EXPECT_EQ(map_->extractRegion(AabbEnu{{1, 1, 1}, {0, 0, 0}}, 10, few), RegionStatus::kBadRegion);
}

TEST_F(MappedScene, CountsMatchARecount) {
  const LabelCounts c = map_->counts();
  EXPECT_EQ(map_->recountLabels(), c);
  EXPECT_GT(c.free, 1000u);
  EXPECT_GT(c.obstacle, 100u);
  EXPECT_GT(c.infra_uninspected, 10u);
  EXPECT_EQ(c.infra_inspected, 0u);
  EXPECT_TRUE(map_->tree().countsConsistent());
}

// ---------------------------------------------------------------------------------------------
// Exports

TEST_F(MappedScene, BinaryTreeReadsBackAsOctomapTree) {
  std::stringstream bt;
  ASSERT_TRUE(map_->writeBinaryTree(bt));
  octomap::OcTree back(0.1);
  ASSERT_TRUE(back.readBinary(bt));
  EXPECT_DOUBLE_EQ(back.getResolution(), 0.5);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-15.0, 15.0), uz(0.0, 10.0);
  int known = 0;
  for (int n = 0; n < 5000; ++n) {
    const Eigen::Vector3d p(u(rng), u(rng), uz(rng));
    const Label l = map_->labelAt(p);
    const octomap::OcTreeNode* node = back.search(p.x(), p.y(), p.z());
    if (l == Label::kUnknown) {
      EXPECT_EQ(node, nullptr);
      continue;
    }
    ++known;
    ASSERT_NE(node, nullptr);
    EXPECT_EQ(back.isNodeOccupied(node), occupiedLabel(l));
  }
  EXPECT_GT(known, 1000);
}

TEST_F(MappedScene, PlyHasOneVertexPerLeafColouredByLabel) {
  std::stringstream ply;
  ASSERT_TRUE(map_->writePly(ply));
  std::string line;
  std::size_t vertices = 0, rows = 0;
  bool in_body = false;
  while (std::getline(ply, line)) {
    if (in_body) {
      ++rows;
      std::istringstream r(line);
      float x, y, z;
      int red, green, blue, label;
      float size;
      ASSERT_TRUE(r >> x >> y >> z >> red >> green >> blue >> label >> size) << line;
      EXPECT_TRUE(label == 2 || label == 3) << line;  // O or BN (no free by default)
      EXPECT_EQ(label == 3, red == 230) << line;
      EXPECT_EQ(map_->labelAt({x, y, z}), static_cast<Label>(label));
    } else if (line.rfind("element vertex ", 0) == 0) {
      vertices = std::stoul(line.substr(15));
    } else if (line == "end_header") {
      in_body = true;
    }
  }
  EXPECT_EQ(rows, vertices);
  EXPECT_GT(vertices, 100u);
  std::stringstream bin;
  PlyOptions opt;
  opt.binary = true;
  opt.include_free = true;
  ASSERT_TRUE(map_->writePly(bin, opt));
  const std::string s = bin.str();
  const std::size_t header_end = s.find("end_header\n") + 11;
  const std::size_t n = std::stoul(s.substr(s.find("element vertex ") + 15));
  EXPECT_EQ(s.size() - header_end, n * 20);
  EXPECT_GT(n, vertices);
}

TEST(MapExport, EmptyMapExports) {
  SemanticMap m(config());
  std::stringstream bt, ply;
  EXPECT_TRUE(m.writeBinaryTree(bt));
  EXPECT_TRUE(m.writePly(ply));
  EXPECT_NE(ply.str().find("element vertex 0"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Bad input

TEST(MapBadInput, NonFiniteNearOriginAndEmptyScansAreCounted) {
  SemanticMap m(config(1.0));
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<Eigen::Vector3f> pts = {{nan, 0, 0}, {inf, 0, 0}, {0, -inf, 1}, {0.5f, 0.5f, 0.5f}, {0.52f, 0.5f, 0.5f},
                                            {3.5f, 0.5f, 0.5f}, {3.0e38f, 1.0f, 0.0f}};
  const ScanStats s = integrate(m, {0.5, 0.5, 0.5}, pts);
  EXPECT_EQ(s.rejected_nonfinite, 3u);
  EXPECT_EQ(s.rejected_near_origin, 2u);
  EXPECT_EQ(s.beyond_max_range, 1u);
  EXPECT_EQ(s.points_used, 2u);
  EXPECT_EQ(m.label({3, 0, 0}), Label::kObstacle);
  EXPECT_EQ(integrate(m, {0.5, 0.5, 0.5}, {}).status, ScanStatus::kEmpty);
  EXPECT_EQ(m.counters().rejected_nonfinite, 3u);
  EXPECT_EQ(m.counters().scans_empty, 1u);
}

TEST(MapBadInput, PosesOutsideTheMapAreRejected) {
  SemanticMap m(config(1.0));
  const std::vector<Eigen::Vector3f> pts = {{1, 2, 3}};
  EXPECT_EQ(integrate(m, {1e9, 0, 0}, pts).status, ScanStatus::kRejectedPose);
  EXPECT_EQ(integrate(m, {std::nan(""), 0, 0}, pts).status, ScanStatus::kRejectedPose);
  EXPECT_EQ(integrate(m, {0, -40000, 0}, pts).status, ScanStatus::kRejectedPose);
  EXPECT_EQ(m.counters().scans_rejected_pose, 3u);
  EXPECT_EQ(m.tree().nodeCount(), 0u);
}

TEST(MapBadInput, RaysCrossingTheMapBoundaryAreCut) {
  MapConfig c = config(0.1);  // the map spans ±3276.8 m
  c.max_range_m = 1000;
  SemanticMap m(c);
  const Eigen::Vector3d o(3270.05, 0.05, 0.05);
  const ScanStats s = integrate(m, o, {Eigen::Vector3f(3300.0f, 0.05f, 0.05f), Eigen::Vector3f(3271.05f, 0.05f, 0.05f)});
  EXPECT_EQ(s.clipped_at_boundary, 1u);
  EXPECT_EQ(m.labelAt({3276.65, 0.05, 0.05}), Label::kFree);     // up to the map's last voxel
  EXPECT_EQ(m.labelAt({3276.75, 0.05, 0.05}), Label::kUnknown);  // the cut end is not inserted
  EXPECT_EQ(m.labelAt({3271.05, 0.05, 0.05}), Label::kObstacle);
}

TEST(MapBadInput, MismatchedClassesAreIgnored) {
  SemanticMap m(config(1.0));
  const std::vector<PointClass> cls = {PointClass::kInfrastructure};
  integrate(m, {0.5, 0.5, 0.5}, {Eigen::Vector3f(5.5f, 0.5f, 0.5f), Eigen::Vector3f(0.5f, 5.5f, 0.5f)}, cls);
  EXPECT_EQ(m.counters().class_size_mismatch, 1u);
  EXPECT_EQ(m.label({5, 0, 0}), Label::kObstacle);
}

TEST(MapBadInput, QueriesOnAnEmptyMap) {
  SemanticMap m(config(1.0));
  EXPECT_FALSE(m.isKnownFree({0, 0, 0}, 1.0));
  EXPECT_FALSE(m.lineOfSight({0, 0, 0}, {1, 1, 1}));
  EXPECT_EQ(m.distanceToNearestOccupied({0, 0, 0}, 10), SemanticMap::kNoObstacle);
  std::vector<InfraVoxel> v;
  EXPECT_EQ(m.infrastructureVoxels(InfraQuery{}, v), 0u);
  std::vector<RegionBox> boxes;
  EXPECT_EQ(m.extractRegion(AabbEnu{{0, 0, 0}, {2, 2, 2}}, 10, boxes), RegionStatus::kComplete);
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_TRUE(boxes[0].unknown);
  EXPECT_EQ(m.label({0, 0, 0}), Label::kUnknown);
}

TEST(MapBadInput, ScanLargerThanOnePassIsSplit) {
  MapConfig c = config(1.0);
  c.max_points_per_pass = 4096;  // the minimum
  SemanticMap m(c);
  std::vector<Eigen::Vector3f> pts;
  for (int n = 0; n < 10000; ++n) pts.emplace_back(10.5f, 0.5f + 0.001f * static_cast<float>(n % 100), 0.5f);
  const ScanStats s = integrate(m, {0.5, 0.5, 0.5}, pts);
  EXPECT_EQ(s.splits, 2u);
  EXPECT_EQ(s.status, ScanStatus::kPartial);
  EXPECT_EQ(m.label({10, 0, 0}), Label::kObstacle);
}

TEST(MapBadInput, ScanBoxLargerThanTheBitsetUsesSeveralPassesOrSorting) {
  // The same scan through one bitset pass, several passes, and the sort-based path (the box would
  // need more than 16 passes): identical maps.
  MapConfig c = config(0.25);
  c.memory_mib = 128;
  c.batch_updates = 1 << 20;  // the sort-based path is exact while the scan's voxels fit one batch
  c.max_range_m = 30;
  c.ray_bitset_mib = 4;
  SemanticMap one(c);
  c.ray_bitset_mib = 0.5;
  SemanticMap several(c);
  c.ray_bitset_mib = 0.0625;
  SemanticMap sorted(c);
  std::mt19937 rng(5);
  const std::vector<test::SceneBox> scene = {{{-30, -30, -5}, {30, 30, -4}, false}, {{5, -3, -4}, {7, 3, 6}, true}};
  const test::TestScan s = test::randomScan(scene, false, {0.05, 0.05, 0.05}, 3000, 40.0, rng);
  const ScanStats a = one.integrateScan(s.input());
  const ScanStats b = several.integrateScan(s.input());
  const ScanStats d = sorted.integrateScan(s.input());
  EXPECT_EQ(a.passes, 1u);
  EXPECT_GT(b.passes, 1u);
  EXPECT_LE(b.passes, 16u);
  EXPECT_EQ(d.passes, 1u);
  EXPECT_EQ(d.splits, 0u);
  EXPECT_EQ(a.free_updates, b.free_updates);
  EXPECT_EQ(a.free_updates, d.free_updates);
  EXPECT_EQ(a.occupied_updates, d.occupied_updates);
  EXPECT_EQ(one.counts(), several.counts());
  EXPECT_EQ(one.counts(), sorted.counts());
}

TEST(MapBadInput, LongThinBoxUsesTheRowMajorBitset) {
  // Returns 440 m away along x at 0.1 m: the box is longer than a tiled pass may be (2048 voxels
  // an axis), so the row-major bitset takes it, in one pass or, with the smallest bitset, in bands;
  // both give the same map.
  MapConfig c = config(0.1);
  c.memory_mib = 128;
  c.max_range_m = 500;
  c.batch_updates = 1 << 20;
  c.ray_bitset_mib = 4;
  SemanticMap one(c);
  c.ray_bitset_mib = 0.0625;
  SemanticMap banded(c);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 13; ++i) {
    for (int j = 0; j < 13; ++j) pts.emplace_back(440.0f, 0.3f + 0.1f * static_cast<float>(i - 6), 0.3f + 0.1f * static_cast<float>(j - 6));
  }
  const ScanStats a = integrate(one, {0.05, 0.3, 0.3}, pts);
  const ScanStats b = integrate(banded, {0.05, 0.3, 0.3}, pts);
  EXPECT_EQ(a.status, ScanStatus::kOk);
  EXPECT_EQ(a.passes, 1u);
  EXPECT_GT(b.passes, 1u);
  EXPECT_LE(b.passes, 16u);
  EXPECT_GT(a.free_updates, 4000u);
  EXPECT_EQ(a.free_updates, b.free_updates);
  EXPECT_EQ(a.occupied_updates, b.occupied_updates);
  EXPECT_EQ(one.counts(), banded.counts());
  EXPECT_EQ(one.recountLabels(), one.counts());
  EXPECT_EQ(one.label(*one.indexAt({440.05, 0.35, 0.35})), Label::kObstacle);
  EXPECT_EQ(one.label(*one.indexAt({200.05, 0.35, 0.35})), Label::kFree);
}

}  // namespace
}  // namespace gatsbi::map

#include "core/map/morton.hpp"

namespace gatsbi::map {
namespace {

TEST(MapMorton, ChildIndicesFollowOctomapAndSortIgnoresFlags) {
  const octomap::OcTreeKey k(32767, 32768, 40000);
  const std::uint64_t code = detail::mortonOfKey(k[0], k[1], k[2]);
  for (unsigned depth = 0; depth < 16; ++depth) EXPECT_EQ(detail::childAt(code, depth), octomap::computeChildIdx(k, static_cast<int>(15 - depth)));
  // Codes on both sides of the key-space middle (all 48 bits differ) with flags above them.
  std::mt19937_64 rng(3);
  std::vector<std::uint64_t> v, tmp(5000);
  std::vector<std::uint32_t> count(4096);
  for (int n = 0; n < 5000; ++n) {
    const auto kx = static_cast<std::uint32_t>(32768 + static_cast<int>(rng() % 200) - 100);
    v.push_back(detail::mortonOfKey(kx, static_cast<std::uint32_t>(rng() % 65536), 32768u - 1u + static_cast<std::uint32_t>(rng() % 2)) |
                ((rng() & 1) ? detail::kInfraFlag : 0) | detail::kOccupiedFlag);
  }
  detail::radixSortCodes(v.data(), tmp.data(), count.data(), v.size());
  for (std::size_t i = 1; i < v.size(); ++i) ASSERT_LE(v[i - 1] & detail::kMortonMask, v[i] & detail::kMortonMask) << i;
}

}  // namespace
}  // namespace gatsbi::map
