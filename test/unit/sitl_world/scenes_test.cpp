#include <gtest/gtest.h>

#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace gatsbi::sitl {
namespace {

class BuiltInScenes : public ::testing::TestWithParam<std::string> {};

TEST_P(BuiltInScenes, BuildsWithPaperLikeSizes) {
  Result<Scene> s = buildScene(GetParam());
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->source, "procedural");
  EXPECT_TRUE(s->world.built());
  EXPECT_GT(s->world.countTagged(SurfaceTag::kInfrastructure), 20u);
  EXPECT_GE(s->world.countTagged(SurfaceTag::kObstacle), 2u);  // the ground at least
  // The ground plane lies under everything, at z = 0, and reaches past the structure.
  const RayHit down = s->world.raycast(s->home_enu_m + Vec3(0, 0, 0.5), -Vec3::UnitZ(), 50);
  ASSERT_TRUE(down.hit);
  EXPECT_EQ(down.tag, SurfaceTag::kObstacle);
  const Aabb& infra = s->world.infrastructureAabb();
  const double longest = infra.size_m().maxCoeff();
  EXPECT_GT(longest, 10.0);
  EXPECT_LT(longest, 80.0);
  Result<VoxelGrid> g = VoxelGrid::build(s->world, {});
  ASSERT_TRUE(g) << g.error();
  const auto faces = g->exposedFaces();
  const auto insp = computeInspectable(*g, faces);
  const VoxelCounts c = countInspectable(*g, faces, insp);
  std::printf("[ scene  ] %-18s %6zu triangles  %4zu infra voxels  %4zu surface  %5zu faces  %4zu inspectable voxels  "
              "extent %.0f×%.0f×%.0f m\n",
              GetParam().c_str(), s->world.triangles().size(), c.infrastructure_voxels, c.surface_voxels, c.exposed_faces,
              c.inspectable_voxels, infra.size_m().x(), infra.size_m().y(), infra.size_m().z());
  EXPECT_GE(c.infrastructure_voxels, 200u);  // "hundreds of 1 m voxels"
  EXPECT_LE(c.infrastructure_voxels, 6000u);
  EXPECT_GT(c.inspectable_voxels, c.surface_voxels / 2);
  // The take-off spot is free.
  EXPECT_TRUE(g->positionFree(s->home_enu_m + Vec3(0, 0, 2.0), 0.5));
}

TEST_P(BuiltInScenes, SameSeedSameSceneOtherSeedOtherScene) {
  SceneOptions a, b;
  a.seed = b.seed = 42;
  auto s1 = buildScene(GetParam(), a);
  auto s2 = buildScene(GetParam(), b);
  ASSERT_TRUE(s1 && s2);
  EXPECT_EQ(s1->world.infrastructureStl(), s2->world.infrastructureStl());
  ASSERT_EQ(s1->world.triangles().size(), s2->world.triangles().size());
  SceneOptions c;
  c.seed = 43;
  auto s3 = buildScene(GetParam(), c);
  ASSERT_TRUE(s3);
  bool differs = s3->world.triangles().size() != s1->world.triangles().size();
  for (std::size_t i = 0; !differs && i < s1->world.triangles().size(); ++i)
    differs = s1->world.triangles()[i].a_enu_m != s3->world.triangles()[i].a_enu_m;
  EXPECT_TRUE(differs);
}

std::vector<std::string> sceneNames() {
  std::vector<std::string> out;
  for (const SceneInfo& s : builtInScenes()) out.emplace_back(s.name);
  return out;
}
INSTANTIATE_TEST_SUITE_P(All, BuiltInScenes, ::testing::ValuesIn(sceneNames()));

TEST(Scenes, SevenNamesDefaultFirst) {
  ASSERT_EQ(builtInScenes().size(), 7u);
  EXPECT_EQ(builtInScenes()[0].name, kDefaultSceneName);
  for (const char* n : {"arch_bridge", "covered_bridge", "box_girder_bridge", "truss_bridge", "steel_bridge_hills", "silo",
                        "chemical_plant"})
    EXPECT_TRUE(isBuiltInScene(n)) << n;
}

TEST(Scenes, ObstaclesAreTagged) {
  // The chemical plant's rack supports and the trees are obstacles, the pipes infrastructure.
  auto s = buildScene("chemical_plant");
  ASSERT_TRUE(s);
  // A rack post stands at x = −19, y = ±1.6 (before the procedural scenes' offset off the grid).
  const Vec3 off(0.37, 0.29, 0.23);
  const RayHit post = s->world.raycast(Vec3(-19, -6, 2.5) + off, Vec3::UnitY(), 10);
  ASSERT_TRUE(post.hit);
  EXPECT_EQ(post.tag, SurfaceTag::kObstacle);
  const RayHit pipe = s->world.raycast(Vec3(0, 0, 12) + off, -Vec3::UnitZ(), 10);
  ASSERT_TRUE(pipe.hit);
  EXPECT_EQ(pipe.tag, SurfaceTag::kInfrastructure);
}

// Every solid the builder makes is wound outward (counter-clockwise seen from outside), so the
// STL the runner writes carries outward normals for an outside checker. For these convex solids
// each triangle's normal points away from the solid's centre, and the signed volume is positive.
void expectOutward(const std::vector<Triangle>& tris, const Vec3& centre, const char* what) {
  ASSERT_FALSE(tris.empty()) << what;
  double volume_m3 = 0;
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const Triangle& t = tris[i];
    const Vec3 mid = (t.a_enu_m + t.b_enu_m + t.c_enu_m) / 3.0;
    EXPECT_GT(t.normal().dot(mid - centre), 0.0) << what << " triangle " << i;
    volume_m3 += t.a_enu_m.dot(t.b_enu_m.cross(t.c_enu_m)) / 6.0;
  }
  EXPECT_GT(volume_m3, 0.0) << what;
}

TEST(MeshBuilder, SolidsAreWoundOutward) {
  const auto solid = [](auto&& make) {
    MeshBuilder m;
    make(m);
    return m.triangles();
  };
  expectOutward(solid([](MeshBuilder& m) { m.box(Vec3(1, 2, 3), Vec3(0.5, 1, 2), 0.3); }), Vec3(1, 2, 3), "box");
  expectOutward(solid([](MeshBuilder& m) { m.beam(Vec3(0, 0, 5), Vec3(6, 0, 5), 1.0, 0.5); }), Vec3(3, 0, 5),
                "horizontal beam");
  expectOutward(solid([](MeshBuilder& m) { m.beam(Vec3(0, 0, 0), Vec3(4, 3, 5), 0.4, 0.6); }), Vec3(2, 1.5, 2.5),
                "diagonal beam");
  expectOutward(solid([](MeshBuilder& m) { m.beam(Vec3(1, 1, 0), Vec3(1, 1, 6), 0.3, 0.3); }), Vec3(1, 1, 3),
                "vertical beam");
  expectOutward(solid([](MeshBuilder& m) { m.cylinder(Vec3(0, 0, 1), Vec3::UnitZ(), 2.0, 4.0, 16); }),
                Vec3(0, 0, 3), "upright cylinder");
  expectOutward(solid([](MeshBuilder& m) { m.cylinder(Vec3(-3, 2, 2), Vec3::UnitX(), 0.5, 6.0, 12); }),
                Vec3(0, 2, 2), "lying cylinder");
  expectOutward(solid([](MeshBuilder& m) { m.cone(Vec3(0, 0, 0), Vec3(0, 0, 3), 1.0, 12); }), Vec3(0, 0, 1),
                "cone");
}

}  // namespace
}  // namespace gatsbi::sitl
