// libFuzzer harness: the SITL world's own STL reader (binary and ASCII) and mesh checks, and a
// World built from whatever it accepts. Assimp's formats are assimp's to fuzz, not ours.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "tools/sitl/world/mesh_io.hpp"
#include "tools/sitl/world/world.hpp"

namespace {
namespace s = gatsbi::sitl;

void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  s::MeshLimits limits;
  limits.max_triangles = 20'000;  // keeps each run fast; the limit path is exercised too
  const s::StlParse p = s::parseStl(std::span<const std::uint8_t>(data, size), limits);
  if (p.error != s::StlError::kNone) {
    check(p.triangles.empty());
    check(!p.detail.empty());
    return 0;
  }
  check(!p.triangles.empty() && p.triangles.size() <= limits.max_triangles);
  for (const s::Triangle& t : p.triangles) {
    for (const s::Vec3* v : {&t.a_enu_m, &t.b_enu_m, &t.c_enu_m}) {
      check(v->allFinite());
      check(v->cwiseAbs().maxCoeff() <= limits.max_abs_coordinate_m);
    }
  }
  const s::Result<bool> mesh_ok = s::checkMesh(p.triangles, limits);
  s::World w;
  w.addTriangles(p.triangles);
  if (mesh_ok) w.addGroundPlane(w.aabb().empty() ? 0.0 : w.aabb().min_enu_m.z(), 5.0);
  w.build();
  // A few rays through the box: hits must lie inside it and at most at the range asked.
  if (!w.aabb().empty()) {
    const s::Vec3 c = w.aabb().centre_enu_m();
    const double r = w.aabb().size_m().norm() + 1.0;
    const s::Vec3 dirs[3] = {s::Vec3::UnitX(), -s::Vec3::UnitZ(), s::Vec3(1, 1, 1).normalized()};
    for (const s::Vec3& d : dirs) {
      const s::RayHit h = w.raycast(c - r * d, d, 2 * r);
      if (h.hit) check(h.distance_m > 0 && h.distance_m <= 2 * r && h.triangle < w.triangles().size());
    }
  }
  return 0;
}
