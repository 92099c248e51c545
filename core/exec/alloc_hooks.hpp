#pragma once
// Heap accounting seen by the rest of the program. Two implementations of the global operator
// new exist and a binary links exactly one:
//  - gatsbi_global_arena (flight, SITL): serves from the process arena once installed, counts.
//  - gatsbi_alloc_counter (tests): forwards to malloc, counts, so a test can assert that a
//    steady-state loop allocates nothing.
#include <cstdint>

#include "core/exec/arena.hpp"

namespace gatsbi::exec {

// Number of calls to any global operator new in this process so far.
std::uint64_t allocationCount();

// gatsbi_global_arena only: from now on global new is served from this arena (allocations made
// before stay with malloc and are freed there). Pass the arena once, at start-up; it must live
// until the process ends.
void installGlobalArena(Arena* arena);
// Snapshot of the installed arena's statistics (zeros when none is installed).
ArenaStats globalArenaStats();

}  // namespace gatsbi::exec
