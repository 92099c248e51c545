#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tools/sitl/world/mesh_io.hpp"
#include "tools/sitl/world/rng.hpp"
#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/world.hpp"

namespace gatsbi::sitl {
namespace {

World unitBoxWorld() {
  MeshBuilder m;
  m.box(Vec3(5, 0, 0), Vec3(1, 1, 1));  // x in [4, 6]
  m.setTag(SurfaceTag::kObstacle);
  m.box(Vec3(0, 5, 0), Vec3(1, 1, 1));  // y in [4, 6]
  World w;
  w.addTriangles(m.triangles());
  w.build();
  return w;
}

TEST(World, ClosestHitDistanceTagAndNormal) {
  const World w = unitBoxWorld();
  RayHit h = w.raycast(Vec3::Zero(), Vec3::UnitX(), 100);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance_m, 4.0, 1e-9);
  EXPECT_EQ(h.tag, SurfaceTag::kInfrastructure);
  EXPECT_NEAR(h.normal_enu.x(), -1.0, 1e-9);  // faces the origin
  h = w.raycast(Vec3::Zero(), Vec3::UnitY(), 100);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance_m, 4.0, 1e-9);
  EXPECT_EQ(h.tag, SurfaceTag::kObstacle);
  EXPECT_FALSE(w.raycast(Vec3::Zero(), Vec3::UnitZ(), 100).hit);
  EXPECT_FALSE(w.raycast(Vec3::Zero(), Vec3::UnitX(), 3.9).hit);  // beyond max range
  // From inside the box the far wall is hit.
  h = w.raycast(Vec3(5, 0, 0), Vec3::UnitX(), 100);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance_m, 1.0, 1e-9);
}

TEST(World, SegmentBlocked) {
  const World w = unitBoxWorld();
  EXPECT_TRUE(w.segmentBlocked(Vec3::Zero(), Vec3(10, 0, 0)));
  EXPECT_FALSE(w.segmentBlocked(Vec3::Zero(), Vec3(3.9, 0, 0)));
  EXPECT_FALSE(w.segmentBlocked(Vec3(0, 0, 2), Vec3(10, 0, 2)));
}

TEST(World, DropsBadTrianglesAndCounts) {
  World w;
  w.addTriangle({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)});  // zero area
  w.addTriangle({Vec3(0, 0, NAN), Vec3(1, 0, 0), Vec3(0, 1, 0)});
  w.addTriangle({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)});
  EXPECT_EQ(w.triangles().size(), 1u);
  EXPECT_EQ(w.droppedTriangles(), 2u);
}

// The BVH must return exactly what brute force over every triangle returns.
TEST(World, BvhMatchesBruteForceOnAScene) {
  Result<Scene> s = buildScene("truss_bridge");
  ASSERT_TRUE(s) << s.error();
  const World& w = s->world;
  SplitMix64 rng(7);
  int hits = 0;
  for (int n = 0; n < 400; ++n) {
    const Vec3 o(rng.uniform(-30, 30), rng.uniform(-15, 15), rng.uniform(1, 15));
    Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    d.normalize();
    double best = 100;
    bool any = false;
    for (const Triangle& t : w.triangles()) {
      const Vec3 e1 = t.b_enu_m - t.a_enu_m, e2 = t.c_enu_m - t.a_enu_m;
      const Vec3 p = d.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-15) continue;
      const Vec3 tv = o - t.a_enu_m;
      const double u = tv.dot(p) / det;
      if (u < 0 || u > 1) continue;
      const Vec3 q = tv.cross(e1);
      const double v = d.dot(q) / det;
      if (v < 0 || u + v > 1) continue;
      const double dist = e2.dot(q) / det;
      if (dist > 1e-9 && dist <= best) {
        best = dist;
        any = true;
      }
    }
    const RayHit h = w.raycast(o, d, 100);
    ASSERT_EQ(h.hit, any) << "ray " << n;
    if (any) {
      EXPECT_NEAR(h.distance_m, best, 1e-9) << "ray " << n;
      ++hits;
    }
  }
  EXPECT_GT(hits, 100);
}

