#pragma once
// SHA-256 (FIPS 180-4), written for MAVLink signing: incremental, fixed state, no allocation.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace gatsbi::mavlink {

inline constexpr std::size_t kSha256DigestLen = 32;
using Sha256Digest = std::array<std::uint8_t, kSha256DigestLen>;

class Sha256 {
 public:
  Sha256() { reset(); }
  void reset();
  void update(std::span<const std::uint8_t> bytes);
  // Pads, returns the digest and leaves the object reset for reuse.
  Sha256Digest finish();

 private:
  void compress(const std::uint8_t* block);

  std::array<std::uint32_t, 8> state_{};
  std::array<std::uint8_t, 64> block_{};
  std::size_t block_len_ = 0;
  std::uint64_t total_len_ = 0;  // bytes
};

Sha256Digest sha256(std::span<const std::uint8_t> bytes);

}  // namespace gatsbi::mavlink
