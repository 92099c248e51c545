// The map inside the flight allocator: every heap allocation of this test binary comes from a
// process arena once it is installed. The map's own accounting must match what it takes from the
// arena, and an arena smaller than the map's nominal share must make the map degrade, not crash.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "core/exec/alloc_hooks.hpp"
#include "core/map/semantic_map.hpp"
#include "test/unit/map/map_test_util.hpp"

namespace gatsbi::map {
namespace {

std::vector<test::SceneBox> boxes() {
  return {{{8, -20, 0}, {10, 20, 12}, true}, {{-15, -4, 0}, {-12, 4, 9}, false}, {{-30, 15, 0}, {30, 17, 5}, false}};
}

exec::Arena& processArena() {
  static void* block = std::malloc(std::size_t{48} << 20);
  static exec::Arena arena(block, std::size_t{48} << 20);
  static bool installed = (exec::installGlobalArena(&arena), true);
  (void)installed;
  return arena;
}

TEST(MapArena, MapTakesFromTheArenaNoMoreThanItsShare) {
  exec::Arena& arena = processArena();
  std::mt19937 rng(1);
  const auto scene = boxes();
  // Scans prepared before the map exists, so that the arena's growth below is the map's.
  std::vector<test::TestScan> scans;
  for (int s = 0; s < 20; ++s) scans.push_back(test::randomScan(scene, true, {-40.0 + 4.0 * s, 0.0, 5.0}, 6000, 60.0, rng));
  const std::size_t used0 = arena.stats().used_bytes;
  {
    MapConfig cfg;
    cfg.resolution_m = 0.5;
    cfg.memory_mib = 6;
    cfg.ray_bitset_mib = 1;
    cfg.keep_radius_m = 10;
    SemanticMap map(cfg);
    std::size_t peak = 0;
    for (const auto& s : scans) {
      map.integrateScan(s.input());
      peak = std::max(peak, arena.stats().used_bytes - used0);
    }
    const MemoryStats m = map.memory();
    EXPECT_GT(map.counters().reductions, 0u);
    EXPECT_EQ(map.counters().alloc_failures, 0u);
    std::printf("arena: peak %zu bytes taken from the arena, share %zu, map's own peak %zu, %llu reductions\n", peak, m.share_bytes, m.peakBytes(),
                static_cast<unsigned long long>(map.counters().reductions));
    // The arena's view (rounded to its classes and blocks) against the map's own accounting: the
    // map object and its vectors' bookkeeping add a little.
    EXPECT_LE(peak, m.share_bytes + (64u << 10)) << "arena peak " << peak << " share " << m.share_bytes;
    EXPECT_GE(peak + (64u << 10), m.peakBytes());
  }
  EXPECT_LE(arena.stats().used_bytes, used0 + 4096);  // everything returned
}

TEST(MapArena, ArenaSmallerThanTheShareDegradesWithoutCrashing) {
  exec::Arena& arena = processArena();
  std::mt19937 rng(2);
  const auto scene = boxes();
  std::vector<test::TestScan> scans;
  for (int s = 0; s < 12; ++s) scans.push_back(test::randomScan(scene, true, {-20.0 + 3.0 * s, 0.0, 5.0}, 6000, 60.0, rng));
  // Hold most of the arena so that only a few MiB remain for a map told it may use 64 MiB.
  const std::size_t free_now = arena.stats().capacity_bytes - arena.stats().used_bytes;
  std::vector<void*> hold;
  while (arena.stats().capacity_bytes - arena.stats().used_bytes > (free_now > (12u << 20) ? (12u << 20) : free_now / 2)) {
    void* p = ::operator new(1u << 20, std::nothrow);
    if (p == nullptr) break;
    hold.push_back(p);
  }
  {
    MapConfig cfg;
    cfg.resolution_m = 0.2;
    cfg.memory_mib = 64;
    cfg.ray_bitset_mib = 2;
    SemanticMap map(cfg);
    ScanStatus last = ScanStatus::kOk;
    for (const auto& s : scans) last = map.integrateScan(s.input()).status;
    EXPECT_GT(map.counters().pool_refusals, 0u);
    EXPECT_GT(map.counters().dropped_updates_memory, 0u);
    EXPECT_EQ(last, ScanStatus::kPartial);
    // Still answering, consistently.
    EXPECT_EQ(map.recountLabels(), map.counts());
    EXPECT_TRUE(map.tree().countsConsistent());
    EXPECT_NE(map.label(*map.indexAt({0, 0, 5})), Label::kObstacle);
    std::vector<RegionBox> out;
    EXPECT_NE(map.extractRegion(AabbEnu{{-5, -5, 0}, {5, 5, 8}}, 1000, out), RegionStatus::kBadRegion);
  }
  for (void* p : hold) ::operator delete(p);
}

// Once the map holds a scene, integrating it again is the steady state: no heap call (the tree's
// pool reuses its slots, the scratch was taken at construction). Single pass and banded passes of
// the tiled bitset both.
TEST(MapArena, SteadyStateScanAllocatesNothing) {
  processArena();
  std::mt19937 rng(3);
  const auto scene = boxes();
  const test::TestScan scan = test::randomScan(scene, true, {0.0, 0.0, 5.0}, 8000, 60.0, rng);
  for (const double bitset_mib : {4.0, 1.0}) {
    MapConfig cfg;
    cfg.resolution_m = 0.5;
    cfg.memory_mib = 64;
    cfg.ray_bitset_mib = bitset_mib;
    SemanticMap map(cfg);
    for (int i = 0; i < 8; ++i) map.integrateScan(scan.input());  // up to the clamps, pruned
    const std::uint64_t before = exec::allocationCount();
    ScanStats st;
    for (int i = 0; i < 3; ++i) st = map.integrateScan(scan.input());
    EXPECT_EQ(exec::allocationCount(), before) << "bitset " << bitset_mib << " MiB";
    EXPECT_EQ(st.status, ScanStatus::kOk) << "dropped " << st.dropped_updates << " splits " << st.splits << " passes " << st.passes;
    EXPECT_GT(st.free_updates, 0u);
    if (bitset_mib < 1.0) {
      EXPECT_GT(st.passes, 1u);
    }
  }
}

}  // namespace
}  // namespace gatsbi::map
