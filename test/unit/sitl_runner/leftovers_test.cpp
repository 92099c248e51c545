// The leftovers classifier (result.json uninspected_bn_why) on a 3 m cube of infrastructure that
// the onboard map has seen from one side only.
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <vector>

#include "core/map/semantic_map.hpp"
#include "tools/sitl/runner/leftovers.hpp"
#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace gatsbi::sitl {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

class Leftovers : public ::testing::Test {
 protected:
  void SetUp() override {
    MeshBuilder m;
    m.box(Vec3(1.5, 1.5, 1.5), Vec3(1.45, 1.45, 1.45));  // voxels 0..2 on each axis
    world_.addTriangles(m.triangles());
    world_.build();
    auto g = VoxelGrid::build(world_, {});
    ASSERT_TRUE(g) << g.error();
    truth_.emplace(std::move(*g));

    // The onboard map: the cube's +x side (x = 2.95) scanned from 4.5 m in front of it. The space
    // in front is carved free; the other sides stay unknown.
    scanCube(0.0);
    ASSERT_EQ(onboard_->label({2, 1, 1}), map::Label::kInfraUninspected);
    ASSERT_EQ(onboard_->label({3, 1, 1}), map::Label::kFree);
    ASSERT_EQ(onboard_->label({1, 1, 1}), map::Label::kUnknown);
  }

  // The onboard map afresh (surface_face_band `band`), the cube's +x side scanned three times.
  void scanCube(double band) {
    map::MapConfig mc;
    mc.resolution_m = 1.0;
    mc.memory_mib = 16;
    mc.surface_face_band = band;
    onboard_.emplace(mc);
    std::vector<Eigen::Vector3f> pts;
    for (int a = 0; a < 30; ++a)
      for (int b = 0; b < 30; ++b) pts.emplace_back(2.95f, 0.05f + 0.1f * static_cast<float>(a), 0.05f + 0.1f * static_cast<float>(b));
    const std::vector<map::PointClass> cls(pts.size(), map::PointClass::kInfrastructure);
    for (int scan = 0; scan < 3; ++scan) onboard_->integrateScan({Eigen::Vector3d(7.5, 1.5, 1.5), pts, cls});
  }

  // classifyLeftovers over the faces of one voxel, (2,1,1) unless told, that `keep` selects.
  template <class Keep>
  LeftoverReasons classify(const ViewParams& view, bool half_lattice, const PolarSampling* polar, Keep keep,
                           VoxelKey voxel = {2, 1, 1}, double reach_clearance_m = -1.0) {
    std::vector<VoxelFace> faces;
    for (const VoxelFace& f : truth_->exposedFaces())
      if (f.voxel == voxel && keep(f)) faces.push_back(f);
    EXPECT_FALSE(faces.empty());
    InspectableOptions io;
    io.view = view;
    io.clearance_m = kClearanceM;
    const auto insp = computeInspectable(*truth_, faces, io);
    const std::vector<std::uint8_t> done(1, done_);
    const std::vector<std::int32_t> face_voxel(faces.size(), 0);
    return classifyLeftovers(*truth_, faces, insp, done, face_voxel, *onboard_, view, kClearanceM, half_lattice, polar, reach_clearance_m);
  }

  static std::uint64_t total(const LeftoverReasons& r) {
    return r.face_not_free + r.witness_occupied + r.witness_unknown + r.sight_blocked + r.grid_only_off + r.unreachable + r.map_refused +
           r.map_ok;
  }

  static constexpr double kClearanceM = 0.5;
  World world_;
  std::optional<VoxelGrid> truth_;
  std::optional<map::SemanticMap> onboard_;
  std::uint8_t done_ = 0;
};

TEST_F(Leftovers, AFaceSeenFromOutsideWithVoxelCentresInItsBandIsPlannable) {
  const LeftoverReasons r = classify(ViewParams{}, false, nullptr, [](const VoxelFace& f) { return f.dir == FaceDir::kPosX; });
  EXPECT_EQ(r.map_ok, 1u);
  EXPECT_EQ(total(r), 1u);
}

TEST_F(Leftovers, AFaceAcrossUnknownSpaceIsNotExposed) {
  // The top face of the voxel above: the scan never went above z = 2.95.
  ASSERT_EQ(onboard_->label({2, 1, 2}), map::Label::kInfraUninspected);
  ASSERT_EQ(onboard_->label({2, 1, 3}), map::Label::kUnknown);
  const LeftoverReasons r = classify(ViewParams{}, false, nullptr, [](const VoxelFace& f) { return f.dir == FaceDir::kPosZ; }, {2, 1, 2});
  EXPECT_EQ(r.face_not_free, 1u);
  EXPECT_EQ(total(r), 1u);
}

