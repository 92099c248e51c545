#pragma once
// Small scenes for the motion tests, and an independent ground-truth clearance test that reads
// the grid directly (it shares no code with the checker).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/gtsp/rng.hpp"
#include "core/motion/geometry.hpp"
#include "core/motion/occupancy.hpp"

namespace gatsbi::motion::test {

// Free box [-10, 10] x [-10, 10] x [0, 6] at 0.5 m with a ground layer, random pillars and boxes,
// and a few unknown blobs; unknown outside the grid.
inline VoxelGrid clutterScene(std::uint64_t seed, double resolution_m = 0.5) {
  const Aabb box{{-12, -12, -2}, {12, 12, 8}};
  VoxelGrid g = VoxelGrid::covering(resolution_m, box, Occupancy::kFree);
  g.fillBox({{-12, -12, -2}, {12, 12, -0.01}}, Occupancy::kOccupied);  // ground below z = 0
  gtsp::Rng rng(seed);
  for (int i = 0; i < 14; ++i) {
    const double x = -9 + 18 * rng.unit(), y = -9 + 18 * rng.unit();
    g.fillCylinderZ(x, y, 0.3 + 0.6 * rng.unit(), 0.0, 6.0 * rng.unit() + 1.0, Occupancy::kOccupied);
  }
  for (int i = 0; i < 6; ++i) {
    const Vec3 c{-9 + 18 * rng.unit(), -9 + 18 * rng.unit(), 0.5 + 5 * rng.unit()};
    const Vec3 h{0.3 + rng.unit(), 0.3 + rng.unit(), 0.3 + rng.unit()};
    g.fillBox({c - h, c + h}, i % 3 == 0 ? Occupancy::kUnknown : Occupancy::kOccupied);
  }
  return g;
}

inline Aabb clutterBounds() { return {{-10, -10, 0.5}, {10, 10, 6}}; }

// Distance from p to the closest blocked (occupied or unknown) voxel box of the grid that lies
// within `reach_m` of p, or reach_m when none does. Brute force over the neighbourhood.
inline double groundTruthClearanceM(const OccupancyView& grid, const Vec3& p, double reach_m) {
  const double r = grid.resolutionM();
  const VoxelKey c = voxelKeyOf(p, r);
  const int m = static_cast<int>(std::ceil(reach_m / r)) + 1;
  double best = reach_m;
  for (int dk = -m; dk <= m; ++dk)
    for (int dj = -m; dj <= m; ++dj)
      for (int di = -m; di <= m; ++di) {
        const VoxelKey k{c.i + di, c.j + dj, c.k + dk};
        if (grid.at(k) == Occupancy::kFree) continue;
        const Vec3 lo = voxelMin(k, r);
        const double dx = std::max({0.0, lo.x - p.x, p.x - (lo.x + r)});
        const double dy = std::max({0.0, lo.y - p.y, p.y - (lo.y + r)});
        const double dz = std::max({0.0, lo.z - p.z, p.z - (lo.z + r)});
        best = std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz));
      }
  return best;
}

}  // namespace gatsbi::motion::test
