#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace gatsbi::sitl {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

World worldOf(MeshBuilder& m) {
  World w;
  w.addTriangles(m.triangles());
  w.build();
  return w;
}

TEST(Voxels, OctomapAlignedHalfOpenIndexing) {
  // A plane exactly on z = 2 lands in layer k = 2 (as floor(2 / 1) would put a point there).
  MeshBuilder m;
  m.quad(Vec3(0.2, 0.2, 2), Vec3(0.8, 0.2, 2), Vec3(0.8, 0.8, 2), Vec3(0.2, 0.8, 2));
  const World w = worldOf(m);
  auto g = VoxelGrid::build(w, {});
  ASSERT_TRUE(g) << g.error();
  ASSERT_EQ(g->infrastructureVoxels().size(), 1u);
  EXPECT_EQ(g->infrastructureVoxels()[0], (VoxelKey{0, 0, 2}));
  EXPECT_EQ(g->keyOf(Vec3(-0.01, 0.0, 0.99)), (VoxelKey{-1, 0, 0}));
  EXPECT_EQ(g->centreOf({1, -2, 3}), Vec3(1.5, -1.5, 3.5));
  EXPECT_EQ(g->faceCentre({{1, 1, 1}, FaceDir::kNegY}), Vec3(1.5, 1.0, 1.5));
  // Half a metre resolution.
  VoxeliseOptions o;
  o.resolution_m = 0.5;
  auto h = VoxelGrid::build(w, o);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->infrastructureVoxels().size(), 4u);  // 0.2..0.8 spans two cells each way
  for (const VoxelKey& k : h->infrastructureVoxels()) EXPECT_EQ(k.k, 4);
}

TEST(Voxels, ClosedBoxShellEnclosedInteriorAndExposedFaces) {
  MeshBuilder m;
  m.box(Vec3(2.5, 2.5, 2.5), Vec3(2.25, 2.25, 2.25));  // [0.25, 4.75]³ → voxels 0..4
  const World w = worldOf(m);
  auto g = VoxelGrid::build(w, {});
  ASSERT_TRUE(g) << g.error();
  EXPECT_EQ(g->infrastructureVoxels().size(), 98u);  // 5³ − 3³
  EXPECT_EQ(g->count(VoxelState::kEnclosed), 27u);
  EXPECT_EQ(g->state({2, 2, 2}), VoxelState::kEnclosed);
  const auto faces = g->exposedFaces();
  EXPECT_EQ(faces.size(), 150u);  // 6 sides × 25, no face towards the sealed inside
  // Without filling, the inner faces count too.
  VoxeliseOptions o;
  o.fill_enclosed = false;
  auto open = VoxelGrid::build(w, o);
  ASSERT_TRUE(open);
  EXPECT_EQ(open->exposedFaces().size(), 150u + 54u);
  // Every outer face of a box floating in free space is inspectable.
  const auto insp = computeInspectable(*g, faces);
  const VoxelCounts c = countInspectable(*g, faces, insp);
  EXPECT_EQ(c.inspectable_faces, 150u);
  EXPECT_EQ(c.inspectable_voxels, 98u);
  for (std::size_t i = 0; i < faces.size(); ++i) {
    ASSERT_TRUE(insp[i].inspectable);
    const Vec3 axis = (g->faceCentre(faces[i]) - insp[i].witness_enu_m).normalized();
    EXPECT_TRUE(faceInspectedBy(*g, faces[i], insp[i].witness_enu_m, axis, {}));
    EXPECT_TRUE(g->positionFree(insp[i].witness_enu_m, 0.5));
  }
}

TEST(Voxels, InfrastructureWinsAndGroundHidesBottomFaces) {
  MeshBuilder m;
  m.box(Vec3(0.5, 0.5, 1.0), Vec3(0.25, 0.25, 1.0));  // a post standing on the ground, voxels (0,0,0..1)
  World w;
  w.addTriangles(m.triangles());
  w.addGroundPlane(0.0, 10.0);
  w.build();
  auto g = VoxelGrid::build(w, {});
  ASSERT_TRUE(g) << g.error();
  EXPECT_EQ(g->state({0, 0, 0}), VoxelState::kInfrastructure);  // shares its cell with the ground
  EXPECT_EQ(g->state({3, 3, 0}), VoxelState::kObstacle);
  EXPECT_EQ(g->state({3, 3, -1}), VoxelState::kEnclosed);  // below the ground
  EXPECT_EQ(g->state({3, 3, 1}), VoxelState::kFree);
  const auto faces = g->exposedFaces();
  // Voxel (0,0,0): its four sides face ground voxels → not exposed; voxel (0,0,2) holds the top (z = 2).
  for (const VoxelFace& f : faces) EXPECT_NE(f.voxel.k, 0) << faceName(f.dir);
  EXPECT_EQ(g->infrastructureVoxels().size(), 3u);
  const auto ground = g->voxelsIn(VoxelState::kObstacle);
  EXPECT_EQ(ground.size(), g->count(VoxelState::kObstacle));
  for (const VoxelKey& v : ground) EXPECT_EQ(v.k, 0);
  EXPECT_TRUE(std::is_sorted(ground.begin(), ground.end()));
}

