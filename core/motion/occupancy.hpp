#pragma once
// What the motion module needs from a map: the state of a voxel. The semantic map (core/map)
// implements OccupancyView when it is ready; until then VoxelGrid (dense, for tests and the
// benchmark) and OcTreeView (any octomap::OcTree) stand in.
//
// Voxels are OctoMap-aligned (CONTRACT.md): voxel (i, j, k) spans [i r, (i+1) r) x [j r, (j+1) r)
// x [k r, (k+1) r) in ENU metres, r the resolution. A voxel the map does not hold is kUnknown, and
// the motion module treats kUnknown exactly like kOccupied (it is an obstacle).
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/motion/geometry.hpp"

namespace octomap {
class OcTree;
}

namespace gatsbi::motion {

enum class Occupancy : std::uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

struct VoxelKey {
  std::int32_t i = 0;
  std::int32_t j = 0;
  std::int32_t k = 0;
};
inline bool operator==(const VoxelKey& a, const VoxelKey& b) { return a.i == b.i && a.j == b.j && a.k == b.k; }

inline std::int32_t voxelIndex(double coordinate_m, double resolution_m) {
  return static_cast<std::int32_t>(std::floor(coordinate_m / resolution_m));
}
inline VoxelKey voxelKeyOf(const Vec3& p_m, double resolution_m) {
  return {voxelIndex(p_m.x, resolution_m), voxelIndex(p_m.y, resolution_m), voxelIndex(p_m.z, resolution_m)};
}
inline Vec3 voxelMin(const VoxelKey& key, double resolution_m) {
  return {key.i * resolution_m, key.j * resolution_m, key.k * resolution_m};
}
inline Vec3 voxelCentre(const VoxelKey& key, double resolution_m) {
  return {(key.i + 0.5) * resolution_m, (key.j + 0.5) * resolution_m, (key.k + 0.5) * resolution_m};
}

class OccupancyView {
 public:
  virtual ~OccupancyView() = default;
  virtual double resolutionM() const = 0;
  // Any key is allowed; voxels outside what the map holds are kUnknown.
  virtual Occupancy at(const VoxelKey& key) const = 0;
  // at() of the n voxels key, key + (1, 0, 0), ... into out (CollisionChecker copies its box so,
  // row by row); a view that can look a run up faster than voxel by voxel overrides it.
  virtual void atRun(const VoxelKey& key, std::int32_t n, Occupancy* out) const {
    for (std::int32_t i = 0; i < n; ++i) out[i] = at({key.i + i, key.j, key.k});
  }
  // Of an occupied voxel: the faces its surface was seen to cross (bit 0 +x, 1 -x, 2 +y, 3 -y,
  // 4 +z, 5 -z). A free neighbour across such a face may hold surface no ray has hit yet, and
  // CollisionChecker blocks it. 0: none known (the default; grids and OctoMap trees).
  virtual std::uint8_t surfaceFaces(const VoxelKey& /*key*/) const { return 0; }
};

// Dense grid over a box of voxels; everything outside it is kUnknown. Allocates once, in the
// constructor.
class VoxelGrid final : public OccupancyView {
 public:
  VoxelGrid(double resolution_m, const VoxelKey& origin, std::int32_t nx, std::int32_t ny, std::int32_t nz,
            Occupancy fill = Occupancy::kUnknown);
  // The grid of voxels that covers `box_m`.
  static VoxelGrid covering(double resolution_m, const Aabb& box_m, Occupancy fill = Occupancy::kUnknown);

  double resolutionM() const override { return resolution_m_; }
  Occupancy at(const VoxelKey& key) const override;

  bool inside(const VoxelKey& key) const;
  void set(const VoxelKey& key, Occupancy value);  // ignored outside the grid
  // Every voxel that overlaps the box (closed) gets `value`.
  void fillBox(const Aabb& box_m, Occupancy value);
  // Every voxel whose centre lies within radius_m of the vertical axis through (x, y), between z0 and z1.
  void fillCylinderZ(double x_m, double y_m, double radius_m, double z0_m, double z1_m, Occupancy value);

  const VoxelKey& origin() const { return origin_; }
  std::int32_t nx() const { return nx_; }
  std::int32_t ny() const { return ny_; }
  std::int32_t nz() const { return nz_; }
  Aabb box() const;

 private:
  std::size_t index(const VoxelKey& key) const {
    return static_cast<std::size_t>(key.i - origin_.i) +
           static_cast<std::size_t>(nx_) *
               (static_cast<std::size_t>(key.j - origin_.j) +
                static_cast<std::size_t>(ny_) * static_cast<std::size_t>(key.k - origin_.k));
  }

  double resolution_m_;
  VoxelKey origin_;
  std::int32_t nx_;
  std::int32_t ny_;
  std::int32_t nz_;
  std::vector<Occupancy> cells_;
};

// An octomap::OcTree seen through OccupancyView: no node = kUnknown, an occupied leaf (by the
// tree's own threshold) = kOccupied, any other node = kFree. Keys must fit OctoMap's 16-bit range.
// The tree must outlive the view and stay unchanged while a checker is prepared from it.
class OcTreeView final : public OccupancyView {
 public:
  explicit OcTreeView(const octomap::OcTree& tree);
  double resolutionM() const override { return resolution_m_; }
  Occupancy at(const VoxelKey& key) const override;

 private:
  const octomap::OcTree& tree_;
  double resolution_m_;
};

}  // namespace gatsbi::motion
