#include "core/exec/arena.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include "core/exec/alloc_hooks.hpp"

namespace gatsbi::exec {
namespace {

struct Block {
  explicit Block(std::size_t bytes) : storage(bytes) {}
  std::vector<std::uint8_t> storage;
  void* data() { return storage.data(); }
};

TEST(Arena, ServesSmallAndLargeRequestsAndReusesFreedMemory) {
  Block mem(8 << 20);
  Arena a(mem.data(), mem.storage.size());
  ASSERT_GT(a.stats().capacity_bytes, 7u << 20);
  void* s = a.allocate(24);
  void* l = a.allocate(100'000);
  ASSERT_NE(s, nullptr);
  ASSERT_NE(l, nullptr);
  EXPECT_TRUE(a.owns(s));
  EXPECT_TRUE(a.owns(l));
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(s) % alignof(std::max_align_t), 0u);
  EXPECT_EQ(a.stats().used_bytes, 32u + 128u * 1024u);
  std::memset(s, 0xAB, 24);
  std::memset(l, 0xCD, 100'000);
  a.deallocate(s);
  a.deallocate(l);
  EXPECT_EQ(a.stats().used_bytes, 0u);
  EXPECT_EQ(a.allocate(24), s);  // class free list reuses the object
  EXPECT_EQ(a.stats().allocations, 3u);
  EXPECT_EQ(a.stats().deallocations, 2u);
}

TEST(Arena, RefusesWhenFullCountsTheFailureAndRecoversAfterFrees) {
  Block mem(1 << 20);
  Arena a(mem.data(), mem.storage.size());
  std::vector<void*> got;
  for (;;) {
    void* p = a.allocate(16 * 1024);
    if (p == nullptr) break;
    got.push_back(p);
    ASSERT_LT(got.size(), 1000u);  // bounded: 1 MiB cannot hold more than 64
  }
  EXPECT_GE(got.size(), 50u);
  EXPECT_EQ(a.stats().failures, 1u);
  EXPECT_EQ(a.allocate(1 << 30), nullptr);  // larger than the arena: refused, not crashed
  EXPECT_EQ(a.stats().failures, 2u);
  for (void* p : got) a.deallocate(p);
  EXPECT_EQ(a.stats().used_bytes, 0u);
  // Buddies merged back: a block of half the arena fits again.
  EXPECT_NE(a.allocate(256 * 1024), nullptr);
}

TEST(Arena, TracksPeakUse) {
  Block mem(4 << 20);
  Arena a(mem.data(), mem.storage.size());
  void* p = a.allocate(1 << 20);
  void* q = a.allocate(1 << 20);
  a.deallocate(p);
  a.deallocate(q);
  EXPECT_EQ(a.stats().used_bytes, 0u);
  EXPECT_EQ(a.stats().peak_bytes, 2u << 20);
  a.resetPeak();
  EXPECT_EQ(a.stats().peak_bytes, 0u);
}

TEST(Arena, HonoursAlignmentAndRejectsBadFrees) {
  Block mem(4 << 20);
  Arena a(mem.data(), mem.storage.size());
  void* p = a.allocate(64, 256);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % 256, 0u);
  EXPECT_EQ(a.allocate(64, 3), nullptr);        // not a power of two
  EXPECT_EQ(a.allocate(64, 8192), nullptr);     // above page alignment
  int outside = 0;
  a.deallocate(&outside);
  EXPECT_EQ(a.stats().bad_frees, 1u);
  a.deallocate(static_cast<char*>(p) + 16);    // interior of a block
  EXPECT_EQ(a.stats().bad_frees, 2u);
  a.deallocate(p);
  a.deallocate(p);                              // double free of a block
  EXPECT_EQ(a.stats().bad_frees, 3u);
}

TEST(Arena, RandomWorkloadKeepsBlocksDisjointAndAccountingExact) {
  Block mem(16 << 20);
  Arena a(mem.data(), mem.storage.size());
  std::mt19937 rng(7);
  struct Live { std::uint8_t* p; std::size_t n; std::uint8_t tag; };
  std::vector<Live> live;
  std::size_t expect_used = 0;
  for (int step = 0; step < 20'000; ++step) {
    if (live.empty() || rng() % 3 != 0) {
      const std::size_t n = (rng() % 4 == 0) ? 1 + rng() % 60'000 : 1 + rng() % 2048;
      auto* p = static_cast<std::uint8_t*>(a.allocate(n));
      if (p == nullptr) continue;
      const auto tag = static_cast<std::uint8_t>(step);
      std::memset(p, tag, n);
      live.push_back({p, n, tag});
      expect_used += a.roundedSize(n);
    } else {
      const std::size_t i = rng() % live.size();
      const Live l = live[i];
      // Nobody else wrote into this block while it was live.
      ASSERT_TRUE(std::all_of(l.p, l.p + l.n, [&](std::uint8_t b) { return b == l.tag; }));
      a.deallocate(l.p);
      expect_used -= a.roundedSize(l.n);
      live[i] = live.back();
      live.pop_back();
    }
    ASSERT_EQ(a.stats().used_bytes, expect_used);
  }
  for (const Live& l : live) a.deallocate(l.p);
  EXPECT_EQ(a.stats().used_bytes, 0u);
  EXPECT_EQ(a.stats().bad_frees, 0u);
}

TEST(AllocationCounter, CountsGlobalNewSoLoopsCanBeCheckedForZeroAllocation) {
  const auto before = allocationCount();
  auto* v = new std::vector<int>(100);
  const auto after = allocationCount();
  EXPECT_GE(after - before, 2u);  // the vector object and its buffer
  delete v;
  std::array<int, 64> fixed{};
  const auto loop_before = allocationCount();
  for (int i = 0; i < 1000; ++i) fixed[static_cast<std::size_t>(i) % 64] += i;
  EXPECT_EQ(allocationCount(), loop_before);
  EXPECT_GT(fixed[1], 0);
}

}  // namespace
}  // namespace gatsbi::exec
