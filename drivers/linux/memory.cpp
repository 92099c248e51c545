#include "drivers/linux/memory.hpp"

#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace gatsbi::linux_io {

Reservation reserveMemory(std::size_t bytes, bool lock_pages) {
  Reservation r;
  void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) {
    r.error = "cannot reserve " + std::to_string(bytes >> 20) + " MiB: " + std::strerror(errno);
    return r;
  }
  r.base = p;
  r.bytes = bytes;
  if (lock_pages && ::mlock(p, bytes) != 0) {
    r.error = std::string("memory reserved but not locked: ") + std::strerror(errno);
  }
  return r;
}

}  // namespace gatsbi::linux_io
