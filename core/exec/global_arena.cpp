// Global operator new/delete served from the process arena (flight and SITL builds).
// Before installGlobalArena() (static initialisation, configuration parsing) requests go to
// malloc; delete tells the two apart by address. Exhaustion throws std::bad_alloc from the
// throwing forms (the map and solver adapters catch it and degrade) and returns nullptr from the
// nothrow forms; both are counted in the arena's failure counter.
#include <atomic>
#include <cstdlib>
#include <new>

#include "core/exec/alloc_hooks.hpp"

namespace gatsbi::exec {
namespace {
std::atomic<Arena*> g_arena{nullptr};
std::atomic<std::uint64_t> g_allocations{0};
std::atomic_flag g_lock = ATOMIC_FLAG_INIT;

struct SpinGuard {
  SpinGuard() { while (g_lock.test_and_set(std::memory_order_acquire)) {} }
  ~SpinGuard() { g_lock.clear(std::memory_order_release); }
};
}  // namespace

namespace detail {
void* allocate(std::size_t n, std::size_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (Arena* a = g_arena.load(std::memory_order_acquire); a != nullptr) {
    SpinGuard guard;
    return a->allocate(n, align);
  }
  if (align <= alignof(std::max_align_t)) return std::malloc(n == 0 ? 1 : n);
  return std::aligned_alloc(align, (n + align - 1) / align * align);
}

void release(void* p) noexcept {
  if (p == nullptr) return;
  if (Arena* a = g_arena.load(std::memory_order_acquire); a != nullptr && a->owns(p)) {
    SpinGuard guard;
    a->deallocate(p);
    return;
  }
  std::free(p);
}

void* allocateOrThrow(std::size_t n, std::size_t align) {
  void* p = allocate(n, align);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace detail

std::uint64_t allocationCount() { return g_allocations.load(std::memory_order_relaxed); }
void installGlobalArena(Arena* arena) { g_arena.store(arena, std::memory_order_release); }
ArenaStats globalArenaStats() {
  Arena* a = g_arena.load(std::memory_order_acquire);
  if (a == nullptr) return {};
  SpinGuard guard;
  return a->stats();
}

}  // namespace gatsbi::exec

#include "core/exec/global_new_operators.inc"
