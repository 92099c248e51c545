// Pins the requantization rounding rule (core/vision/quant.hpp) to exact values.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <random>

#include "core/vision/quant.hpp"

namespace gatsbi::vision {
namespace {

constexpr std::int32_t kHalf = 1 << 30;  // 0.5 as a Q31 multiplier

TEST(VisionQuant, SrdhmRoundsTiesTowardPositiveInfinity) {
  EXPECT_EQ(srdhm(1, kHalf), 1);    // 0.5 → 1
  EXPECT_EQ(srdhm(-1, kHalf), 0);   // −0.5 → 0
  EXPECT_EQ(srdhm(3, kHalf), 2);    // 1.5 → 2
  EXPECT_EQ(srdhm(-3, kHalf), -1);  // −1.5 → −1
  EXPECT_EQ(srdhm(4, kHalf), 2);
  EXPECT_EQ(srdhm(-4, kHalf), -2);
  EXPECT_EQ(srdhm(1000, 0), 0);
  EXPECT_EQ(srdhm(std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::min()),
            std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(srdhm(123456789, 0x7FFFFFFF), 123456789);  // multiplier ≈ 1 − 2^−31
}

TEST(VisionQuant, RoundingDivideByPotTiesAwayFromZero) {
  EXPECT_EQ(roundingDivideByPot(5, 1), 3);
  EXPECT_EQ(roundingDivideByPot(-5, 1), -3);
  EXPECT_EQ(roundingDivideByPot(4, 1), 2);
  EXPECT_EQ(roundingDivideByPot(-4, 1), -2);
  EXPECT_EQ(roundingDivideByPot(6, 2), 2);    // 1.5 → 2
  EXPECT_EQ(roundingDivideByPot(-6, 2), -2);  // −1.5 → −2
  EXPECT_EQ(roundingDivideByPot(7, 2), 2);
  EXPECT_EQ(roundingDivideByPot(-7, 2), -2);
  EXPECT_EQ(roundingDivideByPot(5, 2), 1);
  EXPECT_EQ(roundingDivideByPot(-5, 2), -1);
  EXPECT_EQ(roundingDivideByPot(-123, 0), -123);
  EXPECT_EQ(roundingDivideByPot(std::numeric_limits<std::int32_t>::max(), 31), 1);
  EXPECT_EQ(roundingDivideByPot(std::numeric_limits<std::int32_t>::min(), 31), -1);
}

TEST(VisionQuant, RequantizeAddsZeroPointAndClamps) {
  // 1000 · 0.5 / 4 = 125, plus zero point −128 = −3.
  EXPECT_EQ(requantize(1000, kHalf, 2, -128, -128, 127), -3);
  EXPECT_EQ(requantize(1'000'000'000, kHalf, 2, -128, -128, 127), 127);
  EXPECT_EQ(requantize(-1'000'000'000, kHalf, 2, 0, -128, 127), -128);
  // Fused ReLU: the lower clamp is the zero point.
  EXPECT_EQ(requantize(-1000, kHalf, 2, -100, -100, 127), -100);
  EXPECT_EQ(requantize(-1000, kHalf, 2, -100, -128, 127), -128);  // −225 clamps
}

// The SIMD kernels compute srdhm as floor((a·b + 2^30) / 2^31) for b ≥ 0; it must be the same.
TEST(VisionQuant, ShiftFormEqualsSrdhmForNonNegativeMultipliers) {
  std::mt19937 rng(42);
  std::uniform_int_distribution<std::int32_t> a(std::numeric_limits<std::int32_t>::min() + 1,
                                                std::numeric_limits<std::int32_t>::max());
  std::uniform_int_distribution<std::int32_t> b(0, std::numeric_limits<std::int32_t>::max());
  for (int i = 0; i < 200000; ++i) {
    const std::int32_t x = i < 1000 ? (i - 500) : a(rng), m = i % 7 == 0 ? kHalf : b(rng);
    const std::int64_t ab = static_cast<std::int64_t>(x) * m;
    const auto shift_form = static_cast<std::int32_t>((ab + (1LL << 30)) >> 31);
    ASSERT_EQ(shift_form, srdhm(x, m)) << x << " " << m;
  }
}

}  // namespace
}  // namespace gatsbi::vision
