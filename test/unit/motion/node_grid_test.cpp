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

}  // namespace
}  // namespace gatsbi::motion
