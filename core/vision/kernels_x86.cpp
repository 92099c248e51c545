// x86-64 kernels: im2col one output row, then a register-tiled GEMM against weights packed for
// 8 output channels per 256-bit register.
//  - AVX2: activations widened to int16, vpmaddwd pairs (exact: |x · w| ≤ 128 · 127).
//  - AVX-VNNI / AVX-512 VNNI (256-bit): vpdpbusd on u8 = x ^ 0x80 (= x + 128) and s8 weights, the
//    128 · Σw offset folded into the bias. vpdpbusd adds 4 products into int32 without
//    intermediate saturation, so the result equals the reference exactly.
//  - Requantization in SIMD reproduces quant.hpp's rule exactly (see requantV).
//  - float: AVX2 + FMA, same tiling; used for the float path and for the int8/float comparison.
// Each function carries its own target attribute; nothing here runs unless the CPU reports the
// feature (simdKernels), so the rest of the build keeps the baseline ISA.
#include <cpuid.h>
#include <immintrin.h>

#include <cstring>

#include "core/vision/kernels.hpp"

namespace gatsbi::vision {
namespace {

#define GATSBI_T_AVX2 __attribute__((target("avx2,fma")))
#define GATSBI_T_AVXVNNI __attribute__((target("avx2,fma,avxvnni")))
#define GATSBI_T_AVX512VNNI __attribute__((target("avx2,fma,avx512f,avx512vl,avx512vnni")))

GATSBI_T_AVX2 inline __m256i requantV(__m256i acc, const std::int32_t* mult, const std::int32_t* shift,
                                      __m256i zp, __m256i lo, __m256i hi) {
  const __m256i m = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(mult));
  const __m256i s = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(shift));
  // srdhm for b ≥ 0: floor((a · b + 2^30) / 2^31). The low 32 bits of a logical 64-bit shift by 31
  // are bits 31..62, the same as an arithmetic shift's, and the result fits in 32 bits.
  const __m256i nudge = _mm256_set1_epi64x(1LL << 30);
  __m256i even = _mm256_mul_epi32(acc, m);
  __m256i odd = _mm256_mul_epi32(_mm256_srli_epi64(acc, 32), _mm256_srli_epi64(m, 32));
  even = _mm256_srli_epi64(_mm256_add_epi64(even, nudge), 31);
  odd = _mm256_slli_epi64(_mm256_srli_epi64(_mm256_add_epi64(odd, nudge), 31), 32);
  const __m256i x = _mm256_blend_epi32(even, odd, 0xAA);
  // roundingDivideByPot: ties away from zero.
  const __m256i one = _mm256_set1_epi32(1);
  const __m256i mask = _mm256_sub_epi32(_mm256_sllv_epi32(one, s), one);
  const __m256i rem = _mm256_and_si256(x, mask);
  const __m256i thr = _mm256_sub_epi32(_mm256_srai_epi32(mask, 1), _mm256_srai_epi32(x, 31));
  __m256i r = _mm256_sub_epi32(_mm256_srav_epi32(x, s), _mm256_cmpgt_epi32(rem, thr));
  r = _mm256_add_epi32(r, zp);
  return _mm256_min_epi32(_mm256_max_epi32(r, lo), hi);
}

GATSBI_T_AVX2 inline void storeI8(std::int8_t* dst, __m256i v, int n) {
  const __m128i w16 = _mm_packs_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  const __m128i b8 = _mm_packs_epi16(w16, w16);
  if (n >= 8) {
    _mm_storel_epi64(reinterpret_cast<__m128i*>(dst), b8);
  } else {
    alignas(16) std::int8_t tmp[16];
    _mm_store_si128(reinterpret_cast<__m128i*>(tmp), b8);
    std::memcpy(dst, tmp, static_cast<std::size_t>(n));
  }
}

GATSBI_T_AVX2 inline void storeF(float* dst, __m256 v, int n) {
  if (n >= 8) {
    _mm256_storeu_ps(dst, v);
  } else {
    alignas(32) float tmp[8];
    _mm256_store_ps(tmp, v);
    std::memcpy(dst, tmp, sizeof(float) * static_cast<std::size_t>(n));
  }
}

