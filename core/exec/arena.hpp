#pragma once
// The process-wide memory arena: one block reserved at start-up serves every heap allocation
// (through the global operator new in flight and SITL builds). Running out is a value, not a
// crash: allocate() returns nullptr and counts the failure; callers (map, solvers) degrade.
//
// Layout: the block is cut into 4 KiB pages managed by a binary buddy allocator (orders
// 4 KiB .. largest power of two that fits). Requests up to kMaxSmallBytes come from 64 KiB slabs
// split into size classes with per-class free lists. A side table (one byte per page, carved from
// the front of the block) says for each page whether it starts a free or used buddy block or
// belongs to a slab of which class, so deallocate() needs no header in front of user memory.
// Not thread-safe by itself; the global operator new wraps it in a lock.
#include <array>
#include <cstddef>
#include <cstdint>

namespace gatsbi::exec {

struct ArenaStats {
  std::size_t capacity_bytes = 0;   // usable bytes after the side table
  std::size_t used_bytes = 0;       // bytes handed out (rounded to class or block size)
  std::size_t peak_bytes = 0;
  std::uint64_t allocations = 0;
  std::uint64_t deallocations = 0;
  std::uint64_t failures = 0;       // requests refused for lack of memory
  std::uint64_t bad_frees = 0;      // pointers not from this arena or freed twice (ignored)
};

class Arena {
 public:
  static constexpr std::size_t kPageBytes = 4096;
  static constexpr std::size_t kSlabBytes = 64 * 1024;
  static constexpr std::size_t kMaxSmallBytes = 2048;
  static constexpr std::size_t kMaxOrders = 40;

  Arena() = default;
  // Takes over [base, base + bytes). The block must outlive the arena.
  Arena(void* base, std::size_t bytes) { reset(base, bytes); }
  void reset(void* base, std::size_t bytes);

  // nullptr when the arena cannot serve the request; alignment up to kPageBytes.
  void* allocate(std::size_t bytes, std::size_t alignment = alignof(std::max_align_t));
  void deallocate(void* p);
  bool owns(const void* p) const {
    auto a = reinterpret_cast<std::uintptr_t>(p);
    return a >= reinterpret_cast<std::uintptr_t>(pages_) && a < reinterpret_cast<std::uintptr_t>(pages_) + page_count_ * kPageBytes;
  }
  // Bytes a request of this size would take (class or block size); 0 if it can never be served.
  std::size_t roundedSize(std::size_t bytes, std::size_t alignment = alignof(std::max_align_t)) const;

  const ArenaStats& stats() const { return stats_; }
  void resetPeak() { stats_.peak_bytes = stats_.used_bytes; }

 private:
  struct FreeBlock { FreeBlock* next; FreeBlock* prev; };
  struct FreeObject { FreeObject* next; };
  static constexpr std::size_t kClassCount = 24;
  static constexpr std::array<std::uint16_t, kClassCount> kClassBytes = {
      16, 32, 48, 64, 80, 96, 112, 128, 160, 192, 224, 256,
      320, 384, 448, 512, 640, 768, 896, 1024, 1280, 1536, 1792, 2048};
  // page_info_ values: 0 = interior of a block; kFreeFlag|order, kUsedFlag|order at a block's
  // first page; kSlabFlag|class on every page of a slab.
  static constexpr std::uint8_t kFreeFlag = 0x40, kUsedFlag = 0x80, kSlabFlag = 0xC0, kFlagMask = 0xC0;

  static std::size_t classIndex(std::size_t bytes);
  std::size_t pageIndex(const void* p) const { return (reinterpret_cast<const std::uint8_t*>(p) - pages_) / kPageBytes; }
  void* pageAddr(std::size_t page) const { return pages_ + page * kPageBytes; }
  void pushFree(std::size_t page, std::size_t order);
  void unlinkFree(std::size_t page, std::size_t order);
  // Returns the first page of a block of 2^order pages, or SIZE_MAX.
  std::size_t takeBlock(std::size_t order);
  void releaseBlock(std::size_t page, std::size_t order);
  void* allocateSmall(std::size_t cls);
  void noteUsed(std::size_t bytes);

  std::uint8_t* page_info_ = nullptr;
  std::uint8_t* pages_ = nullptr;
  std::size_t page_count_ = 0;
  std::array<FreeBlock*, kMaxOrders> free_blocks_{};
  std::array<FreeObject*, kClassCount> free_objects_{};
  std::array<std::uint8_t*, kClassCount> bump_{};      // next unused object in the class's newest slab
  std::array<std::uint8_t*, kClassCount> bump_end_{};
  ArenaStats stats_{};
};

}  // namespace gatsbi::exec
