#pragma once
// Morton (Z-order) codes of OctoMap keys, interleaved as OctoMap numbers children
// (child index = x | y << 1 | z << 2 at each level), so sorting codes sorts updates in the order a
// depth-first walk of the tree visits them.
#include <cstdint>

namespace gatsbi::map::detail {

inline std::uint64_t spread3(std::uint32_t v) {
  std::uint64_t x = v & 0xFFFFu;
  x = (x | (x << 32)) & 0x1F00000000FFFFull;
  x = (x | (x << 16)) & 0x1F0000FF0000FFull;
  x = (x | (x << 8)) & 0x100F00F00F00F00Full;
  x = (x | (x << 4)) & 0x10C30C30C30C30C3ull;
  x = (x | (x << 2)) & 0x1249249249249249ull;
  return x;
}

// Keys are OctoMap keys (index + 32768), 16 bits each; the code uses bits 0..47.
inline std::uint64_t mortonOfKey(std::uint32_t kx, std::uint32_t ky, std::uint32_t kz) {
  return spread3(kx) | (spread3(ky) << 1) | (spread3(kz) << 2);
}

inline constexpr std::uint64_t kMortonMask = (1ull << 48) - 1;
inline constexpr std::uint64_t kOccupiedFlag = 1ull << 48;
inline constexpr std::uint64_t kInfraFlag = 1ull << 49;
// A merged occupied update's surface faces (SemanticNode::surfaceFaces), bit per map::Face from
// here (before the merge, SemanticMap::collectEndpoints keeps each point's place in bits 52..63).
inline constexpr unsigned kSurfaceShift = 50;
inline constexpr std::uint64_t kSurfaceFlags = 0x3Full << kSurfaceShift;

// Child index of the node at `depth` (0 = root) on the path to the voxel with this code.
inline unsigned childAt(std::uint64_t code, unsigned depth) {
  return static_cast<unsigned>((code >> (3u * (15u - depth))) & 7u);
}

// Sorts by the low 48 bits (the code); the flags above ride along. LSD radix, 12-bit digits;
// passes whose digit is the same for every item are skipped (the top digits usually are).
void radixSortCodes(std::uint64_t* data, std::uint64_t* tmp, std::uint32_t* count4096, std::size_t n);

}  // namespace gatsbi::map::detail
