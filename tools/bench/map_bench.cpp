// Placeholder until the map suite lands with its subsystem; it says so instead of pretending.
#include <cstdio>

#include "tools/bench/bench.hpp"

namespace gatsbi::bench {
int runMap(const Args&) {
  std::fprintf(stderr, "gatsbi-bench map: this suite is not built yet\n");
  return 2;
}
}  // namespace gatsbi::bench
