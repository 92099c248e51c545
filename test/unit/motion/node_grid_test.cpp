#include "core/motion/node_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "core/gtsp/rng.hpp"

namespace gatsbi::motion {
namespace {

TEST(NodeGrid, NearestKMatchesBruteForceAtEverySize) {
  const Aabb bounds{{-10, -5, 0}, {30, 5, 3}};  // flat and elongated on purpose
  NodeGrid grid(5000);
  grid.reset(bounds);
  gtsp::Rng rng(1);
  std::vector<Vec3> pts;
  pts.reserve(5000);
  std::vector<std::pair<double, std::int32_t>> all;
  all.reserve(5000);
  std::vector<std::int32_t> ids(40);
  std::vector<double> d2(40);
  const std::uint64_t allocs = exec::allocationCount();
  int checked = 0;
  for (int n = 0; n < 5000; ++n) {
    // Clustered points (as informed sampling makes them) plus uniform ones.
    const bool cluster = rng.unit() < 0.6;
    const Vec3 p = cluster ? Vec3{5 + rng.unit(), rng.unit(), 1 + rng.unit()}
                           : Vec3{-10 + 40 * rng.unit(), -5 + 10 * rng.unit(), 3 * rng.unit()};
    ASSERT_TRUE(grid.insert(p));
    pts.push_back(p);
    if (n % 97 != 0 && n > 300) continue;
    for (int q = 0; q < 5; ++q) {
      const Vec3 query{-12 + 44 * rng.unit(), -6 + 12 * rng.unit(), -0.5 + 4 * rng.unit()};  // some outside
      const std::int32_t k = 1 + static_cast<std::int32_t>(rng.below(40));
      const std::int32_t got = grid.nearestK(query, k, ids.data(), d2.data());
      all.clear();
      for (std::int32_t i = 0; i < static_cast<std::int32_t>(pts.size()); ++i) all.push_back({squaredDistance(query, pts[static_cast<std::size_t>(i)]), i});
      std::sort(all.begin(), all.end());
      ASSERT_EQ(got, std::min<std::int32_t>(k, static_cast<std::int32_t>(pts.size())));
      for (std::int32_t i = 0; i < got; ++i) {
        ASSERT_EQ(ids[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(i)].second) << "n " << n << " rank " << i;
        ASSERT_DOUBLE_EQ(d2[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(i)].first);
      }
      ASSERT_EQ(grid.nearest(query), all[0].second);
      ++checked;
    }
  }
  EXPECT_EQ(exec::allocationCount(), allocs);
  EXPECT_GT(checked, 1000);
  NodeGrid full(2);
  full.reset(bounds);
  EXPECT_TRUE(full.insert({0, 0, 0}));
  EXPECT_TRUE(full.insert({1, 0, 0}));
  EXPECT_FALSE(full.insert({2, 0, 0}));  // overflow is rejected
}

// A tree that has reached only a corner of the bounds (before a first solution in a corridor):
// queries from the rest of the bounds stay exact (ties broken by id included) and skip the
// empty buckets instead of walking shell after shell of them.
TEST(NodeGrid, FarQueriesAreExactAndCheap) {
  const Aabb bounds{{0, 0, 0}, {40, 40, 10}};
  NodeGrid grid(4000);
  grid.reset(bounds);
  gtsp::Rng rng(7);
  std::vector<Vec3> pts;
  std::vector<std::pair<double, std::int32_t>> all;
  std::vector<std::int32_t> ids(40);
  std::vector<double> d2(40);
  for (int n = 0; n < 4000; ++n) {
    // On a 0.25 m lattice, so that equal distances (ties) are common; some points twice.
    const Vec3 p = (n % 50 == 49) ? pts[static_cast<std::size_t>(rng.below(n))]
                                  : Vec3{0.25 * rng.below(32), 0.25 * rng.below(160), 0.25 * rng.below(40)};
    ASSERT_TRUE(grid.insert(p));
    pts.push_back(p);
  }
  const std::uint64_t visited0 = grid.bucketsVisited();
  int queries = 0;
  for (int q = 0; q < 300; ++q) {
    const Vec3 query{20 + 0.25 * rng.below(80), 0.25 * rng.below(160), 0.25 * rng.below(40)};
    const std::int32_t k = q % 3 == 0 ? 1 : 1 + static_cast<std::int32_t>(rng.below(40));
    const std::int32_t got = grid.nearestK(query, k, ids.data(), d2.data());
    all.clear();
    for (std::int32_t i = 0; i < static_cast<std::int32_t>(pts.size()); ++i) all.push_back({squaredDistance(query, pts[static_cast<std::size_t>(i)]), i});
    std::sort(all.begin(), all.end());
    ASSERT_EQ(got, k);
    for (std::int32_t i = 0; i < got; ++i) {
      ASSERT_EQ(ids[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(i)].second) << "query " << q << " rank " << i;
      ASSERT_DOUBLE_EQ(d2[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(i)].first);
    }
    ++queries;
  }
  const double per_query = static_cast<double>(grid.bucketsVisited() - visited0) / queries;
  EXPECT_LT(per_query, 400.0) << per_query;  // walking the empty shells costs thousands
}

}  // namespace
}  // namespace gatsbi::motion