TEST_F(Leftovers, TheVoxelTakesItsFurthestFace) {
  // (2,1,2): its top face is not exposed in the map; its +x face is, but the clearance ball at the
  // truth's witness (2 m out, z = 2.5) reaches into z >= 3, which the scan never saw.
  const VoxelKey v{2, 1, 2};
  const LeftoverReasons side = classify(ViewParams{}, false, nullptr, [](const VoxelFace& f) { return f.dir == FaceDir::kPosX; }, v);
  EXPECT_EQ(side.witness_unknown, 1u);
  EXPECT_EQ(total(side), 1u);
  const LeftoverReasons both = classify(ViewParams{}, false, nullptr, [](const VoxelFace&) { return true; }, v);
  EXPECT_EQ(both.witness_unknown, 1u);
  EXPECT_EQ(total(both), 1u);
}

TEST_F(Leftovers, OnlyUninspectedVoxelsTheMapKnowsAsBnAreCounted) {
  // (1,1,2)'s top face: the map has never seen the voxel.
  EXPECT_EQ(total(classify(ViewParams{}, false, nullptr, [](const VoxelFace&) { return true; }, {1, 1, 2})), 0u);
  done_ = 1;
  EXPECT_EQ(total(classify(ViewParams{}, false, nullptr, [](const VoxelFace&) { return true; })), 0u);
}

TEST_F(Leftovers, ABandBetweenVoxelCentresIsGridOnlyUnlessPolarSamplesAreOffered) {
  // 2.7–2.9 m within 10 deg: the centres in front lie 0.5, 1.5, 2.5, 3.5 m out along the normal,
  // and the nearest ones off it at 2.69 m are 22 deg off. The truth's own samples (2.701 m on the
  // normal) find the face inspectable; the generator's polar samples include that point.
  ViewParams narrow;
  narrow.min_m = 2.7;
  narrow.max_m = 2.9;
  narrow.cone_rad = 10.0 * kDeg;
  auto px = [](const VoxelFace& f) { return f.dir == FaceDir::kPosX; };
  const LeftoverReasons lattice = classify(narrow, false, nullptr, px);
  EXPECT_EQ(lattice.grid_only_off, 1u);
  EXPECT_EQ(total(lattice), 1u);
  // The half-voxel lattice adds points 0.5 m apart along the normal (3.0 m): still outside.
  EXPECT_EQ(classify(narrow, true, nullptr, px).grid_only_off, 1u);
  const PolarSampling polar{inspect::ViewModel{narrow.cone_rad, narrow.min_m, narrow.max_m, narrow.half_fov_rad}, 0.0};
  const LeftoverReasons with_polar = classify(narrow, false, &polar, px);
  EXPECT_EQ(with_polar.map_ok, 1u);
  EXPECT_EQ(total(with_polar), 1u);
  // A capture tolerance that eats the band leaves no polar sample.
  const PolarSampling tight{polar.plan_view, 0.15};
  EXPECT_EQ(classify(narrow, false, &tight, px).grid_only_off, 1u);
}

TEST_F(Leftovers, PositionsTheMapKeepsAwayFromASurfaceRunningOnAreRefusedNotPlannable) {
  // The narrow band of the test above, its polar samples 5.70-5.90 m along x, within 0.5 m of
  // y = z = 1.5 (voxel (5, 1, 1)). A plate the onboard map sees (not in the truth) leans through
  // voxel (7, 1, 1) from x = 7.02 to 7.30: its -x face is crossed, so the free voxel (6, 1, 1) may
  // hold surface (map.surface_face_band). The witness's ball (0.5 m) stays in free voxels, and the
  // witness's check does not ask about reach; the generator keeps every sample 0.5 m from voxel 6
  // and offers none: map_refused, not map_ok.
  ViewParams narrow;
  narrow.min_m = 2.7;
  narrow.max_m = 2.9;
  narrow.cone_rad = 10.0 * kDeg;
  const PolarSampling polar{inspect::ViewModel{narrow.cone_rad, narrow.min_m, narrow.max_m, narrow.half_fov_rad}, 0.0};
  auto px = [](const VoxelFace& f) { return f.dir == FaceDir::kPosX; };
  scanCube(0.125);
  std::vector<Eigen::Vector3f> plate;
  for (int a = 0; a < 10; ++a)
    for (int b = 0; b < 10; ++b) {
      const float z = 1.05f + 0.1f * static_cast<float>(b);
      plate.emplace_back(7.02f + 0.28f * (z - 1.0f), 1.05f + 0.1f * static_cast<float>(a), z);
    }
  const std::vector<map::PointClass> cls(plate.size(), map::PointClass::kObstacle);
  for (int scan = 0; scan < 3; ++scan) onboard_->integrateScan({Eigen::Vector3d(7.5, 1.5, 6.5), plate, cls});
  ASSERT_EQ(onboard_->label({7, 1, 1}), map::Label::kObstacle);
  ASSERT_EQ(onboard_->label({6, 1, 1}), map::Label::kFree);
  ASSERT_NE(onboard_->surfaceFaces({7, 1, 1}) & (1u << static_cast<int>(map::Face::kNegX)), 0u);
  const LeftoverReasons refused = classify(narrow, false, &polar, px, {2, 1, 1}, kClearanceM);
  EXPECT_EQ(refused.map_refused, 1u);
  EXPECT_EQ(total(refused), 1u);
  // Kept only 0.05 m from where the surface may run on, every sample is more than that from voxel 6.
  EXPECT_EQ(classify(narrow, false, &polar, px, {2, 1, 1}, 0.05).map_ok, 1u);
}

