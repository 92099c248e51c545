// The map's occupancy must equal plain OctoMap's insertPointCloud on the same scans, voxel by
// voxel (unknown / free / occupied), within the clamping bounds (same sensor model, same clamps).
#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include <octomap/OcTree.h>

#include "core/map/semantic_map.hpp"
#include "test/unit/map/map_test_util.hpp"

namespace gatsbi::map {
namespace {

enum class Occ { kUnknown, kFree, kOccupied };

struct Comparison {
  std::size_t voxels = 0, known = 0, mismatched = 0, log_odds_mismatched = 0;
};

Comparison runScene(double res, int scans, int rays, std::uint32_t seed, double max_range_m = 20.0, double no_return_m = 35.0) {
  MapConfig cfg;
  cfg.resolution_m = res;
  cfg.max_range_m = max_range_m;
  cfg.min_range_m = 0.0;
  cfg.memory_mib = 256;
  SemanticMap ours(cfg);
  octomap::OcTree plain(res);
  const std::vector<test::SceneBox> scene = {
      {{-12, -3, 6}, {12, 3, 7}, true}, {{-6, -2, 0}, {-5, 2, 6}, true}, {{5, -2, 0}, {6, 2, 6}, true}, {{-3, 8, 0}, {1, 11, 4}, false}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-9.0, 9.0), uy(-8.0, -3.5), uz(0.7, 5.5);
  for (int s = 0; s < scans; ++s) {
    // Float-exact origins: OctoMap takes the origin as floats.
    const Eigen::Vector3d o = Eigen::Vector3d(ux(rng), uy(rng), uz(rng)).cast<float>().cast<double>();
    const test::TestScan scan = test::randomScan(scene, true, o, rays, no_return_m, rng);
    ours.integrateScan(scan.input());
    octomap::Pointcloud cloud;
    for (const Eigen::Vector3f& p : scan.points) cloud.push_back(p.x(), p.y(), p.z());
    plain.insertPointCloud(cloud, octomap::point3d(static_cast<float>(o.x()), static_cast<float>(o.y()), static_cast<float>(o.z())), cfg.max_range_m);
  }
  Comparison c;
  const int n = static_cast<int>(std::ceil(30.0 / res));
  for (int k = static_cast<int>(-2.0 / res); k < static_cast<int>(26.0 / res); ++k) {
    for (int j = -n; j < n; ++j) {
      for (int i = -n; i < n; ++i) {
        const VoxelIndex v{i, j, k};
        const Label l = ours.label(v);
        const Occ a = l == Label::kUnknown ? Occ::kUnknown : (test::occupiedLabel(l) ? Occ::kOccupied : Occ::kFree);
        const octomap::OcTreeNode* node = plain.search(keyOf(v));
        const Occ b = node == nullptr ? Occ::kUnknown : (plain.isNodeOccupied(node) ? Occ::kOccupied : Occ::kFree);
        ++c.voxels;
        if (b != Occ::kUnknown) ++c.known;
        if (a != b) ++c.mismatched;
        if (node != nullptr && a != Occ::kUnknown && *ours.logOdds(v) != node->getLogOdds()) ++c.log_odds_mismatched;
      }
    }
  }
  return c;
}

TEST(MapOctomapEquivalence, OccupancyEqualsInsertPointCloudVoxelByVoxel) {
  // Max range 20 m (returns up to 35 m: many truncated rays), then 100 m (none truncated).
  for (const auto& [res, range_m] : {std::pair{1.0, 20.0}, std::pair{0.5, 20.0}, std::pair{0.5, 100.0}}) {
    const Comparison c = runScene(res, 8, 6000, 42, range_m);
    EXPECT_GT(c.known, c.voxels / 20) << res;
    // Both walk the same Amanatides–Woo traversal; they can part only where a ray passes within
    // rounding of a voxel corner (OctoMap accumulates in float-normalised steps). Allow one voxel
    // in 10^5 for that, and report the figure.
    EXPECT_LE(c.mismatched, c.known / 100000) << "res " << res << ": " << c.mismatched << " of " << c.known << " known voxels differ";
    EXPECT_LE(c.log_odds_mismatched, c.known / 10000) << "res " << res;
    std::printf("res %.1f range %.0f: %zu known voxels, %zu classification mismatches, %zu log-odds mismatches\n", res, range_m, c.known, c.mismatched,
                c.log_odds_mismatched);
  }
}

// The vector walk (eight rays in AVX-512 lanes, where the CPU has it) must give the scalar walk's
// map exactly: same voxels, same log-odds, same labels. Without AVX-512 both runs take the scalar
// walk and the test compares it with itself.
TEST(MapVectorWalk, GivesTheScalarWalksTreeBitForBit) {
  const std::vector<test::SceneBox> scene = {
      {{-12, -3, 6}, {12, 3, 7}, true}, {{-6, -2, 0}, {-5, 2, 6}, true}, {{5, -2, 0}, {6, 2, 6}, true}, {{-3, 8, 0}, {1, 11, 4}, false}};
  // 4 MiB bitset: one pass; 0.0625 MiB: several banded passes (scalar there either way).
  for (const auto& [res, bitset_mib] : {std::pair{1.0, 4.0}, std::pair{0.5, 4.0}, std::pair{0.25, 4.0}, std::pair{0.5, 0.0625}}) {
    MapConfig cfg;
    cfg.resolution_m = res;
    cfg.max_range_m = 30.0;
    cfg.min_range_m = 0.0;
    cfg.memory_mib = 256;
    cfg.ray_bitset_mib = bitset_mib;
    MapConfig scalar_cfg = cfg;
    scalar_cfg.vector_walk = false;
    SemanticMap vec(cfg), scalar(scalar_cfg);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> ux(-9.0, 9.0), uy(-8.0, -3.5), uz(0.7, 5.5);
    for (int s = 0; s < 6; ++s) {
      const Eigen::Vector3d o = Eigen::Vector3d(ux(rng), uy(rng), uz(rng)).cast<float>().cast<double>();
      // Some points inside the origin's voxel and short rays too (they skip the lanes).
      test::TestScan scan = test::randomScan(scene, true, o, 5000, 45.0, rng);
      for (int k = 0; k < 50; ++k) {
        scan.points.push_back((o + Eigen::Vector3d(0.01 * k, -0.02 * k, 0.015 * k)).cast<float>());
        scan.classes.push_back(PointClass::kObstacle);
      }
      const ScanStats a = vec.integrateScan(scan.input()), b = scalar.integrateScan(scan.input());
      EXPECT_EQ(a.free_updates, b.free_updates) << "res " << res << " scan " << s;
      EXPECT_EQ(a.occupied_updates, b.occupied_updates) << "res " << res << " scan " << s;
    }
    std::ostringstream va, sa;
    ASSERT_TRUE(vec.writeBinaryTree(va));
    ASSERT_TRUE(scalar.writeBinaryTree(sa));
    EXPECT_TRUE(va.str() == sa.str()) << "res " << res << " bitset " << bitset_mib;
    EXPECT_EQ(vec.counts(), scalar.counts()) << "res " << res;
    EXPECT_GT(vec.counts().free, 1000u);
  }
}

}  // namespace
}  // namespace gatsbi::map
