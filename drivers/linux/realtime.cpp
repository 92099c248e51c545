#include "drivers/linux/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace gatsbi::linux_io {

std::string enableRealtime(int priority, bool lock_memory) {
  if (priority < 1 || priority > 99) return "real-time priority must be 1..99";
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
    return std::string("SCHED_FIFO ") + std::to_string(priority) + " refused: " + std::strerror(errno);
  }
  if (lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    return std::string("mlockall refused: ") + std::strerror(errno);
  }
  return {};
}

}  // namespace gatsbi::linux_io
