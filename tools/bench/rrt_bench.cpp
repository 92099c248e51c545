// Placeholder until the rrt suite lands with its subsystem; it says so instead of pretending.
#include <cstdio>

#include "tools/bench/bench.hpp"

namespace gatsbi::bench {
int runRrt(const Args&) {
  std::fprintf(stderr, "gatsbi-bench rrt: this suite is not built yet\n");
  return 2;
}
}  // namespace gatsbi::bench
