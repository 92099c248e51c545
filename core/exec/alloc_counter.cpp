// Global operator new that forwards to malloc and counts calls, for tests that assert a
// steady-state loop allocates nothing. Linked into test binaries instead of gatsbi_global_arena.
#include <atomic>
#include <cstdlib>
#include <new>

#include "core/exec/alloc_hooks.hpp"

namespace gatsbi::exec {
namespace {
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace

namespace detail {
void* allocate(std::size_t n, std::size_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (align <= alignof(std::max_align_t)) return std::malloc(n == 0 ? 1 : n);
  return std::aligned_alloc(align, (n + align - 1) / align * align);
}
void release(void* p) noexcept { std::free(p); }
void* allocateOrThrow(std::size_t n, std::size_t align) {
  void* p = allocate(n, align);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace detail

std::uint64_t allocationCount() { return g_allocations.load(std::memory_order_relaxed); }
void installGlobalArena(Arena*) {}
ArenaStats globalArenaStats() { return {}; }

}  // namespace gatsbi::exec

#include "core/exec/global_new_operators.inc"