TEST(Voxels, InspectionRule) {
  MeshBuilder m;
  m.box(Vec3(0.5, 0.5, 5.5), Vec3(0.3, 0.3, 0.3));  // one voxel (0,0,5)
  m.setTag(SurfaceTag::kObstacle);
  m.box(Vec3(0.5, 8.5, 5.5), Vec3(0.3, 0.3, 0.3));  // a blocker 8 m along +y, voxel (0,8,5)
  const World w = worldOf(m);
  auto g = VoxelGrid::build(w, {});
  ASSERT_TRUE(g);
  const VoxelFace px{{0, 0, 5}, FaceDir::kPosX};
  const Vec3 c = g->faceCentre(px);  // (1, 0.5, 5.5)
  double d = 0, a = 0;
  EXPECT_TRUE(faceInspectedBy(*g, px, c + Vec3(3, 0, 0), -Vec3::UnitX(), {}, &d, &a));
  EXPECT_NEAR(d, 3.0, 1e-12);
  EXPECT_NEAR(a, 0.0, 1e-9);
  EXPECT_FALSE(faceInspectedBy(*g, px, c + Vec3(1.5, 0, 0), -Vec3::UnitX(), {}));  // too close
  EXPECT_FALSE(faceInspectedBy(*g, px, c + Vec3(5.5, 0, 0), -Vec3::UnitX(), {}));  // too far
  const Vec3 off = c + 3.0 * Vec3(std::cos(25 * kDeg), std::sin(25 * kDeg), 0);
  EXPECT_FALSE(faceInspectedBy(*g, px, off, (c - off).normalized(), {}));  // outside the 20° cone
  const Vec3 in_cone = c + 3.0 * Vec3(std::cos(15 * kDeg), std::sin(15 * kDeg), 0);
  EXPECT_TRUE(faceInspectedBy(*g, px, in_cone, (c - in_cone).normalized(), {}));
  // Axis 35° away from the face: outside the 30° half FOV.
  const Vec3 p = c + Vec3(3, 0, 0);
  const Vec3 axis_off = Vec3(-std::cos(35 * kDeg), std::sin(35 * kDeg), 0);
  EXPECT_FALSE(faceInspectedBy(*g, px, p, axis_off, {}));
  // Line of sight: the +y face seen from behind the blocker.
  const VoxelFace py{{0, 0, 5}, FaceDir::kPosY};
  const Vec3 cy = g->faceCentre(py);
  EXPECT_TRUE(faceInspectedBy(*g, py, cy + Vec3(0, 4, 0), -Vec3::UnitY(), {}));
  ViewParams far;
  far.max_m = 12;
  EXPECT_FALSE(faceInspectedBy(*g, py, cy + Vec3(0, 9, 0), -Vec3::UnitY(), far));
  // Pictures cover exactly the faces the rule accepts.
  const auto faces = g->exposedFaces();
  const auto covered = facesCoveredByPicture(*g, faces, c + Vec3(3, 0, 0), -Vec3::UnitX(), {});
  ASSERT_EQ(covered.size(), 1u);
  EXPECT_EQ(faces[covered[0]], px);
}

TEST(Voxels, FaceInAGapTooNarrowIsNotInspectable) {
  // Two walls 1 m apart: the faces towards the gap cannot be seen from 2–5 m along the normal.
  MeshBuilder m;
  m.box(Vec3(0.5, 5, 5), Vec3(0.4, 4.4, 4.4));
  m.box(Vec3(2.5, 5, 5), Vec3(0.4, 4.4, 4.4));
  const World w = worldOf(m);
  auto g = VoxelGrid::build(w, {});
  ASSERT_TRUE(g);
  const auto faces = g->exposedFaces();
  const auto insp = computeInspectable(*g, faces);
  std::size_t gap_faces = 0;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const bool into_gap = (faces[i].voxel.i == 0 && faces[i].dir == FaceDir::kPosX) ||
                          (faces[i].voxel.i == 2 && faces[i].dir == FaceDir::kNegX);
    if (into_gap && faces[i].voxel.j > 2 && faces[i].voxel.j < 7 && faces[i].voxel.k > 2 && faces[i].voxel.k < 7) {
      ++gap_faces;
      EXPECT_FALSE(insp[i].inspectable);
    }
  }
  EXPECT_GT(gap_faces, 10u);
}

TEST(Voxels, RefusesAbsurdGrids) {
  MeshBuilder m;
  m.box(Vec3(0, 0, 0), Vec3(5000, 5000, 10));
  const World w = worldOf(m);
  VoxeliseOptions o;
  o.resolution_m = 0.1;
  auto g = VoxelGrid::build(w, o);
  ASSERT_FALSE(g);
  EXPECT_NE(g.error().find("coarser"), std::string::npos);
  o.resolution_m = 0;
  EXPECT_FALSE(VoxelGrid::build(w, o));
}

}  // namespace
}  // namespace gatsbi::sitl
