#include "core/motion/occupancy.hpp"

#include <octomap/OcTree.h>

#include <algorithm>

namespace gatsbi::motion {

VoxelGrid::VoxelGrid(double resolution_m, const VoxelKey& origin, std::int32_t nx, std::int32_t ny,
                     std::int32_t nz, Occupancy fill)
    : resolution_m_(resolution_m),
      origin_(origin),
      nx_(std::max(nx, 0)),
      ny_(std::max(ny, 0)),
      nz_(std::max(nz, 0)),
      cells_(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_) * static_cast<std::size_t>(nz_), fill) {}

VoxelGrid VoxelGrid::covering(double resolution_m, const Aabb& box_m, Occupancy fill) {
  const VoxelKey lo = voxelKeyOf(box_m.min_m, resolution_m);
  const VoxelKey hi = voxelKeyOf(box_m.max_m, resolution_m);
  return VoxelGrid(resolution_m, lo, hi.i - lo.i + 1, hi.j - lo.j + 1, hi.k - lo.k + 1, fill);
}

bool VoxelGrid::inside(const VoxelKey& key) const {
  return key.i >= origin_.i && key.i < origin_.i + nx_ && key.j >= origin_.j && key.j < origin_.j + ny_ &&
         key.k >= origin_.k && key.k < origin_.k + nz_;
}

Occupancy VoxelGrid::at(const VoxelKey& key) const {
  return inside(key) ? cells_[index(key)] : Occupancy::kUnknown;
}

void VoxelGrid::set(const VoxelKey& key, Occupancy value) {
  if (inside(key)) cells_[index(key)] = value;
}

Aabb VoxelGrid::box() const {
  return {voxelMin(origin_, resolution_m_),
          voxelMin({origin_.i + nx_, origin_.j + ny_, origin_.k + nz_}, resolution_m_)};
}

void VoxelGrid::fillBox(const Aabb& box_m, Occupancy value) {
  // Closed box: a voxel [i r, (i+1) r) overlaps [a, b] when i r <= b and (i+1) r > a.
  const auto lo = [&](double a) { return static_cast<std::int32_t>(std::floor(a / resolution_m_)); };
  const std::int32_t i0 = std::max(lo(box_m.min_m.x), origin_.i), i1 = std::min(lo(box_m.max_m.x), origin_.i + nx_ - 1);
  const std::int32_t j0 = std::max(lo(box_m.min_m.y), origin_.j), j1 = std::min(lo(box_m.max_m.y), origin_.j + ny_ - 1);
  const std::int32_t k0 = std::max(lo(box_m.min_m.z), origin_.k), k1 = std::min(lo(box_m.max_m.z), origin_.k + nz_ - 1);
  for (std::int32_t k = k0; k <= k1; ++k)
    for (std::int32_t j = j0; j <= j1; ++j)
      for (std::int32_t i = i0; i <= i1; ++i) cells_[index({i, j, k})] = value;
}

void VoxelGrid::fillCylinderZ(double x_m, double y_m, double radius_m, double z0_m, double z1_m, Occupancy value) {
  const std::int32_t i0 = std::max(voxelIndex(x_m - radius_m, resolution_m_), origin_.i);
  const std::int32_t i1 = std::min(voxelIndex(x_m + radius_m, resolution_m_), origin_.i + nx_ - 1);
  const std::int32_t j0 = std::max(voxelIndex(y_m - radius_m, resolution_m_), origin_.j);
  const std::int32_t j1 = std::min(voxelIndex(y_m + radius_m, resolution_m_), origin_.j + ny_ - 1);
  const std::int32_t k0 = std::max(voxelIndex(z0_m, resolution_m_), origin_.k);
  const std::int32_t k1 = std::min(voxelIndex(z1_m, resolution_m_), origin_.k + nz_ - 1);
  for (std::int32_t k = k0; k <= k1; ++k)
    for (std::int32_t j = j0; j <= j1; ++j)
      for (std::int32_t i = i0; i <= i1; ++i) {
        const Vec3 c = voxelCentre({i, j, k}, resolution_m_);
        const double dx = c.x - x_m, dy = c.y - y_m;
        if (dx * dx + dy * dy <= radius_m * radius_m) cells_[index({i, j, k})] = value;
      }
}

OcTreeView::OcTreeView(const octomap::OcTree& tree) : tree_(tree), resolution_m_(tree.getResolution()) {}

Occupancy OcTreeView::at(const VoxelKey& key) const {
  // OctoMap's key of index i is i + 2^(depth-1) (coordToKey: floor(x / r) + tree_max_val).
  const std::int32_t max_val = std::int32_t{1} << (tree_.getTreeDepth() - 1);
  const auto ok = [&](std::int32_t v) { return v >= -max_val && v < max_val; };
  if (!ok(key.i) || !ok(key.j) || !ok(key.k)) return Occupancy::kUnknown;
  const octomap::OcTreeKey ok_key(static_cast<octomap::key_type>(key.i + max_val),
                                  static_cast<octomap::key_type>(key.j + max_val),
                                  static_cast<octomap::key_type>(key.k + max_val));
  const octomap::OcTreeNode* node = tree_.search(ok_key);
  if (node == nullptr) return Occupancy::kUnknown;
  return tree_.isNodeOccupied(node) ? Occupancy::kOccupied : Occupancy::kFree;
}

}  // namespace gatsbi::motion