// ---- im2col of one output row ---------------------------------------------------------------
// For a fixed ky the kernel's taps are adjacent pixels, i.e. kernel · cin contiguous values.

GATSBI_T_AVX2 void im2colU8(const ConvLayer& l, const Plane<std::int8_t>& in, int y, int out_w, std::uint8_t* col) {
  const int pad = l.kernel / 2;
  // Adjacent taps are contiguous unless the input is a channel slice of a wider plane.
  const bool dense = in.pixel_stride == l.cin;
  const int run = dense ? l.kernel * l.cin : l.cin;
  const int taps = dense ? 1 : l.kernel;
  const __m128i flip = _mm_set1_epi8(static_cast<char>(0x80));
  for (int x = 0; x < out_w; ++x) {
    std::uint8_t* dst = col + static_cast<std::ptrdiff_t>(x) * l.k_padded;
    for (int ky = 0; ky < l.kernel; ++ky) {
      for (int t = 0; t < taps; ++t) {
        const std::int8_t* src = in.at(y * l.stride + ky - pad, x * l.stride - pad + t);
        int i = 0;
        for (; i + 16 <= run; i += 16) {
          const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i));
          _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + i), _mm_xor_si128(v, flip));
        }
        for (; i < run; ++i) dst[i] = static_cast<std::uint8_t>(src[i] ^ 0x80);
        dst += run;
      }
    }
    for (int k = l.k_real; k < l.k_padded; ++k) col[static_cast<std::ptrdiff_t>(x) * l.k_padded + k] = 0;
  }
}

GATSBI_T_AVX2 void im2colI16(const ConvLayer& l, const Plane<std::int8_t>& in, int y, int out_w, std::int16_t* col) {
  const int pad = l.kernel / 2;
  const bool dense = in.pixel_stride == l.cin;
  const int run = dense ? l.kernel * l.cin : l.cin;
  const int taps = dense ? 1 : l.kernel;
  for (int x = 0; x < out_w; ++x) {
    std::int16_t* dst = col + static_cast<std::ptrdiff_t>(x) * l.k_padded;
    for (int ky = 0; ky < l.kernel; ++ky) {
      for (int t = 0; t < taps; ++t) {
        const std::int8_t* src = in.at(y * l.stride + ky - pad, x * l.stride - pad + t);
        int i = 0;
        for (; i + 16 <= run; i += 16) {
          const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i));
          _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst + i), _mm256_cvtepi8_epi16(v));
        }
        for (; i < run; ++i) dst[i] = src[i];
        dst += run;
      }
    }
    for (int k = l.k_real; k < l.k_padded; ++k) col[static_cast<std::ptrdiff_t>(x) * l.k_padded + k] = 0;
  }
}

GATSBI_T_AVX2 void im2colF(const ConvLayer& l, const Plane<float>& in, int y, int out_w, float* col) {
  const int pad = l.kernel / 2;
  const bool dense = in.pixel_stride == l.cin;
  const int run = dense ? l.kernel * l.cin : l.cin;
  const int taps = dense ? 1 : l.kernel;
  for (int x = 0; x < out_w; ++x) {
    float* dst = col + static_cast<std::ptrdiff_t>(x) * l.k_real;
    for (int ky = 0; ky < l.kernel; ++ky) {
      for (int t = 0; t < taps; ++t) {
        const float* src = in.at(y * l.stride + ky - pad, x * l.stride - pad + t);
        for (int i = 0; i < run; i += 8) {
          if (i + 8 <= run) {
            _mm256_storeu_ps(dst + i, _mm256_loadu_ps(src + i));
          } else {
            for (int j = i; j < run; ++j) dst[j] = src[j];
          }
        }
        dst += run;
      }
    }
  }
}

// ---- register tiles: P pixels × NB blocks of 8 output channels -------------------------------

