#pragma once
// Counts global operator new calls while armed (alloc_counter.cpp replaces it for this test binary).
#include <cstddef>

namespace gatsbi::mavlink::test {
void armAllocCounter(bool armed);
std::size_t allocCount();
}  // namespace gatsbi::mavlink::test
