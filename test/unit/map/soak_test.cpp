// Soak: random scans along a long flight that would need more than ten times the map's share.
// The map must end (and stay, scan after scan) inside its share, keep answering, count what it
// shed, and agree with an unbounded map near the vehicle.
#include <gtest/gtest.h>

#include <random>

#include "core/map/semantic_map.hpp"
#include "test/unit/map/map_test_util.hpp"

namespace gatsbi::map {
namespace {

std::vector<test::SceneBox> city(std::mt19937& rng, double length_m) {
  std::vector<test::SceneBox> s;
  std::uniform_real_distribution<double> ux(-20.0, length_m + 20.0), uy(-40.0, 40.0), uw(2.0, 8.0), uh(3.0, 25.0);
  for (int n = 0; n < 120; ++n) {
    const double x = ux(rng), y = uy(rng), w = uw(rng), d = uw(rng), h = uh(rng);
    if (std::abs(y) < 6.0) continue;  // keep the flight corridor clear
    s.push_back({{x, y, 0.0}, {x + w, y + d, h}, n % 3 == 0});
  }
  return s;
}

TEST(MapSoak, StaysInsideItsShareAndKeepsAnsweringNearTheVehicle) {
  MapConfig capped_cfg;
  capped_cfg.resolution_m = 0.5;
  capped_cfg.max_range_m = 40;
  capped_cfg.memory_mib = 12;
  capped_cfg.ray_bitset_mib = 1;
  capped_cfg.batch_updates = 1 << 15;
  capped_cfg.max_points_per_pass = 1 << 14;
  capped_cfg.keep_radius_m = 15;
  capped_cfg.mission_volume_enu_m = AabbEnu{{-100, -60, -2}, {900, 60, 40}};
  MapConfig reference_cfg = capped_cfg;
  reference_cfg.memory_mib = 2048;
  reference_cfg.mission_volume_enu_m.reset();
  SemanticMap capped(capped_cfg);
  SemanticMap reference(reference_cfg);
  const MemoryStats m0 = capped.memory();
  ASSERT_LE(m0.scratch_bytes + m0.tree_cap_bytes, m0.share_bytes);

  std::mt19937 rng(2024);
  const double length_m = 360;  // ~14x the share by the end: enough for the cap to bite, short enough for CI
  const auto scene = city(rng, length_m);
  const int scans = 72;
  Eigen::Vector3d vehicle;
  for (int s = 0; s < scans; ++s) {
    vehicle = Eigen::Vector3d(length_m * s / scans, 2.0 * std::sin(0.1 * s), 6.0 + std::cos(0.07 * s));
    const test::TestScan scan = test::randomScan(scene, true, vehicle, 9000, 60.0, rng);
    capped.integrateScan(scan.input());
    reference.integrateScan(scan.input());
    const MemoryStats m = capped.memory();
    ASSERT_LE(m.tree_bytes, m.tree_cap_bytes) << "scan " << s;
    ASSERT_LE(m.totalBytes(), m.share_bytes) << "scan " << s;
  }
  const MemoryStats m = capped.memory();
  const MemoryStats need = reference.memory();
  std::printf("soak: share %.1f MiB, capped tree %.2f MiB (peak %.2f), unbounded tree %.1f MiB (%.1fx the share)\n",
              m.share_bytes / 1048576.0, m.tree_bytes / 1048576.0, m.peak_tree_bytes / 1048576.0, need.tree_bytes / 1048576.0,
              static_cast<double>(need.tree_bytes) / static_cast<double>(m.share_bytes));
  EXPECT_GE(need.tree_bytes, 10 * m.share_bytes);
  EXPECT_LE(m.peakBytes(), m.share_bytes);
  const MapCounters& c = capped.counters();
  std::printf("soak counters: reductions %llu coarsened %llu dropped_far %llu dropped_outside %llu dropped_updates_memory %llu refusals %llu saturated %d live %.2f MiB\n",
              (unsigned long long)c.reductions, (unsigned long long)c.coarsened_blocks, (unsigned long long)c.dropped_far_voxels,
              (unsigned long long)c.dropped_outside_mission_voxels, (unsigned long long)c.dropped_updates_memory, (unsigned long long)c.pool_refusals,
              (int)m.saturated, m.live_bytes / 1048576.0);
  EXPECT_GT(c.reductions, 0u);
  EXPECT_GT(c.coarsened_blocks + c.dropped_far_voxels + c.dropped_outside_mission_voxels, 0u);
  EXPECT_EQ(capped.recountLabels(), capped.counts());
  EXPECT_TRUE(capped.tree().countsConsistent());

  // Near the vehicle the bounded map answers as the unbounded one, or more cautiously: what it
  // drops becomes unknown and what it coarsens becomes occupied, never free.
  std::size_t compared = 0, agree = 0, false_free = 0;
  const VoxelIndex cv = *capped.indexAt(vehicle);
  const int r = static_cast<int>(10.0 / capped_cfg.resolution_m);
  for (int k = -r; k <= r; ++k) {
    for (int j = -r; j <= r; ++j) {
      for (int i = -r; i <= r; ++i) {
        const VoxelIndex v{cv.i + i, cv.j + j, cv.k + k};
        const Label a = capped.label(v), b = reference.label(v);
        ++compared;
        agree += a == b;
        false_free += a == Label::kFree && b != Label::kFree;
      }
    }
  }
  std::printf("soak: near the vehicle %zu of %zu voxels agree, %zu wrongly free\n", agree, compared, false_free);
  EXPECT_EQ(false_free, 0u);
  EXPECT_GE(agree, compared * 9 / 10);
  std::uniform_real_distribution<double> u(-8.0, 8.0);
  int free_checks = 0, free_agree = 0;
  for (int n = 0; n < 300; ++n) {
    const Eigen::Vector3d p = vehicle + Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng));
    const bool f = reference.isKnownFree(p, 1.0);
    free_checks += f;
    const bool cf = capped.isKnownFree(p, 1.0);
    free_agree += cf == f;
    if (cf) {
      EXPECT_TRUE(f);
    }
    if (capped.lineOfSight(vehicle, p)) {
      EXPECT_TRUE(reference.lineOfSight(vehicle, p));
    }
    // Coarse occupied blocks can only bring obstacles nearer.
    EXPECT_LE(capped.distanceToNearestOccupied(p, 5.0), reference.distanceToNearestOccupied(p, 5.0) + 1e-9);
  }
  EXPECT_GE(free_agree, 270);
  EXPECT_GT(free_checks, 30);
}

TEST(MapSoak, ReduceMemoryOnDemandKeepsLabelsConsistent) {
  MapConfig cfg;
  cfg.resolution_m = 0.5;
  cfg.memory_mib = 64;
  cfg.keep_radius_m = 10;
  SemanticMap map(cfg);
  std::mt19937 rng(9);
  const auto scene = city(rng, 200);
  for (int s = 0; s < 20; ++s) map.integrateScan(test::randomScan(scene, true, {10.0 * s, 0, 6}, 8000, 60.0, rng).input());
  const std::size_t before = map.memory().live_bytes;
  map.reduceMemory(before / 4);
  EXPECT_LE(map.memory().live_bytes, before / 4 + before / 10);
  EXPECT_EQ(map.recountLabels(), map.counts());
  EXPECT_TRUE(map.tree().countsConsistent());
  // Coarsened blocks are summaries: occupied where anything was occupied (conservative).
  std::vector<RegionBox> boxes;
  EXPECT_NE(map.extractRegion(AabbEnu{{0, -50, 0}, {200, 50, 30}}, 1u << 20, boxes), RegionStatus::kBadRegion);
}

}  // namespace
}  // namespace gatsbi::map