inline std::int32_t load32(const void* p) {
  std::int32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

#define GATSBI_VNNI_TILE(NAME, TARGET, DPBUSD)                                                              \
  template <int NB, int P>                                                                                  \
  TARGET inline void NAME(const ConvLayer& l, const std::uint8_t* col, int x0, int cb0,                     \
                          const Plane<std::int8_t>& out, int y) {                                           \
    const int k4n = l.k_padded / 4;                                                                         \
    __m256i acc[P][NB];                                                                                     \
    _Pragma("GCC unroll 8") for (int b = 0; b < NB; ++b) {                                                  \
      const __m256i bias = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(l.bias_u8 + (cb0 + b) * 8)); \
      _Pragma("GCC unroll 8") for (int p = 0; p < P; ++p) acc[p][b] = bias;                                 \
    }                                                                                                       \
    const std::int8_t* wb = l.packed_i8 + static_cast<std::ptrdiff_t>(cb0) * k4n * 32;                      \
    const std::uint8_t* cp = col + static_cast<std::ptrdiff_t>(x0) * l.k_padded;                            \
    for (int k4 = 0; k4 < k4n; ++k4) {                                                                      \
      __m256i w[NB];                                                                                        \
      _Pragma("GCC unroll 8") for (int b = 0; b < NB; ++b) w[b] =                                           \
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(wb + (static_cast<std::ptrdiff_t>(b) * k4n + k4) * 32)); \
      _Pragma("GCC unroll 8") for (int p = 0; p < P; ++p) {                                                 \
        const __m256i a = _mm256_set1_epi32(load32(cp + static_cast<std::ptrdiff_t>(p) * l.k_padded + 4 * k4)); \
        _Pragma("GCC unroll 8") for (int b = 0; b < NB; ++b) acc[p][b] = DPBUSD(acc[p][b], a, w[b]);        \
      }                                                                                                     \
    }                                                                                                       \
    const __m256i zp = _mm256_set1_epi32(l.zp_out), lo = _mm256_set1_epi32(l.lo), hi = _mm256_set1_epi32(l.hi); \
    _Pragma("GCC unroll 8") for (int p = 0; p < P; ++p) {                                                   \
      _Pragma("GCC unroll 8") for (int b = 0; b < NB; ++b) {                                                \
        const int c = (cb0 + b) * 8;                                                                        \
        const __m256i r = requantV(acc[p][b], l.multiplier + c, l.shift + c, zp, lo, hi);                   \
        storeI8(out.at(y, x0 + p) + c, r, l.cout - c);                                                      \
      }                                                                                                     \
    }                                                                                                       \
  }

GATSBI_VNNI_TILE(tileAvxVnni, GATSBI_T_AVXVNNI, _mm256_dpbusd_avx_epi32)
GATSBI_VNNI_TILE(tileAvx512Vnni, GATSBI_T_AVX512VNNI, _mm256_dpbusd_epi32)

