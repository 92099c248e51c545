#include "core/exec/arena.hpp"

#include <cstring>
#include <limits>

namespace gatsbi::exec {
namespace {
constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
constexpr std::size_t kSlabPages = Arena::kSlabBytes / Arena::kPageBytes;

std::size_t orderForPages(std::size_t pages) {
  std::size_t order = 0;
  while ((std::size_t{1} << order) < pages) ++order;
  return order;
}
}  // namespace

std::size_t Arena::classIndex(std::size_t bytes) {
  // Classes are few; a linear scan over a 24-entry table is cheaper than it looks and obviously right.
  for (std::size_t i = 0; i < kClassCount; ++i) {
    if (bytes <= kClassBytes[i]) return i;
  }
  return kNone;
}

void Arena::reset(void* base, std::size_t bytes) {
  stats_ = ArenaStats{};
  free_blocks_.fill(nullptr);
  free_objects_.fill(nullptr);
  bump_.fill(nullptr);
  bump_end_.fill(nullptr);
  page_count_ = 0;
  auto begin = reinterpret_cast<std::uintptr_t>(base);
  const std::uintptr_t end = begin + bytes;
  // One info byte per page, then pages aligned to the page size.
  const std::size_t approx_pages = bytes / (kPageBytes + 1);
  if (approx_pages == 0) return;
  page_info_ = reinterpret_cast<std::uint8_t*>(begin);
  std::uintptr_t first = (begin + approx_pages + kPageBytes - 1) & ~(std::uintptr_t{kPageBytes} - 1);
  if (first >= end) return;
  page_count_ = std::min(approx_pages, static_cast<std::size_t>((end - first) / kPageBytes));
  pages_ = reinterpret_cast<std::uint8_t*>(first);
  std::memset(page_info_, 0, page_count_);
  stats_.capacity_bytes = page_count_ * kPageBytes;
  // Carve the pages into the largest naturally aligned power-of-two blocks.
  std::size_t page = 0;
  while (page < page_count_) {
    std::size_t order = 0;
    while (order + 1 < kMaxOrders && (page % (std::size_t{2} << order)) == 0 &&
           page + (std::size_t{2} << order) <= page_count_) {
      ++order;
    }
    pushFree(page, order);
    page += std::size_t{1} << order;
  }
}

void Arena::pushFree(std::size_t page, std::size_t order) {
  auto* b = static_cast<FreeBlock*>(pageAddr(page));
  b->prev = nullptr;
  b->next = free_blocks_[order];
  if (b->next != nullptr) b->next->prev = b;
  free_blocks_[order] = b;
  page_info_[page] = static_cast<std::uint8_t>(kFreeFlag | order);
}

void Arena::unlinkFree(std::size_t page, std::size_t order) {
  auto* b = static_cast<FreeBlock*>(pageAddr(page));
  if (b->prev != nullptr) b->prev->next = b->next; else free_blocks_[order] = b->next;
  if (b->next != nullptr) b->next->prev = b->prev;
  page_info_[page] = 0;
}

std::size_t Arena::takeBlock(std::size_t order) {
  std::size_t o = order;
  while (o < kMaxOrders && free_blocks_[o] == nullptr) ++o;
  if (o >= kMaxOrders) return kNone;
  const std::size_t page = pageIndex(free_blocks_[o]);
  unlinkFree(page, o);
  while (o > order) {  // split, keeping the lower half
    --o;
    pushFree(page + (std::size_t{1} << o), o);
  }
  page_info_[page] = static_cast<std::uint8_t>(kUsedFlag | order);
  return page;
}

void Arena::releaseBlock(std::size_t page, std::size_t order) {
  while (order + 1 < kMaxOrders) {
    const std::size_t buddy = page ^ (std::size_t{1} << order);
    if (buddy + (std::size_t{1} << order) > page_count_) break;
    if (page_info_[buddy] != static_cast<std::uint8_t>(kFreeFlag | order)) break;
    unlinkFree(buddy, order);
    page = std::min(page, buddy);
    ++order;
  }
  pushFree(page, order);
}

void Arena::noteUsed(std::size_t bytes) {
  stats_.used_bytes += bytes;
  if (stats_.used_bytes > stats_.peak_bytes) stats_.peak_bytes = stats_.used_bytes;
  ++stats_.allocations;
}

std::size_t Arena::roundedSize(std::size_t bytes, std::size_t alignment) const {
  if (bytes == 0) bytes = 1;
  if (alignment > kPageBytes || (alignment & (alignment - 1)) != 0) return 0;
  if (bytes <= kMaxSmallBytes && alignment <= alignof(std::max_align_t)) {
    return kClassBytes[classIndex(bytes)];
  }
  const std::size_t pages = (bytes + kPageBytes - 1) / kPageBytes;
  if (pages > page_count_) return 0;
  return (std::size_t{1} << orderForPages(pages)) * kPageBytes;
}

void* Arena::allocateSmall(std::size_t cls) {
  if (FreeObject* o = free_objects_[cls]; o != nullptr) {
    free_objects_[cls] = o->next;
    return o;
  }
  const std::size_t size = kClassBytes[cls];
  if (bump_[cls] == nullptr || bump_[cls] + size > bump_end_[cls]) {
    const std::size_t page = takeBlock(orderForPages(kSlabPages));
    if (page == kNone) return nullptr;
    for (std::size_t i = 0; i < kSlabPages; ++i) page_info_[page + i] = static_cast<std::uint8_t>(kSlabFlag | cls);
    bump_[cls] = static_cast<std::uint8_t*>(pageAddr(page));
    bump_end_[cls] = bump_[cls] + kSlabBytes;
  }
  void* p = bump_[cls];
  bump_[cls] += size;
  return p;
}

void* Arena::allocate(std::size_t bytes, std::size_t alignment) {
  const std::size_t rounded = roundedSize(bytes, alignment);
  if (rounded == 0 || page_count_ == 0) {
    ++stats_.failures;
    return nullptr;
  }
  void* p = nullptr;
  if (rounded <= kMaxSmallBytes && alignment <= alignof(std::max_align_t)) {
    p = allocateSmall(classIndex(rounded));
  } else {
    const std::size_t page = takeBlock(orderForPages(rounded / kPageBytes));
    if (page != kNone) p = pageAddr(page);
  }
  if (p == nullptr) {
    ++stats_.failures;
    return nullptr;
  }
  noteUsed(rounded);
  return p;
}

void Arena::deallocate(void* p) {
  if (p == nullptr) return;
  if (!owns(p)) {
    ++stats_.bad_frees;
    return;
  }
  const std::size_t page = pageIndex(p);
  const std::uint8_t info = page_info_[page];
  if ((info & kFlagMask) == kSlabFlag) {
    const std::size_t cls = info & ~kFlagMask;
    auto* o = static_cast<FreeObject*>(p);
    o->next = free_objects_[cls];
    free_objects_[cls] = o;
    stats_.used_bytes -= kClassBytes[cls];
  } else if ((info & kFlagMask) == kUsedFlag && p == pageAddr(page)) {
    const std::size_t order = info & ~kFlagMask;
    stats_.used_bytes -= (std::size_t{1} << order) * kPageBytes;
    releaseBlock(page, order);
  } else {
    ++stats_.bad_frees;  // interior pointer or a block already free
    return;
  }
  ++stats_.deallocations;
}

}  // namespace gatsbi::exec
