#include "core/map/morton.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>

namespace gatsbi::map::detail {

void radixSortCodes(std::uint64_t* data, std::uint64_t* tmp, std::uint32_t* count, std::size_t n) {
  if (n < 2) return;
  if (n < 256) {
    std::sort(data, data + n, [](std::uint64_t a, std::uint64_t b) { return (a & kMortonMask) < (b & kMortonMask); });
    return;
  }
  // Only the bits that differ somewhere need sorting (a scan spans a few hundred voxels, so the
  // top of the code is shared); split them into the fewest digits of at most 11 bits, so that
  // each pass's counters stay in L1.
  std::uint64_t differ = 0;
  for (std::size_t i = 1; i < n; ++i) differ |= (data[i] ^ data[0]);
  differ &= kMortonMask;
  if (differ == 0) return;
  const unsigned bits = 64u - static_cast<unsigned>(__builtin_clzll(differ));
  const unsigned passes = (bits + 10) / 11;
  const unsigned width = (bits + passes - 1) / passes;
  const std::uint64_t mask = (1ull << width) - 1;
  std::uint64_t* src = data;
  std::uint64_t* dst = tmp;
  for (unsigned pass = 0; pass < passes; ++pass) {
    const unsigned shift = pass * width;
    std::memset(count, 0, (mask + 1) * sizeof(std::uint32_t));
    // The flags above bit 47 must not take part, even when the last digit reaches past it.
    for (std::size_t i = 0; i < n; ++i) ++count[((src[i] & kMortonMask) >> shift) & mask];
    std::uint32_t sum = 0;
    for (std::uint64_t d = 0; d <= mask; ++d) {
      const std::uint32_t c = count[d];
      count[d] = sum;
      sum += c;
    }
    for (std::size_t i = 0; i < n; ++i) dst[count[((src[i] & kMortonMask) >> shift) & mask]++] = src[i];
    std::swap(src, dst);
  }
  if (src != data) std::memcpy(data, src, n * sizeof(std::uint64_t));
}

}  // namespace gatsbi::map::detail