// Distance to a triangle another way: the face when the projection falls inside, else the
// nearest of the three edges.
double referenceDistance(const Vec3& p, const Triangle& t) {
  const Vec3 a = t.a_enu_m, b = t.b_enu_m, c = t.c_enu_m;
  const auto segment = [&](const Vec3& u, const Vec3& v) {
    const Vec3 e = v - u;
    const double s = std::clamp((p - u).dot(e) / e.squaredNorm(), 0.0, 1.0);
    return (p - (u + s * e)).norm();
  };
  double best = std::min({segment(a, b), segment(b, c), segment(c, a)});
  const Vec3 n = (b - a).cross(c - a).normalized();
  const Vec3 q = p - n * n.dot(p - a);
  const bool inside = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 && (a - c).cross(q - c).dot(n) >= 0;
  if (inside) best = std::min(best, std::abs(n.dot(p - a)));
  return best;
}

TEST(World, DistanceToSurfaceOnBoxesAndAgainstBruteForce) {
  const World w = unitBoxWorld();
  SurfaceTag tag = SurfaceTag::kNone;
  EXPECT_NEAR(w.distanceToSurface({8, 0, 0}, 10, &tag), 2.0, 1e-12);
  EXPECT_EQ(tag, SurfaceTag::kInfrastructure);
  EXPECT_NEAR(w.distanceToSurface({7, 0, 2}, 10), std::sqrt(2.0), 1e-12);  // the box's edge
  EXPECT_NEAR(w.distanceToSurface({0, 8, 0}, 10, &tag), 2.0, 1e-12);
  EXPECT_EQ(tag, SurfaceTag::kObstacle);
  EXPECT_NEAR(w.distanceToSurface({5, 0, 0}, 10), 1.0, 1e-12);  // inside: to the nearest wall
  EXPECT_EQ(w.distanceToSurface({50, 50, 50}, 3, &tag), 3.0);  // nothing within reach
  EXPECT_EQ(tag, SurfaceTag::kNone);

  Result<Scene> s = buildScene("truss_bridge");
  ASSERT_TRUE(s) << s.error();
  SplitMix64 rng(11);
  for (int n = 0; n < 200; ++n) {
    const Vec3 p(rng.uniform(-30, 30), rng.uniform(-15, 15), rng.uniform(0.5, 15));
    double best = 6.0;
    for (const Triangle& t : s->world.triangles()) best = std::min(best, referenceDistance(p, t));
    EXPECT_NEAR(s->world.distanceToSurface(p, 6.0), best, 1e-9) << "point " << n;
  }
}

TEST(World, InfrastructureStlRoundTrips) {
  const World w = unitBoxWorld();
  const std::vector<std::uint8_t> bytes = w.infrastructureStl();
  ASSERT_EQ(bytes.size(), 84u + 50u * 12u);  // only the infrastructure box
  const StlParse p = parseStl(bytes);
  ASSERT_EQ(p.error, StlError::kNone) << p.detail;
  ASSERT_EQ(p.triangles.size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    EXPECT_NEAR((p.triangles[i].a_enu_m - w.triangles()[i].a_enu_m).norm(), 0, 1e-6);
    EXPECT_NEAR((p.triangles[i].c_enu_m - w.triangles()[i].c_enu_m).norm(), 0, 1e-6);
  }
}

TEST(World, GroundPlaneCoversTheSceneWithMargin) {
  World w = unitBoxWorld();
  w.addGroundPlane(-1.0, 10.0);
  w.build();
  const RayHit h = w.raycast(Vec3(-10.5, -10.5, 5), -Vec3::UnitZ(), 100);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.tag, SurfaceTag::kObstacle);
  EXPECT_NEAR(h.distance_m, 6.0, 1e-9);
}

}  // namespace
}  // namespace gatsbi::sitl
