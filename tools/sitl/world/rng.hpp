#pragma once
// Deterministic random numbers: SplitMix64 with our own conversions, so that a seed produces the
// same scene on every standard library (std::uniform_*_distribution is implementation-defined).
#include <cstdint>

namespace gatsbi::sitl {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n); n > 0.
  std::uint64_t below(std::uint64_t n) { return n == 0 ? 0 : next() % n; }

 private:
  std::uint64_t state_;
};

// Stateless hash of integers, for procedural textures.
inline std::uint32_t hash3(std::int32_t x, std::int32_t y, std::int32_t z, std::uint32_t seed) {
  std::uint64_t h = static_cast<std::uint32_t>(x) * 0x8DA6B343ULL ^ static_cast<std::uint32_t>(y) * 0xD8163841ULL ^
                    static_cast<std::uint32_t>(z) * 0xCB1AB31FULL ^ static_cast<std::uint64_t>(seed) * 0x9E3779B97F4A7C15ULL;
  h ^= h >> 33;
  h *= 0xFF51AFD7ED558CCDULL;
  h ^= h >> 33;
  return static_cast<std::uint32_t>(h);
}

}  // namespace gatsbi::sitl