// The two hot tiles written out with named accumulators: GCC's register allocator shuffles an
// array of accumulators through extra moves (and a spill) around vpdpbusd's tied operand.
#define GATSBI_VNNI_MAIN_TILES(NAME, TARGET, DPBUSD)                                                          \
  TARGET inline void NAME##24(const ConvLayer& l, const std::uint8_t* col, int x0, int cb0,                      \
                              const Plane<std::int8_t>& out, int y) {                                            \
    const int k4n = l.k_padded / 4;                                                                              \
    const std::ptrdiff_t kp = l.k_padded;                                                                        \
    const __m256i b0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(l.bias_u8 + cb0 * 8));               \
    const __m256i b1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(l.bias_u8 + cb0 * 8 + 8));           \
    __m256i a00 = b0, a01 = b1, a10 = b0, a11 = b1, a20 = b0, a21 = b1, a30 = b0, a31 = b1;                      \
    const std::int8_t* w0p = l.packed_i8 + static_cast<std::ptrdiff_t>(cb0) * k4n * 32;                          \
    const std::int8_t* w1p = w0p + static_cast<std::ptrdiff_t>(k4n) * 32;                                        \
    const std::uint8_t* c0 = col + static_cast<std::ptrdiff_t>(x0) * kp;                                         \
    for (int k4 = 0; k4 < k4n; ++k4) {                                                                           \
      const __m256i w0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w0p + 32 * k4));                    \
      const __m256i w1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w1p + 32 * k4));                    \
      const __m256i p0 = _mm256_set1_epi32(load32(c0 + 4 * k4));                                                 \
      const __m256i p1 = _mm256_set1_epi32(load32(c0 + kp + 4 * k4));                                            \
      const __m256i p2 = _mm256_set1_epi32(load32(c0 + 2 * kp + 4 * k4));                                        \
      const __m256i p3 = _mm256_set1_epi32(load32(c0 + 3 * kp + 4 * k4));                                        \
      a00 = DPBUSD(a00, p0, w0);                                                                                 \
      a01 = DPBUSD(a01, p0, w1);                                                                                 \
      a10 = DPBUSD(a10, p1, w0);                                                                                 \
      a11 = DPBUSD(a11, p1, w1);                                                                                 \
      a20 = DPBUSD(a20, p2, w0);                                                                                 \
      a21 = DPBUSD(a21, p2, w1);                                                                                 \
      a30 = DPBUSD(a30, p3, w0);                                                                                 \
      a31 = DPBUSD(a31, p3, w1);                                                                                 \
    }                                                                                                            \
    const __m256i zp = _mm256_set1_epi32(l.zp_out), lo = _mm256_set1_epi32(l.lo), hi = _mm256_set1_epi32(l.hi); \
    const int c = cb0 * 8;                                                                                       \
    const __m256i accs[8] = {a00, a01, a10, a11, a20, a21, a30, a31};                                            \
    for (int p = 0; p < 4; ++p) {                                                                                \
      for (int b = 0; b < 2; ++b) {                                                                              \
        const __m256i r = requantV(accs[2 * p + b], l.multiplier + c + 8 * b, l.shift + c + 8 * b, zp, lo, hi);  \
        storeI8(out.at(y, x0 + p) + c + 8 * b, r, l.cout - c - 8 * b);                                           \
      }                                                                                                          \
    }                                                                                                            \
  }                                                                                                              \
  TARGET inline void NAME##18(const ConvLayer& l, const std::uint8_t* col, int x0, int cb0,                      \
                              const Plane<std::int8_t>& out, int y) {                                            \
    const int k4n = l.k_padded / 4;                                                                              \
    const std::ptrdiff_t kp = l.k_padded;                                                                        \
    const __m256i b0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(l.bias_u8 + cb0 * 8));               \
    __m256i a0 = b0, a1 = b0, a2 = b0, a3 = b0, a4 = b0, a5 = b0, a6 = b0, a7 = b0;                              \
    const std::int8_t* w0p = l.packed_i8 + static_cast<std::ptrdiff_t>(cb0) * k4n * 32;                          \
    const std::uint8_t* c0 = col + static_cast<std::ptrdiff_t>(x0) * kp;                                         \
    for (int k4 = 0; k4 < k4n; ++k4) {                                                                           \
      const __m256i w0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w0p + 32 * k4));                    \
      const std::uint8_t* q = c0 + 4 * k4;                                                                       \
      a0 = DPBUSD(a0, _mm256_set1_epi32(load32(q)), w0);                                                         \
      a1 = DPBUSD(a1, _mm256_set1_epi32(load32(q + kp)), w0);                                                    \
      a2 = DPBUSD(a2, _mm256_set1_epi32(load32(q + 2 * kp)), w0);                                                \
      a3 = DPBUSD(a3, _mm256_set1_epi32(load32(q + 3 * kp)), w0);                                                \
      a4 = DPBUSD(a4, _mm256_set1_epi32(load32(q + 4 * kp)), w0);                                                \
      a5 = DPBUSD(a5, _mm256_set1_epi32(load32(q + 5 * kp)), w0);                                                \
      a6 = DPBUSD(a6, _mm256_set1_epi32(load32(q + 6 * kp)), w0);                                                \
      a7 = DPBUSD(a7, _mm256_set1_epi32(load32(q + 7 * kp)), w0);                                                \
    }                                                                                                            \
    const __m256i zp = _mm256_set1_epi32(l.zp_out), lo = _mm256_set1_epi32(l.lo), hi = _mm256_set1_epi32(l.hi); \
    const int c = cb0 * 8;                                                                                       \
    const __m256i accs[8] = {a0, a1, a2, a3, a4, a5, a6, a7};                                                    \
    for (int p = 0; p < 8; ++p) {                                                                                \
      storeI8(out.at(y, x0 + p) + c, requantV(accs[p], l.multiplier + c, l.shift + c, zp, lo, hi), l.cout - c);  \
    }                                                                                                            \
  }

