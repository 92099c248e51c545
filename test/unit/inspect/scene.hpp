#pragma once
// A known-free room with a wall of infrastructure, mapped through the SemanticMap from a few
// sensor positions (in front of and behind the wall). Box faces lie off the voxel borders so that
// returns fall clearly inside their voxels.
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "core/inspect/view.hpp"
#include "core/map/semantic_map.hpp"
#include "test/unit/map/map_test_util.hpp"

namespace gatsbi::inspect::test {

inline std::unique_ptr<map::SemanticMap> mapWallScene(double resolution_m, double wall_half_width_m = 2.9, double wall_top_m = 4.9) {
  map::MapConfig c;
  c.resolution_m = resolution_m;
  c.max_range_m = 40.0;
  c.memory_mib = 64.0;
  auto m = std::make_unique<map::SemanticMap>(c);
  const std::vector<map::test::SceneBox> scene = {
      {{8.1, -wall_half_width_m, 1.1}, {8.9, wall_half_width_m, wall_top_m}, true},  // the wall (infrastructure)
      {{-5.9, -9.9, 0.0}, {-4.1, 9.9, 11.9}, false},                           // room walls (obstacles)
      {{14.1, -9.9, 0.0}, {15.9, 9.9, 11.9}, false},
      {{-5.9, -9.9, 0.0}, {15.9, -8.1, 11.9}, false},
      {{-5.9, 8.1, 0.0}, {15.9, 9.9, 11.9}, false},
      {{-5.9, -9.9, 10.1}, {15.9, 9.9, 11.9}, false},                          // ceiling
      {{5.1, -2.9, 0.0}, {5.9, -2.1, 7.9}, false},                             // a pillar in front of the wall
  };
  std::mt19937 rng(7);
  const Eigen::Vector3d origins[] = {{1.3, -3.1, 3.2}, {3.3, 0.2, 2.2}, {4.1, 3.3, 4.3}, {0.2, 0.1, 6.2}, {5.2, -5.1, 3.1},
                                     {11.7, -2.3, 3.3}, {11.2, 3.4, 2.6}, {6.3, 6.3, 7.1}, {6.2, -6.4, 7.3}, {2.1, 1.2, 8.4}};
  for (const Eigen::Vector3d& o : origins) {
    const map::test::TestScan s = map::test::randomScan(scene, true, o, 60000, 60.0, rng);
    m->integrateScan(s.input());
  }
  return m;
}

// A plain set of occupied voxels, as a ground-truth predicate.
struct VoxelSet {
  std::vector<map::VoxelIndex> cells;
  bool operator()(map::VoxelIndex v) const {
    for (const auto& c : cells) {
      if (c == v) return true;
    }
    return false;
  }
};

}  // namespace gatsbi::inspect::test
