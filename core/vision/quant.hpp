#pragma once
// Integer-only requantization (the gemmlowp / TFLite scheme), pinned by test/unit/vision.
//
// A conv accumulator acc (int32, real value acc · s_in · s_w[c]) becomes an int8 output
//   q = clamp(zp_out + roundingDivideByPot(srdhm(acc, M), shift), lo, hi)
// with M in [2^30, 2^31) and shift in [0, 31] such that M · 2^-31 · 2^-shift ≈ s_in · s_w[c] / s_out.
// Multipliers ≥ 1 (left shifts) are not part of the format: the exporter refuses such models.
//
// Rounding rule, exactly:
//  - srdhm (saturating rounding doubling high multiply) = gemmlowp's: (a·b + nudge) / 2^31 with
//    C++ truncating division and nudge = 2^30 for a·b ≥ 0, 1 − 2^30 otherwise. For b > 0 this
//    equals floor((a·b + 2^30) / 2^31): ties at the 2^31 boundary go toward +∞. The SIMD kernels
//    use that shift form; the test checks both forms agree.
//  - roundingDivideByPot = gemmlowp's: x / 2^e rounded to nearest, ties away from zero.
#include <cstdint>
#include <limits>

namespace gatsbi::vision {

constexpr std::int32_t srdhm(std::int32_t a, std::int32_t b) {
  if (a == b && a == std::numeric_limits<std::int32_t>::min()) return std::numeric_limits<std::int32_t>::max();
  const std::int64_t ab = static_cast<std::int64_t>(a) * static_cast<std::int64_t>(b);
  const std::int64_t nudge = ab >= 0 ? (1LL << 30) : (1 - (1LL << 30));
  return static_cast<std::int32_t>((ab + nudge) / (1LL << 31));
}

constexpr std::int32_t roundingDivideByPot(std::int32_t x, int exponent) {
  const std::int32_t mask = static_cast<std::int32_t>((1LL << exponent) - 1);
  const std::int32_t remainder = x & mask;
  const std::int32_t threshold = (mask >> 1) + (x < 0 ? 1 : 0);
  return (x >> exponent) + (remainder > threshold ? 1 : 0);
}

constexpr std::int32_t requantize(std::int32_t acc, std::int32_t multiplier, int shift, std::int32_t zero_point,
                                  std::int32_t lo, std::int32_t hi) {
  std::int32_t v = roundingDivideByPot(srdhm(acc, multiplier), shift) + zero_point;
  return v < lo ? lo : (v > hi ? hi : v);
}

}  // namespace gatsbi::vision