GATSBI_VNNI_MAIN_TILES(mainAvxVnni, GATSBI_T_AVXVNNI, _mm256_dpbusd_avx_epi32)
GATSBI_VNNI_MAIN_TILES(mainAvx512Vnni, GATSBI_T_AVX512VNNI, _mm256_dpbusd_epi32)

template <int NB, int P>
GATSBI_T_AVX2 inline void tileAvx2(const ConvLayer& l, const std::int16_t* col, int x0, int cb0,
                                   const Plane<std::int8_t>& out, int y) {
  const int k2n = l.k_padded / 2;
  __m256i acc[P][NB];
#pragma GCC unroll 8
  for (int b = 0; b < NB; ++b) {
    const __m256i bias = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(l.bias_raw + (cb0 + b) * 8));
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) acc[p][b] = bias;
  }
  const std::int16_t* wb = l.packed_i16 + static_cast<std::ptrdiff_t>(cb0) * k2n * 16;
  const std::int16_t* cp = col + static_cast<std::ptrdiff_t>(x0) * l.k_padded;
  for (int k2 = 0; k2 < k2n; ++k2) {
    __m256i w[NB];
#pragma GCC unroll 8
    for (int b = 0; b < NB; ++b) {
      w[b] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(wb + (static_cast<std::ptrdiff_t>(b) * k2n + k2) * 16));
    }
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) {
      const __m256i a = _mm256_set1_epi32(load32(cp + static_cast<std::ptrdiff_t>(p) * l.k_padded + 2 * k2));
#pragma GCC unroll 8
      for (int b = 0; b < NB; ++b) acc[p][b] = _mm256_add_epi32(acc[p][b], _mm256_madd_epi16(a, w[b]));
    }
  }
  const __m256i zp = _mm256_set1_epi32(l.zp_out), lo = _mm256_set1_epi32(l.lo), hi = _mm256_set1_epi32(l.hi);
#pragma GCC unroll 8
  for (int p = 0; p < P; ++p) {
#pragma GCC unroll 8
    for (int b = 0; b < NB; ++b) {
      const int c = (cb0 + b) * 8;
      const __m256i r = requantV(acc[p][b], l.multiplier + c, l.shift + c, zp, lo, hi);
      storeI8(out.at(y, x0 + p) + c, r, l.cout - c);
    }
  }
}

template <int NB, int P>
GATSBI_T_AVX2 inline void tileFloat(const ConvLayer& l, const float* col, int x0, int cb0, const Plane<float>& out,
                                    int y) {
  const int kn = l.k_real;
  __m256 acc[P][NB];
#pragma GCC unroll 8
  for (int b = 0; b < NB; ++b) {
    const __m256 bias = _mm256_loadu_ps(l.bias_f + (cb0 + b) * 8);
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) acc[p][b] = bias;
  }
  const float* wb = l.packed_f + static_cast<std::ptrdiff_t>(cb0) * kn * 8;
  const float* cp = col + static_cast<std::ptrdiff_t>(x0) * kn;
  for (int k = 0; k < kn; ++k) {
    __m256 w[NB];
#pragma GCC unroll 8
    for (int b = 0; b < NB; ++b) w[b] = _mm256_loadu_ps(wb + (static_cast<std::ptrdiff_t>(b) * kn + k) * 8);
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) {
      const __m256 a = _mm256_broadcast_ss(cp + static_cast<std::ptrdiff_t>(p) * kn + k);
#pragma GCC unroll 8
      for (int b = 0; b < NB; ++b) acc[p][b] = _mm256_fmadd_ps(a, w[b], acc[p][b]);
    }
  }
  const __m256 zero = _mm256_setzero_ps();
#pragma GCC unroll 8
  for (int p = 0; p < P; ++p) {
#pragma GCC unroll 8
    for (int b = 0; b < NB; ++b) {
      const int c = (cb0 + b) * 8;
      storeF(out.at(y, x0 + p) + c, l.relu ? _mm256_max_ps(acc[p][b], zero) : acc[p][b], l.cout - c);
    }
  }
}

