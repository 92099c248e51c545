#pragma once
// The simulated world: triangles tagged infrastructure or obstacle, a BVH for ray casting (closest
// hit with its tag, or any hit on a segment), the bounding boxes, and export of the infrastructure
// surface as binary STL. World frame: ENU, metres, z up.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tools/sitl/world/result.hpp"

namespace gatsbi::sitl {

using Vec3 = Eigen::Vector3d;

enum class SurfaceTag : std::uint8_t { kNone = 0, kInfrastructure = 1, kObstacle = 2 };
const char* toString(SurfaceTag tag);

struct Triangle {
  Vec3 a_enu_m = Vec3::Zero();
  Vec3 b_enu_m = Vec3::Zero();
  Vec3 c_enu_m = Vec3::Zero();
  SurfaceTag tag = SurfaceTag::kInfrastructure;
  Vec3 normal() const;  // unit, right-handed winding (a, b, c); zero for a degenerate triangle
  double area_m2() const;
};

struct Aabb {
  Vec3 min_enu_m = Vec3::Constant(1e300);
  Vec3 max_enu_m = Vec3::Constant(-1e300);
  bool empty() const { return min_enu_m.x() > max_enu_m.x(); }
  void extend(const Vec3& p) {
    min_enu_m = min_enu_m.cwiseMin(p);
    max_enu_m = max_enu_m.cwiseMax(p);
  }
  void extend(const Aabb& b) {
    if (b.empty()) return;
    extend(b.min_enu_m);
    extend(b.max_enu_m);
  }
  Vec3 size_m() const { return empty() ? Vec3::Zero() : Vec3(max_enu_m - min_enu_m); }
  Vec3 centre_enu_m() const { return 0.5 * (min_enu_m + max_enu_m); }
};

struct RayHit {
  bool hit = false;
  double distance_m = 0;          // along the unit direction
  std::uint32_t triangle = 0;     // index into World::triangles()
  SurfaceTag tag = SurfaceTag::kNone;
  Vec3 point_enu_m = Vec3::Zero();
  Vec3 normal_enu = Vec3::Zero();  // unit geometric normal, facing the ray origin
};

struct RayStats {
  std::uint64_t rays = 0;
  std::uint64_t node_visits = 0;
  std::uint64_t triangle_tests = 0;
};

// Build once (addTriangle… then build()), then query from any number of threads: queries are const.
class World {
 public:
  // Triangles with a non-finite vertex or (near-)zero area are dropped and counted.
  void addTriangle(const Triangle& t);
  void addTriangles(std::span<const Triangle> ts);
  // Adds an obstacle ground plane at z = ground_z_m covering the current bounding box grown by
  // margin_m on every side (two triangles, facing up).
  void addGroundPlane(double ground_z_m, double margin_m);
  // Builds the BVH (binned SAH, ≤ 4 triangles a leaf). Adding triangles afterwards needs a rebuild.
  void build();
  bool built() const { return built_; }

  // Closest hit along origin + t·dir, t in (min_m, max_m]; dir must be unit length.
  RayHit raycast(const Vec3& origin_enu_m, const Vec3& dir_unit, double max_m, double min_m = 1e-9) const;
  // True when any triangle meets the open segment from a to b.
  bool segmentBlocked(const Vec3& a_enu_m, const Vec3& b_enu_m) const;

  // Distance from p to the nearest triangle (any tag, the ground plane included), or max_m when
  // none is closer; the tag of that triangle in *tag (kNone when none).
  double distanceToSurface(const Vec3& p_enu_m, double max_m, SurfaceTag* tag = nullptr) const;
  std::span<const Triangle> triangles() const { return triangles_; }
  const Aabb& aabb() const { return aabb_; }
  const Aabb& infrastructureAabb() const { return infra_aabb_; }
  std::size_t countTagged(SurfaceTag tag) const;
  std::uint64_t droppedTriangles() const { return dropped_; }
  std::size_t bvhNodeCount() const { return nodes_.size(); }

  // Binary STL of the infrastructure triangles (world frame, metres).
  std::vector<std::uint8_t> infrastructureStl() const;
  Result<bool> writeInfrastructureStl(const std::string& path) const;

 private:
  struct Node {
    float lo[3];
    float hi[3];
    std::uint32_t first = 0;  // first triangle (leaf) or right child (inner; left child = this + 1)
    std::uint16_t count = 0;  // > 0: leaf
    std::uint16_t axis = 0;
  };
  struct Prepared {  // Möller–Trumbore data, in BVH order
    double v0[3];
    double e1[3];
    double e2[3];
  };
  std::uint32_t buildNode(std::vector<std::uint32_t>& order, std::vector<Aabb>& boxes, std::vector<Vec3>& centres,
                          std::uint32_t begin, std::uint32_t end, int depth);
  template <bool kAnyHit>
  bool traverse(const Vec3& o, const Vec3& d, double t_min, double& t_best, std::uint32_t& tri_best) const;

  std::vector<Triangle> triangles_;
  std::vector<Vec3> normals_;  // unit normals of triangles_, for hits
  std::vector<Node> nodes_;
  std::vector<Prepared> prepared_;  // [0, bvh_count_): BVH order; then the big triangles
  std::size_t bvh_count_ = 0;
  std::vector<std::uint32_t> prepared_index_;  // prepared_ slot → triangles_ index
  Aabb aabb_;
  Aabb infra_aabb_;
  std::uint64_t dropped_ = 0;
  bool built_ = false;
};

// Appends a binary STL of the given triangles (80-byte header, count, 50 bytes per facet).
std::vector<std::uint8_t> binaryStl(std::span<const Triangle> triangles, const std::string& header);

}  // namespace gatsbi::sitl
