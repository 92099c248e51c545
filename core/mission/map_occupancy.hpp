#pragma once
// The semantic map seen by the motion module (motion::OccupancyView): known free space is free,
// occupied space (obstacle or infrastructure) is occupied, unmapped space is unknown (the motion
// module blocks it). One exception: the space the vehicle has physically flown through is free
// even where the LiDAR never measured it (the blind cone straight below and above a VLP-16): the
// vehicle keeps a set of "flown" voxels, those within `flown_radius_m` of its recorded positions.
// Occupied voxels also tell which faces their surface crosses (map.surface_face_band), so that
// the collision snapshot blocks the free voxels it reaches into.
#include <algorithm>
#include <cstdint>

#include <Eigen/Core>

#include "core/inspect/viewpoints.hpp"
#include "core/map/semantic_map.hpp"
#include "core/motion/occupancy.hpp"

namespace gatsbi::mission {

class FlownSpace {
 public:
  FlownSpace(std::size_t capacity, double resolution_m, double radius_m)
      : keys_(capacity), res_m_(resolution_m), radius_m_(radius_m) {}
  // Marks every voxel whose box is within radius of p (counted when the set is full).
  void add(const Eigen::Vector3d& p_enu_m);
  bool contains(const map::VoxelIndex& v) const { return keys_.contains(inspect::positionKey(v)); }
  std::size_t size() const { return keys_.size(); }
  std::uint64_t rejected() const { return keys_.rejected(); }
  void clear() { keys_.clear(); last_valid_ = false; }

 private:
  inspect::KeySet keys_;
  double res_m_;
  double radius_m_;
  Eigen::Vector3d last_ = Eigen::Vector3d::Zero();
  bool last_valid_ = false;
};

class MapOccupancy final : public motion::OccupancyView {
 public:
  MapOccupancy(const map::SemanticMap& map, const FlownSpace* flown) : map_(map), flown_(flown) {}
  double resolutionM() const override { return map_.resolutionM(); }
  motion::Occupancy at(const motion::VoxelKey& key) const override {
    const map::VoxelIndex v{key.i, key.j, key.k};
    return occupancyOf(v, map_.label(v));  // label(): unknown outside the map
  }
  void atRun(const motion::VoxelKey& key, std::int32_t n, motion::Occupancy* out) const override {
    constexpr std::int32_t kChunk = 64;
    map::Label labels[kChunk];
    for (std::int32_t i0 = 0; i0 < n; i0 += kChunk) {
      const std::int32_t m = std::min(kChunk, n - i0);
      map_.labelRun(map::VoxelIndex{key.i + i0, key.j, key.k}, m, labels);
      for (std::int32_t d = 0; d < m; ++d) out[i0 + d] = occupancyOf(map::VoxelIndex{key.i + i0 + d, key.j, key.k}, labels[d]);
    }
  }
  // The map's Face bits are the motion module's order (+x, -x, +y, -y, +z, -z).
  std::uint8_t surfaceFaces(const motion::VoxelKey& key) const override {
    return map_.surfaceFaces(map::VoxelIndex{key.i, key.j, key.k});
  }

 private:
  // Outside the map: unknown (labelRun says so too, and the flown set holds only mapped voxels).
  motion::Occupancy occupancyOf(const map::VoxelIndex& v, map::Label l) const {
    switch (l) {
      case map::Label::kFree: return motion::Occupancy::kFree;
      case map::Label::kUnknown:
        return map::indexInMap(v) && flown_ != nullptr && flown_->contains(v) ? motion::Occupancy::kFree : motion::Occupancy::kUnknown;
      default: return motion::Occupancy::kOccupied;
    }
  }
  const map::SemanticMap& map_;
  const FlownSpace* flown_;
};

}  // namespace gatsbi::mission