// Row loop shared by all ISAs: two channel blocks × 4 pixels, or one block × 8 pixels.
#define GATSBI_ROWS2(TILE24, TILE18, TILE, COL)                         \
  const int cbn = l.cout_padded / 8;                                    \
  const int w = out.width;                                              \
  for (int cb = 0; cb < cbn; cb += 2) {                                 \
    int x = 0;                                                          \
    if (cb + 1 < cbn) {                                                 \
      for (; x + 4 <= w; x += 4) TILE24(l, COL, x, cb, out, y);         \
      for (; x < w; ++x) TILE<2, 1>(l, COL, x, cb, out, y);             \
    } else {                                                            \
      for (; x + 8 <= w; x += 8) TILE18(l, COL, x, cb, out, y);         \
      for (; x < w; ++x) TILE<1, 1>(l, COL, x, cb, out, y);             \
    }                                                                   \
  }
#define GATSBI_ROWS(TILE, COL) GATSBI_ROWS2((TILE<2, 4>), (TILE<1, 8>), TILE, COL)

GATSBI_T_AVXVNNI void convAvxVnni(const ConvLayer& l, const Plane<std::int8_t>& in, const Plane<std::int8_t>& out,
                                  int y0, int y1, const Scratch& s) {
  auto* col = static_cast<std::uint8_t*>(s.data);
  for (int y = y0; y < y1; ++y) {
    im2colU8(l, in, y, out.width, col);
    GATSBI_ROWS2(mainAvxVnni24, mainAvxVnni18, tileAvxVnni, col)
  }
}

GATSBI_T_AVX512VNNI void convAvx512Vnni(const ConvLayer& l, const Plane<std::int8_t>& in,
                                        const Plane<std::int8_t>& out, int y0, int y1, const Scratch& s) {
  auto* col = static_cast<std::uint8_t*>(s.data);
  for (int y = y0; y < y1; ++y) {
    im2colU8(l, in, y, out.width, col);
    GATSBI_ROWS2(mainAvx512Vnni24, mainAvx512Vnni18, tileAvx512Vnni, col)
  }
}

GATSBI_T_AVX2 void convAvx2(const ConvLayer& l, const Plane<std::int8_t>& in, const Plane<std::int8_t>& out, int y0,
                            int y1, const Scratch& s) {
  auto* col = static_cast<std::int16_t*>(s.data);
  for (int y = y0; y < y1; ++y) {
    im2colI16(l, in, y, out.width, col);
    GATSBI_ROWS(tileAvx2, col)
  }
}

GATSBI_T_AVX2 void convFloatAvx2(const ConvLayer& l, const Plane<float>& in, const Plane<float>& out, int y0, int y1,
                                 const Scratch& s) {
  auto* col = static_cast<float*>(s.data);
  for (int y = y0; y < y1; ++y) {
    im2colF(l, in, y, out.width, col);
    GATSBI_ROWS(tileFloat, col)
  }
}

bool hasAvx2() { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); }

// AVX-VNNI is CPUID.(EAX=7, ECX=1):EAX bit 4; read directly because not every compiler's
// __builtin_cpu_supports knows it (clang 14 does not). The OS's YMM state is covered by hasAvx2().
bool hasAvxVnni() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (__get_cpuid_count(7, 1, &a, &b, &c, &d) == 0) return false;
  return (a & (1u << 4)) != 0;
}

}  // namespace

namespace detail {
bool simdKernels(KernelIsa isa, const CpuInfo&, KernelSet& out) {
  if (!hasAvx2()) return false;
  switch (isa) {
    case KernelIsa::kAvx2:
      out = KernelSet{isa, &convAvx2, &convFloatAvx2};
      return true;
    case KernelIsa::kAvxVnni:
      if (!hasAvxVnni()) return false;
      out = KernelSet{isa, &convAvxVnni, &convFloatAvx2};
      return true;
    case KernelIsa::kAvx512Vnni:
      if (!__builtin_cpu_supports("avx512vnni") || !__builtin_cpu_supports("avx512vl")) return false;
      out = KernelSet{isa, &convAvx512Vnni, &convFloatAvx2};
      return true;
    case KernelIsa::kScalar:
    case KernelIsa::kNeon:
    case KernelIsa::kNeonDot:
      return false;
  }
  return false;
}
}  // namespace detail

}  // namespace gatsbi::vision
