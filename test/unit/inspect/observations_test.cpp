// Observation stops: a BN voxel that no viewpoint can see because the space in front of it is
// unmapped gets LiDAR observation positions (CandidateConfig::observe_per_voxel), and the covering
// GTSP gives it a cluster that those stops cover.
//
// The map: an infrastructure wall (x 8.1..8.9) seen only through a thin horizontal fan of rays
// (one voxel layer, z 2..3) from in front of it, and a known-free bubble (radius 4 m, the map's
// max range) round a second sensor further back. The fan exposes the wall's front faces at that
// layer, but no cell of their 2..5 m band has its 3x3x3 clearance known (the layers above and
// below are unmapped), so the wall has no candidate viewpoint. The bubble holds positions from
// which a ray through such a cell goes on to the wall: observation stops.
#include <cmath>
#include <memory>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "core/gtsp/instance.hpp"
#include "core/inspect/gtsp_builder.hpp"
#include "core/inspect/viewpoints.hpp"
#include "test/unit/map/map_test_util.hpp"

namespace gatsbi::inspect {
namespace {

const Eigen::Vector3d kFanOrigin(4.5, 0.3, 2.5);
const Eigen::Vector3d kBubbleOrigin(-1.0, 0.3, 2.5);

std::unique_ptr<map::SemanticMap> hiddenFrontMap() {
  map::MapConfig c;
  c.resolution_m = 1.0;
  c.max_range_m = 4.0;
  c.memory_mib = 32.0;
  auto m = std::make_unique<map::SemanticMap>(c);
  const std::vector<map::test::SceneBox> scene = {{{8.1, -2.9, 1.1}, {8.9, 2.9, 4.9}, true}};
  // The fan: rays within +-1 deg of the horizontal, all round.
  map::test::TestScan fan;
  fan.origin = kFanOrigin;
  for (int a = 0; a < 3600; ++a) {
    for (int e = -1; e <= 1; ++e) {
      const double az = a * (2.0 * M_PI / 3600.0), el = e * (M_PI / 180.0);
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      bool infra = false;
      const double t = map::test::castRay(scene, false, fan.origin, d, infra);
      const bool hit = std::isfinite(t);
      fan.points.emplace_back((fan.origin + (hit ? t : 50.0) * d).cast<float>());
      fan.classes.push_back(hit ? map::PointClass::kInfrastructure : map::PointClass::kUnknown);
    }
  }
  m->integrateScan(fan.input());
  // The bubble: random rays, none returns within range.
  std::mt19937 rng(3);
  m->integrateScan(map::test::randomScan(scene, false, kBubbleOrigin, 60000, 50.0, rng).input());
  return m;
}

CandidateConfig observeConfig(std::int32_t per_voxel) {
  CandidateConfig c;
  c.resolution_m = 1.0;
  c.clearance_m = 1.1;
  c.max_per_face = 8;
  c.camera.mount = Mount::kGimbal;
  c.max_voxels = 256;
  c.max_positions = 1 << 12;
  c.max_cover_pairs = 1 << 12;
  c.max_shots = 1 << 12;
  c.observe_per_voxel = per_voxel;
  c.observe_max_voxels = 256;
  c.ground_z_m = -100.0;
  return c;
}

void run(ViewpointGenerator& g, const map::SemanticMap& m, const KeySet* observed = nullptr) {
  ASSERT_EQ(g.begin(m, kFanOrigin, nullptr, observed), BeginStatus::kOk);
  exec::Budget b = exec::Budget::work(1ull << 40);
  ASSERT_EQ(g.step(b), GeneratorPhase::kDone);
}

class Observations : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { map_ = hiddenFrontMap().release(); }
  static void TearDownTestSuite() {
    delete map_;
    map_ = nullptr;
  }
  static map::SemanticMap* map_;
};
map::SemanticMap* Observations::map_ = nullptr;

TEST_F(Observations, TheSceneHidesTheWallFromEveryViewpoint) {
  ViewpointGenerator g(observeConfig(0));
  run(g, *map_);
  ASSERT_GT(g.voxels().size(), 0u) << "the fan should expose the wall's front faces";
  for (const VoxelCandidates& v : g.voxels()) EXPECT_EQ(v.candidates, 0);
  EXPECT_GT(g.counters().clearance_failed, 0u);
  EXPECT_EQ(g.counters().observe_shots, 0u) << "off by default";
  for (const Shot& s : g.shots()) EXPECT_FALSE(s.observe);
}

TEST_F(Observations, StopsAreKnownFreeInTheLidarsFieldAndCoverOnlyHiddenVoxels) {
  const CandidateConfig cfg = observeConfig(2);
  ViewpointGenerator g(cfg);
  run(g, *map_);
  ASSERT_GT(g.counters().observe_shots, 0u);
  EXPECT_GT(g.counters().observe_voxels, 0u);
  std::size_t observed_voxels = 0;
  for (const Shot& s : g.shots()) {
    ASSERT_TRUE(s.observe);
    EXPECT_EQ(s.member_count, 0) << "an observation stop takes no picture";
    const Eigen::Vector3d q = g.positionEnuM(s.position);
    EXPECT_TRUE(map_->isKnownFree(q, cfg.clearance_m));
    EXPECT_GT(s.voxel_count, 0);
    for (const std::int32_t v : g.shotVoxels(s)) {
      const VoxelCandidates& vc = g.voxels()[static_cast<std::size_t>(v)];
      EXPECT_EQ(vc.candidates, 0);
      // The wall is ahead of the stop, within the LiDAR's reach.
      const Eigen::Vector3d w = map::centerOf(vc.index, 1.0) - q;
      EXPECT_GT(w.x(), 0.0);
      EXPECT_LT(w.norm(), cfg.observe_range_m);
    }
  }
  for (const VoxelCandidates& v : g.voxels()) observed_voxels += v.shot_count > 0;
  EXPECT_EQ(observed_voxels, g.counters().observe_voxels);
}

TEST_F(Observations, PositionsFlownToAreNotOfferedAgain) {
  ViewpointGenerator g(observeConfig(2));
  run(g, *map_);
  ASSERT_GT(g.shots().size(), 0u);
  KeySet observed(1 << 10);
  for (const Shot& s : g.shots()) observed.insert(g.positions()[static_cast<std::size_t>(s.position)].key);
  ViewpointGenerator again(observeConfig(2));
  run(again, *map_, &observed);
  for (const Shot& s : again.shots()) EXPECT_FALSE(observed.contains(again.positions()[static_cast<std::size_t>(s.position)].key));
}

TEST_F(Observations, TheCoveringInstanceGivesHiddenVoxelsClustersThatStopsCover) {
  const CandidateConfig cfg = observeConfig(2);
  ViewpointGenerator g(cfg);
  run(g, *map_);
  ASSERT_GT(g.counters().observe_voxels, 0u);
  const gtsp::Capacity cap{512, 512, 1 << 14};
  GtspBuilder builder(cap, cfg);
  gtsp::Instance instance(cap);
  const BuildReport r = builder.build(g, kFanOrigin, BuildConfig{Reduction::kCovering, true, 0.0}, instance);
  ASSERT_EQ(r.status, BuildStatus::kOk);
  EXPECT_EQ(static_cast<std::uint64_t>(r.clusters), g.counters().observe_voxels);
  std::size_t observe_vertices = 0;
  for (gtsp::VertexId v = 0; v < instance.vertexCount(); ++v) {
    const auto vp = builder.viewpoint(v);
    ASSERT_TRUE(vp.has_value());
    if (vp->kind == VertexKind::kStart) continue;
    EXPECT_TRUE(vp->observe);
    EXPECT_TRUE(vp->pairs.empty());
    EXPECT_FALSE(vp->observed_voxels.empty());
    ++observe_vertices;
  }
  EXPECT_EQ(observe_vertices, g.counters().observe_shots);
  // The paper's reduction has no observation stops: nothing to plan.
  GtspBuilder paper(cap, cfg);
  gtsp::Instance paper_instance(cap);
  EXPECT_EQ(paper.build(g, kFanOrigin, BuildConfig{Reduction::kPaper, true, 0.0}, paper_instance).status, BuildStatus::kNothingToInspect);
}

}  // namespace
}  // namespace gatsbi::inspect
