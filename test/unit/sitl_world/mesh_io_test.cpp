#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "tools/sitl/world/mesh_io.hpp"
#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace gatsbi::sitl {
namespace {
namespace fs = std::filesystem;

std::vector<Triangle> cubeTriangles(double half) {
  MeshBuilder m;
  m.box(Vec3(0, 0, 0), Vec3(half, half, half));
  return m.triangles();
}

fs::path tempDir() {
  const fs::path d = fs::temp_directory_path() / ("gatsbi_sitl_world_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

void writeFile(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

TEST(Stl, BinaryRoundTrip) {
  const auto tris = cubeTriangles(1.0);
  const auto bytes = binaryStl(tris, "solid pretending to be ascii");  // "solid" in a binary header
  const StlParse p = parseStl(bytes);
  ASSERT_EQ(p.error, StlError::kNone) << p.detail;
  EXPECT_FALSE(p.ascii);
  EXPECT_EQ(p.triangles.size(), 12u);
}

TEST(Stl, Ascii) {
  const std::string text =
      "solid tri\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n"
      "  endloop\n endfacet\n  FACET NORMAL 0 0 1 OUTER LOOP VERTEX 1e0 0 0 VERTEX 1 1 0 VERTEX 0 1 0 ENDLOOP ENDFACET\n"
      "endsolid tri\n";
  const StlParse p = parseStl(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
  ASSERT_EQ(p.error, StlError::kNone) << p.detail;
  EXPECT_TRUE(p.ascii);
  ASSERT_EQ(p.triangles.size(), 2u);
  EXPECT_DOUBLE_EQ(p.triangles[1].b_enu_m.y(), 1.0);
}

StlParse parseText(const std::string& s) {
  return parseStl(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
}

TEST(Stl, MalformedFilesAreRefusedWithAReason) {
  auto bytes = binaryStl(cubeTriangles(1.0), "x");
  // Truncated.
  auto cut = bytes;
  cut.resize(cut.size() - 7);
  EXPECT_EQ(parseStl(cut).error, StlError::kCountMismatch);
  // Too short.
  EXPECT_EQ(parseStl(std::vector<std::uint8_t>(40, 0)).error, StlError::kTooShort);
  // Absurd triangle count in the header.
  auto absurd = bytes;
  absurd[80] = absurd[81] = absurd[82] = absurd[83] = 0xFF;
  const StlParse a = parseStl(absurd);
  EXPECT_EQ(a.error, StlError::kTooManyTriangles);
  EXPECT_NE(a.detail.find("4294967295"), std::string::npos);
  // Empty.
  std::vector<std::uint8_t> empty(84, 0);
  EXPECT_EQ(parseStl(empty).error, StlError::kEmpty);
  // NaN and huge coordinates.
  auto nan = bytes;
  const float f = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan.data() + 84 + 12, &f, 4);
  EXPECT_EQ(parseStl(nan).error, StlError::kNonFinite);
  auto huge = bytes;
  const float big = 1e9f;
  std::memcpy(huge.data() + 84 + 50 * 3 + 16, &big, 4);
  EXPECT_EQ(parseStl(huge).error, StlError::kCoordinateTooLarge);
  // ASCII syntax errors name the line.
  const StlParse s = parseText("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zero\n");
  EXPECT_EQ(s.error, StlError::kAsciiSyntax);
  EXPECT_NE(s.detail.find("line 4"), std::string::npos) << s.detail;
  EXPECT_EQ(parseText("solid x\nendsolid x\n").error, StlError::kEmpty);
  EXPECT_EQ(parseText("solid x\nfacet normal 0 0 1\n").error, StlError::kAsciiSyntax);
  EXPECT_EQ(parseText("solid x\nfacet normal 0 0 1 outer loop vertex 0 0 nan vertex 1 0 0 vertex 0 1 0 endloop endfacet endsolid").error,
            StlError::kNonFinite);
  MeshLimits few;
  few.max_triangles = 5;
  EXPECT_EQ(parseStl(bytes, few).error, StlError::kTooManyTriangles);
}

TEST(MeshFiles, BadFilesAreRefusedWithReasons) {
  const fs::path d = tempDir();
  EXPECT_NE(loadMeshFile((d / "missing.stl").string(), UpAxis::kZ).error().find("no such"), std::string::npos);
  writeFile(d / "garbage.stl", std::string("this is not an stl file at all, just words and more words .......") +
                                   std::string(40, 'x'));
  const auto g = loadMeshFile((d / "garbage.stl").string(), UpAxis::kZ);
  ASSERT_FALSE(g);
  EXPECT_NE(g.error().find("bad STL"), std::string::npos) << g.error();
  writeFile(d / "empty.obj", std::string("# nothing\n"));
  EXPECT_FALSE(loadMeshFile((d / "empty.obj").string(), UpAxis::kZ));
  writeFile(d / "nan.obj", std::string("v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n"));
  EXPECT_FALSE(loadMeshFile((d / "nan.obj").string(), UpAxis::kZ));
  writeFile(d / "huge.obj", std::string("v 0 0 0\nv 1e12 0 0\nv 0 1 0\nf 1 2 3\n"));
  const auto h = loadMeshFile((d / "huge.obj").string(), UpAxis::kZ);
  ASSERT_FALSE(h);
  EXPECT_NE(h.error().find("beyond"), std::string::npos) << h.error();
  writeFile(d / "flat.obj", std::string("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"));
  EXPECT_FALSE(loadMeshFile((d / "flat.obj").string(), UpAxis::kZ));
  const auto u = buildScene("no_such_scene");
  ASSERT_FALSE(u);
  EXPECT_NE(u.error().find("arch_bridge"), std::string::npos);  // lists the built-in names
  fs::remove_all(d);
}

TEST(MeshFiles, ObjPlyAndUpAxis) {
  const fs::path d = tempDir();
  // A 2 × 4 × 6 box with its height along the file's y axis (a y-up file).
  const std::string obj =
      "v 0 0 0\nv 2 0 0\nv 2 6 0\nv 0 6 0\nv 0 0 4\nv 2 0 4\nv 2 6 4\nv 0 6 4\n"
      "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n";
  writeFile(d / "box.obj", obj);
  auto z = loadMeshFile((d / "box.obj").string(), UpAxis::kZ);
  ASSERT_TRUE(z) << z.error();
  EXPECT_EQ(z->triangles.size(), 12u);
  EXPECT_EQ(z->format, "obj");
  auto y = loadMeshFile((d / "box.obj").string(), UpAxis::kY);
  ASSERT_TRUE(y) << y.error();
  Aabb b;
  for (const Triangle& t : y->triangles) {
    b.extend(t.a_enu_m);
    b.extend(t.b_enu_m);
    b.extend(t.c_enu_m);
  }
  // (x, y, z) → (x, −z, y): height 6 along world z, depth 4 along −y.
  EXPECT_NEAR(b.max_enu_m.z(), 6.0, 1e-9);
  EXPECT_NEAR(b.min_enu_m.y(), -4.0, 1e-9);
  EXPECT_NEAR(b.max_enu_m.y(), 0.0, 1e-9);
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n3 0 0\n3 3 0\n0 3 1\n3 0 1 2\n3 0 2 3\n";
  writeFile(d / "quad.ply", ply);
  auto p = loadMeshFile((d / "quad.ply").string(), UpAxis::kZ);
  ASSERT_TRUE(p) << p.error();
  EXPECT_EQ(p->triangles.size(), 2u);
  // A mesh file as a scene: ground plane at its lowest z.
  SceneOptions so;
  so.up = UpAxis::kY;
  auto s = buildScene((d / "box.obj").string(), so);
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->name, "box");
  EXPECT_DOUBLE_EQ(s->ground_z_m, 0.0);
  EXPECT_EQ(s->world.countTagged(SurfaceTag::kObstacle), 2u);
  EXPECT_EQ(s->world.countTagged(SurfaceTag::kInfrastructure), 12u);
  fs::remove_all(d);
}

// Both shared scenes load, voxelise, and have inspectable faces.
struct SharedScene {
  const char* file;
  UpAxis up;
};
class SharedScenes : public ::testing::TestWithParam<SharedScene> {};

TEST_P(SharedScenes, LoadAndVoxelise) {
  const std::string path = std::string(GATSBI_SHARED_DIR) + "/data/scenes/" + GetParam().file;
  SceneOptions so;
  so.up = GetParam().up;
  Result<Scene> s = buildScene(path, so);
  ASSERT_TRUE(s) << s.error();
  EXPECT_GT(s->world.countTagged(SurfaceTag::kInfrastructure), 100u);
  Result<VoxelGrid> g = VoxelGrid::build(s->world, {});
  ASSERT_TRUE(g) << g.error();
  const auto faces = g->exposedFaces();
  const auto insp = computeInspectable(*g, faces);
  const VoxelCounts c = countInspectable(*g, faces, insp);
  std::printf("[ shared ] %s (%s): %zu triangles, %zu infrastructure voxels (1 m), %zu surface, %zu exposed faces, "
              "%zu inspectable voxels, %zu enclosed\n",
              GetParam().file, s->source.c_str(), s->world.triangles().size(), c.infrastructure_voxels, c.surface_voxels,
              c.exposed_faces, c.inspectable_voxels, g->count(VoxelState::kEnclosed));
  EXPECT_GT(c.infrastructure_voxels, 50u);
  EXPECT_GT(c.inspectable_voxels, 20u);
}
INSTANTIATE_TEST_SUITE_P(Files, SharedScenes,
                         ::testing::Values(SharedScene{"meshFlat.stl", UpAxis::kZ},
                                           SharedScene{"inspection_world.dae", UpAxis::kZ}));

}  // namespace
}  // namespace gatsbi::sitl