TEST_F(Leftovers, PositionsInABayTheVehicleCannotGetIntoAreUnreachable) {
  // The truth grows a bay of obstacle walls (0.3 m thick; the onboard map never saw them) in front
  // of the cube's +x face: a frame round the face at x = 3.0-3.3, walls to y = -2 and 5, z = -2
  // and 5, an end wall at x = 9.0-9.3 with a window of w x w m (y and z from 0.9). A 1.2 m window
  // leaves one voxel free across it, so the bay is no enclosed solid to the truth; but the
  // vehicle with its 0.5 m clearance does not fit through: the face's positions are unreachable.
  // Through a 3.2 m one they are plannable again.
  auto caged = [&](double w) {
    World world;
    MeshBuilder cube;
    cube.box(Vec3(1.5, 1.5, 1.5), Vec3(1.45, 1.45, 1.45));
    world.addTriangles(cube.triangles());
    MeshBuilder walls(SurfaceTag::kObstacle);
    auto slab = [&](const Vec3& lo, const Vec3& hi) { walls.box(0.5 * (lo + hi), 0.5 * (hi - lo)); };
    slab({3.0, -2.3, -2.3}, {3.3, 0.0, 5.3});   // frame: -y of the face
    slab({3.0, 3.0, -2.3}, {3.3, 5.3, 5.3});    // +y
    slab({3.0, 0.0, -2.3}, {3.3, 3.0, 0.0});    // -z
    slab({3.0, 0.0, 3.0}, {3.3, 3.0, 5.3});     // +z
    slab({3.3, -2.3, -2.3}, {9.0, -2.0, 5.3});  // side walls, floor, ceiling
    slab({3.3, 5.0, -2.3}, {9.0, 5.3, 5.3});
    slab({3.3, -2.0, -2.3}, {9.0, 5.0, -2.0});
    slab({3.3, -2.0, 5.0}, {9.0, 5.0, 5.3});
    const double top = 0.9 + w;
    slab({9.0, -2.3, -2.3}, {9.3, 0.9, 5.3});   // end wall round the window (y, z from 0.9 to 0.9 + w)
    slab({9.0, top, -2.3}, {9.3, 5.3, 5.3});
    slab({9.0, 0.9, -2.3}, {9.3, top, 0.9});
    slab({9.0, 0.9, top}, {9.3, top, 5.3});
    world.addTriangles(walls.triangles());
    world.build();
    auto g = VoxelGrid::build(world, {});
    EXPECT_TRUE(g) << g.error();
    truth_.emplace(std::move(*g));
    ASSERT_EQ(truth_->state({3, 1, 1}), VoxelState::kFree);
    ASSERT_EQ(truth_->state({6, 1, 1}), VoxelState::kFree) << "the bay is open at the voxels' scale, not filled";
  };
  auto px = [](const VoxelFace& f) { return f.dir == FaceDir::kPosX; };
  caged(1.2);
  const LeftoverReasons shut = classify(ViewParams{}, false, nullptr, px);
  EXPECT_EQ(shut.unreachable, 1u);
  EXPECT_EQ(total(shut), 1u);
  caged(3.2);
  const LeftoverReasons open = classify(ViewParams{}, false, nullptr, px);
  EXPECT_EQ(open.map_ok, 1u);
  EXPECT_EQ(total(open), 1u);
}

}  // namespace
}  // namespace gatsbi::sitl
