#pragma once
// Scenes: seven procedural inspection scenes after the paper's evaluation (arch, covered,
// box-girder, iron truss and steel bridges, silo, chemical plant), or a mesh file. Every scene has
// a ground plane; structures are tagged infrastructure, ground, hills, trees and rack supports
// obstacle.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tools/sitl/world/mesh_io.hpp"
#include "tools/sitl/world/result.hpp"
#include "tools/sitl/world/world.hpp"

namespace gatsbi::sitl {

inline constexpr std::string_view kDefaultSceneName = "arch_bridge";

struct SceneInfo {
  std::string_view name;
  std::string_view description;
};
std::span<const SceneInfo> builtInScenes();
bool isBuiltInScene(std::string_view name);

struct SceneOptions {
  std::uint64_t seed = 1;
  UpAxis up = UpAxis::kZ;        // mesh files only
  double ground_margin_m = 40.0; // the ground plane extends this far beyond the scene's box
  MeshLimits limits;
};

struct Scene {
  std::string name;    // built-in name, or the mesh file's stem
  std::string source;  // "procedural" or the mesh format ("stl-binary", "collada", …)
  World world;         // built (BVH ready)
  double ground_z_m = 0;
  Vec3 home_enu_m = Vec3::Zero();  // a free take-off spot on the ground near the structure
};

// A built-in name (see builtInScenes()) or a path to a mesh file. Same name + seed → same scene.
Result<Scene> buildScene(const std::string& name_or_path, const SceneOptions& options = {});

// Triangle soup helpers the generators use; public so tests and tools can make small worlds.
class MeshBuilder {
 public:
  explicit MeshBuilder(SurfaceTag tag = SurfaceTag::kInfrastructure) : tag_(tag) {}
  void setTag(SurfaceTag tag) { tag_ = tag; }
  // A box with half extents `half` in its own frame, rotated by yaw about z, centred at `centre`.
  void box(const Vec3& centre, const Vec3& half, double yaw_rad = 0.0);
  // A beam of rectangular cross-section from a to b (width across, height in the plane that
  // contains the beam and the world's z axis; a vertical beam takes x as "up").
  void beam(const Vec3& a, const Vec3& b, double width_m, double height_m);
  // A closed cylinder (caps optional) from base along the unit axis.
  void cylinder(const Vec3& base, const Vec3& axis_unit, double radius_m, double length_m, int segments,
                bool caps = true);
  void cone(const Vec3& base, const Vec3& apex, double radius_m, int segments, bool cap = true);
  // A triangulated height field z = f(x, y) over [x0, x1] × [y0, y1] with the given cell size.
  template <class F>
  void heightField(double x0, double x1, double y0, double y1, double cell_m, F&& f);
  void triangle(const Vec3& a, const Vec3& b, const Vec3& c) { out_.push_back({a, b, c, tag_}); }
  void quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    triangle(a, b, c);
    triangle(a, c, d);
  }
  std::vector<Triangle>& triangles() { return out_; }

 private:
  SurfaceTag tag_;
  std::vector<Triangle> out_;
};

template <class F>
void MeshBuilder::heightField(double x0, double x1, double y0, double y1, double cell_m, F&& f) {
  const int nx = std::max(1, static_cast<int>((x1 - x0) / cell_m + 0.5));
  const int ny = std::max(1, static_cast<int>((y1 - y0) / cell_m + 0.5));
  auto at = [&](int i, int j) {
    const double x = x0 + (x1 - x0) * i / nx, y = y0 + (y1 - y0) * j / ny;
    return Vec3(x, y, f(x, y));
  };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) quad(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
}

}  // namespace gatsbi::sitl
