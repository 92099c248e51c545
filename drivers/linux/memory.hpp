#pragma once
// Reserves the process's memory block for the arena (core/exec/arena.hpp) at start-up.
#include <cstddef>
#include <string>

namespace gatsbi::linux_io {

struct Reservation {
  void* base = nullptr;
  std::size_t bytes = 0;
  std::string error;
};

// An anonymous private mapping of `bytes`. With lock_pages the pages are faulted in and locked
// (mlock), so that flight never takes a page fault or is refused memory later; a lock that fails
// (RLIMIT_MEMLOCK) is reported in `error` but the reservation still stands.
Reservation reserveMemory(std::size_t bytes, bool lock_pages);

}  // namespace gatsbi::linux_io
