#pragma once
// Real-time scheduling for the executive's thread: SCHED_FIFO at a priority, and all pages
// locked (mlockall) so no frame waits on a page fault. Without it a loaded companion computer
// preempts the executive for milliseconds (gatsbi-bench sched: p99 start jitter 4.5 ms at load 4
// on 2 cores, 0.1 ms with SCHED_FIFO 50).
#include <string>

namespace gatsbi::linux_io {

// priority 1..99; returns an empty string on success, else the reason (EPERM without
// CAP_SYS_NICE, for example). The caller decides whether that is fatal.
std::string enableRealtime(int priority, bool lock_memory);

}  // namespace gatsbi::linux_io
