// AArch64 kernels: the same scheme as kernels_x86.cpp (im2col one output row, then a register-
// tiled GEMM, 2 blocks of 8 output channels × 4 pixels or 1 block × 8 pixels) on the same packed
// weights, with 128-bit registers holding 4 channels of int32 each.
//  - NEON (ARMv8.0, every AArch64 CPU): activations widened to int16 (as for AVX2), weights read
//    from packed_i16 with vld2q, which splits each k pair into two 8-channel vectors, then
//    smlal / smlal2 by lane into int32. |w · x| ≤ 128 · 128 and a layer has at most 9 · 256 taps,
//    so the int32 sums are exact: Σ w · x + (bias − zp_in · Σw) equals the reference's
//    bias + Σ w · (x − zp_in).
//  - NEON dot product (ARMv8.2 SDOT: Cortex-A76/A78, Jetson Orin; not Nano's A57 or Xavier's
//    Carmel): signed int8 activations against packed_i8, 4 products into each int32 lane with no
//    intermediate rounding or saturation, so exact too. It carries its own target attribute and
//    runs only when the platform's HWCAP says the CPU has it (CpuInfo); the rest of the build
//    stays ARMv8.0.
//  - Requantization: vqrdmulh is srdhm for a multiplier ≥ 0 — (2ab + 2^31) >> 32 is
//    floor((ab + 2^30) / 2^31), saturating only at a = b = INT32_MIN, as gemmlowp does — and
//    roundingDivideByPot is written the way quant.hpp writes it. So every int8 kernel here is
//    bit-exact with the reference (vision_kernel_test, run under qemu-aarch64 on x86 hosts).
//  - float: fmla by lane; within rounding of the reference (fused multiply-add).
#include <arm_neon.h>

#include <cstring>

#include "core/vision/kernels.hpp"

namespace gatsbi::vision {
namespace {

// SDOT exists from ARMv8.2 (optional there); GCC declares the intrinsics for armv8.2-a+dotprod.
#define GATSBI_T_DOTPROD __attribute__((target("arch=armv8.2-a+dotprod")))

inline std::int32_t load32(const void* p) {
  std::int32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

inline int32x4_t requantV(int32x4_t acc, const std::int32_t* mult, const std::int32_t* shift, int32x4_t zp,
                          int32x4_t lo, int32x4_t hi) {
  const int32x4_t s = vld1q_s32(shift);
  const int32x4_t x = vqrdmulhq_s32(acc, vld1q_s32(mult));
  // roundingDivideByPot: (x >> s) + (remainder > threshold), ties away from zero.
  const int32x4_t one = vdupq_n_s32(1);
  const int32x4_t mask = vsubq_s32(vshlq_s32(one, s), one);
  const int32x4_t rem = vandq_s32(x, mask);
  const int32x4_t thr = vsubq_s32(vshrq_n_s32(mask, 1), vshrq_n_s32(x, 31));
  int32x4_t r = vshlq_s32(x, vnegq_s32(s));  // sshl by −s: arithmetic shift right, truncating
  r = vsubq_s32(r, vreinterpretq_s32_u32(vcgtq_s32(rem, thr)));
  r = vaddq_s32(r, zp);
  return vminq_s32(vmaxq_s32(r, lo), hi);
}

// Channels [c, c + 8) from two int32x4 already clamped to int8 range; n < 8 stores n of them.
inline void storeI8(std::int8_t* dst, int32x4_t a, int32x4_t b, int n) {
  const int8x8_t q = vqmovn_s16(vcombine_s16(vqmovn_s32(a), vqmovn_s32(b)));
  if (n >= 8) {
    vst1_s8(dst, q);
  } else {
    std::int8_t tmp[8];
    vst1_s8(tmp, q);
    std::memcpy(dst, tmp, static_cast<std::size_t>(n));
  }
}

inline void storeF(float* dst, float32x4_t a, float32x4_t b, int n) {
  if (n >= 8) {
    vst1q_f32(dst, a);
    vst1q_f32(dst + 4, b);
  } else {
    float tmp[8];
    vst1q_f32(tmp, a);
    vst1q_f32(tmp + 4, b);
    std::memcpy(dst, tmp, sizeof(float) * static_cast<std::size_t>(n));
  }
}

// ---- im2col of one output row ---------------------------------------------------------------
// For a fixed ky the kernel's taps are adjacent pixels, i.e. kernel · cin contiguous values
// (unless the input is a channel slice of a wider plane). Columns k_real .. k_padded are zero.

template <typename T, typename Copy>
inline void im2colRow(const ConvLayer& l, const Plane<std::int8_t>& in, int y, int out_w, int row_elems, T* col,
                      Copy copy) {
  const int pad = l.kernel / 2;
  const bool dense = in.pixel_stride == l.cin;
  const int run = dense ? l.kernel * l.cin : l.cin;
  const int taps = dense ? 1 : l.kernel;
  for (int x = 0; x < out_w; ++x) {
    T* dst = col + static_cast<std::ptrdiff_t>(x) * row_elems;
    for (int ky = 0; ky < l.kernel; ++ky) {
      for (int t = 0; t < taps; ++t) {
        copy(in.at(y * l.stride + ky - pad, x * l.stride - pad + t), dst, run);
        dst += run;
      }
    }
    for (int k = l.k_real; k < row_elems; ++k) col[static_cast<std::ptrdiff_t>(x) * row_elems + k] = 0;
  }
}

void im2colS8(const ConvLayer& l, const Plane<std::int8_t>& in, int y, int out_w, std::int8_t* col) {
  im2colRow(l, in, y, out_w, l.k_padded, col, [](const std::int8_t* src, std::int8_t* dst, int run) {
    int i = 0;
    for (; i + 16 <= run; i += 16) vst1q_s8(dst + i, vld1q_s8(src + i));
    for (; i < run; ++i) dst[i] = src[i];
  });
}

void im2colS16(const ConvLayer& l, const Plane<std::int8_t>& in, int y, int out_w, std::int16_t* col) {
  im2colRow(l, in, y, out_w, l.k_padded, col, [](const std::int8_t* src, std::int16_t* dst, int run) {
    int i = 0;
    for (; i + 16 <= run; i += 16) {
      const int8x16_t v = vld1q_s8(src + i);
      vst1q_s16(dst + i, vmovl_s8(vget_low_s8(v)));
      vst1q_s16(dst + i + 8, vmovl_high_s8(v));
    }
    for (; i < run; ++i) dst[i] = src[i];
  });
}

void im2colF(const ConvLayer& l, const Plane<float>& in, int y, int out_w, float* col) {
  const int pad = l.kernel / 2;
  const bool dense = in.pixel_stride == l.cin;
  const int run = dense ? l.kernel * l.cin : l.cin;
  const int taps = dense ? 1 : l.kernel;
  for (int x = 0; x < out_w; ++x) {
    float* dst = col + static_cast<std::ptrdiff_t>(x) * l.k_real;
    for (int ky = 0; ky < l.kernel; ++ky) {
      for (int t = 0; t < taps; ++t) {
        const float* src = in.at(y * l.stride + ky - pad, x * l.stride - pad + t);
        int i = 0;
        for (; i + 4 <= run; i += 4) vst1q_f32(dst + i, vld1q_f32(src + i));
        for (; i < run; ++i) dst[i] = src[i];
        dst += run;
      }
    }
  }
}

// ---- register tiles: P pixels × NB blocks of 8 output channels -------------------------------
// acc[p][b][h]: pixel p, block b, channels 4h .. 4h + 3 of the block. Lane indices must be
// constants, hence the templates on L.

template <int NB, int P>
inline void loadBias(const std::int32_t* bias, int cb0, int32x4_t (&acc)[P][NB][2]) {
  for (int b = 0; b < NB; ++b) {
    const int32x4_t lo = vld1q_s32(bias + (cb0 + b) * 8);
    const int32x4_t hi = vld1q_s32(bias + (cb0 + b) * 8 + 4);
    for (int p = 0; p < P; ++p) {
      acc[p][b][0] = lo;
      acc[p][b][1] = hi;
    }
  }
}

template <int NB, int P>
inline void requantStore(const ConvLayer& l, int32x4_t (&acc)[P][NB][2], int x0, int cb0,
                         const Plane<std::int8_t>& out, int y) {
  const int32x4_t zp = vdupq_n_s32(l.zp_out), lo = vdupq_n_s32(l.lo), hi = vdupq_n_s32(l.hi);
  for (int p = 0; p < P; ++p) {
    for (int b = 0; b < NB; ++b) {
      const int c = (cb0 + b) * 8;
      const int32x4_t r0 = requantV(acc[p][b][0], l.multiplier + c, l.shift + c, zp, lo, hi);
      const int32x4_t r1 = requantV(acc[p][b][1], l.multiplier + c + 4, l.shift + c + 4, zp, lo, hi);
      storeI8(out.at(y, x0 + p) + c, r0, r1, l.cout - c);
    }
  }
}

// NEON: one k pair (k2) of weights, against lanes L and L + 1 of the activations.
template <int L, int NB, int P>
inline void macPair(const std::int16_t* wk2, std::ptrdiff_t block_stride, const int16x4_t (&a)[P],
                    int32x4_t (&acc)[P][NB][2]) {
#pragma GCC unroll 2
  for (int b = 0; b < NB; ++b) {
    const int16x8x2_t w = vld2q_s16(wk2 + b * block_stride);
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) {
      acc[p][b][0] = vmlal_lane_s16(acc[p][b][0], vget_low_s16(w.val[0]), a[p], L);
      acc[p][b][1] = vmlal_high_lane_s16(acc[p][b][1], w.val[0], a[p], L);
      acc[p][b][0] = vmlal_lane_s16(acc[p][b][0], vget_low_s16(w.val[1]), a[p], L + 1);
      acc[p][b][1] = vmlal_high_lane_s16(acc[p][b][1], w.val[1], a[p], L + 1);
    }
  }
}

// One loop over groups of 4 taps (k_padded is a multiple of 4), no tail. smlal by lane takes its
// 16-bit lane operand from v0–v15 only, so with 16 accumulators GCC 12 adds some moves and
// accumulator stores per iteration (see README); SDOT has no such limit.
template <int NB, int P>
inline void tileNeon(const ConvLayer& l, const std::int16_t* col, int x0, int cb0, const Plane<std::int8_t>& out,
                     int y) {
  const int kp = l.k_padded;
  const std::ptrdiff_t block_stride = static_cast<std::ptrdiff_t>(kp / 2) * 16;
  int32x4_t acc[P][NB][2];
  loadBias<NB, P>(l.bias_raw, cb0, acc);
  const std::int16_t* wk = l.packed_i16 + static_cast<std::ptrdiff_t>(cb0) * block_stride;
  const std::int16_t* cp = col + static_cast<std::ptrdiff_t>(x0) * kp;
  for (int k = 0; k < kp; k += 4, wk += 32) {
    int16x4_t a[P];
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) a[p] = vld1_s16(cp + static_cast<std::ptrdiff_t>(p) * kp + k);
    macPair<0, NB, P>(wk, block_stride, a, acc);
    macPair<2, NB, P>(wk + 16, block_stride, a, acc);
  }
  requantStore<NB, P>(l, acc, x0, cb0, out, y);
}

// Dot product: four k4 groups of weights against lanes 0..3 of 16 activation bytes.
template <int L, int NB, int P>
GATSBI_T_DOTPROD inline void dotLane(const std::int8_t* wk4, std::ptrdiff_t block_stride, const int8x16_t (&a)[P],
                                     int32x4_t (&acc)[P][NB][2]) {
#pragma GCC unroll 2
  for (int b = 0; b < NB; ++b) {
    const int8x16_t w0 = vld1q_s8(wk4 + b * block_stride);
    const int8x16_t w1 = vld1q_s8(wk4 + b * block_stride + 16);
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) {
      acc[p][b][0] = vdotq_laneq_s32(acc[p][b][0], w0, a[p], L);
      acc[p][b][1] = vdotq_laneq_s32(acc[p][b][1], w1, a[p], L);
    }
  }
}

template <int NB, int P>
GATSBI_T_DOTPROD inline void tileDot(const ConvLayer& l, const std::int8_t* col, int x0, int cb0,
                                     const Plane<std::int8_t>& out, int y) {
  const int kp = l.k_padded;
  const int k4n = kp / 4;
  const std::ptrdiff_t block_stride = static_cast<std::ptrdiff_t>(k4n) * 32;
  int32x4_t acc[P][NB][2];
  loadBias<NB, P>(l.bias_raw, cb0, acc);
  const std::int8_t* wb = l.packed_i8 + static_cast<std::ptrdiff_t>(cb0) * block_stride;
  const std::int8_t* cp = col + static_cast<std::ptrdiff_t>(x0) * kp;
  int k4 = 0;
  for (; k4 + 4 <= k4n; k4 += 4) {
    int8x16_t a[P];
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) a[p] = vld1q_s8(cp + static_cast<std::ptrdiff_t>(p) * kp + 4 * k4);
    const std::int8_t* wk = wb + static_cast<std::ptrdiff_t>(k4) * 32;
    dotLane<0, NB, P>(wk, block_stride, a, acc);
    dotLane<1, NB, P>(wk + 32, block_stride, a, acc);
    dotLane<2, NB, P>(wk + 64, block_stride, a, acc);
    dotLane<3, NB, P>(wk + 96, block_stride, a, acc);
  }
  for (; k4 < k4n; ++k4) {
    int8x16_t a[P];
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) {
      a[p] = vreinterpretq_s8_s32(vdupq_n_s32(load32(cp + static_cast<std::ptrdiff_t>(p) * kp + 4 * k4)));
    }
    dotLane<0, NB, P>(wb + static_cast<std::ptrdiff_t>(k4) * 32, block_stride, a, acc);
  }
  requantStore<NB, P>(l, acc, x0, cb0, out, y);
}

template <int L, int NB, int P>
inline void fmaLane(const float* wk, std::ptrdiff_t block_stride, const float32x4_t (&a)[P],
                    float32x4_t (&acc)[P][NB][2]) {
#pragma GCC unroll 2
  for (int b = 0; b < NB; ++b) {
    const float32x4_t w0 = vld1q_f32(wk + b * block_stride);
    const float32x4_t w1 = vld1q_f32(wk + b * block_stride + 4);
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) {
      acc[p][b][0] = vfmaq_laneq_f32(acc[p][b][0], w0, a[p], L);
      acc[p][b][1] = vfmaq_laneq_f32(acc[p][b][1], w1, a[p], L);
    }
  }
}

template <int NB, int P>
inline void tileFloat(const ConvLayer& l, const float* col, int x0, int cb0, const Plane<float>& out, int y) {
  const int kn = l.k_real;
  const std::ptrdiff_t block_stride = static_cast<std::ptrdiff_t>(kn) * 8;
  float32x4_t acc[P][NB][2];
  for (int b = 0; b < NB; ++b) {
    const float32x4_t lo = vld1q_f32(l.bias_f + (cb0 + b) * 8);
    const float32x4_t hi = vld1q_f32(l.bias_f + (cb0 + b) * 8 + 4);
    for (int p = 0; p < P; ++p) {
      acc[p][b][0] = lo;
      acc[p][b][1] = hi;
    }
  }
  const float* wb = l.packed_f + static_cast<std::ptrdiff_t>(cb0) * block_stride;
  const float* cp = col + static_cast<std::ptrdiff_t>(x0) * kn;
  int k = 0;
  for (; k + 4 <= kn; k += 4) {
    float32x4_t a[P];
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) a[p] = vld1q_f32(cp + static_cast<std::ptrdiff_t>(p) * kn + k);
    const float* wk = wb + static_cast<std::ptrdiff_t>(k) * 8;
    fmaLane<0, NB, P>(wk, block_stride, a, acc);
    fmaLane<1, NB, P>(wk + 8, block_stride, a, acc);
    fmaLane<2, NB, P>(wk + 16, block_stride, a, acc);
    fmaLane<3, NB, P>(wk + 24, block_stride, a, acc);
  }
  for (; k < kn; ++k) {
    float32x4_t a[P];
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) a[p] = vld1q_dup_f32(cp + static_cast<std::ptrdiff_t>(p) * kn + k);
    fmaLane<0, NB, P>(wb + static_cast<std::ptrdiff_t>(k) * 8, block_stride, a, acc);
  }
  const float32x4_t zero = vdupq_n_f32(0.0f);
  for (int p = 0; p < P; ++p) {
    for (int b = 0; b < NB; ++b) {
      const int c = (cb0 + b) * 8;
      float32x4_t r0 = acc[p][b][0], r1 = acc[p][b][1];
      if (l.relu) {
        r0 = vmaxq_f32(r0, zero);
        r1 = vmaxq_f32(r1, zero);
      }
      storeF(out.at(y, x0 + p) + c, r0, r1, l.cout - c);
    }
  }
}

// Row loop shared by all kernels: two channel blocks × 4 pixels, or one block × 8 pixels.
#define GATSBI_NEON_ROWS(TILE, COL)                                \
  const int cbn = l.cout_padded / 8;                               \
  const int w = out.width;                                         \
  for (int cb = 0; cb < cbn; cb += 2) {                            \
    int x = 0;                                                     \
    if (cb + 1 < cbn) {                                            \
      for (; x + 4 <= w; x += 4) TILE<2, 4>(l, COL, x, cb, out, y); \
      for (; x < w; ++x) TILE<2, 1>(l, COL, x, cb, out, y);        \
    } else {                                                       \
      for (; x + 8 <= w; x += 8) TILE<1, 8>(l, COL, x, cb, out, y); \
      for (; x < w; ++x) TILE<1, 1>(l, COL, x, cb, out, y);        \
    }                                                              \
  }

void convNeon(const ConvLayer& l, const Plane<std::int8_t>& in, const Plane<std::int8_t>& out, int y0, int y1,
              const Scratch& s) {
  auto* col = static_cast<std::int16_t*>(s.data);
  for (int y = y0; y < y1; ++y) {
    im2colS16(l, in, y, out.width, col);
    GATSBI_NEON_ROWS(tileNeon, col)
  }
}

GATSBI_T_DOTPROD void convNeonDot(const ConvLayer& l, const Plane<std::int8_t>& in, const Plane<std::int8_t>& out,
                                  int y0, int y1, const Scratch& s) {
  auto* col = static_cast<std::int8_t*>(s.data);
  for (int y = y0; y < y1; ++y) {
    im2colS8(l, in, y, out.width, col);
    GATSBI_NEON_ROWS(tileDot, col)
  }
}

void convFloatNeon(const ConvLayer& l, const Plane<float>& in, const Plane<float>& out, int y0, int y1,
                   const Scratch& s) {
  auto* col = static_cast<float*>(s.data);
  for (int y = y0; y < y1; ++y) {
    im2colF(l, in, y, out.width, col);
    GATSBI_NEON_ROWS(tileFloat, col)
  }
}

}  // namespace

namespace detail {
bool simdKernels(KernelIsa isa, const CpuInfo& cpu, KernelSet& out) {
  switch (isa) {
    case KernelIsa::kNeon:
      out = KernelSet{isa, &convNeon, &convFloatNeon};
      return true;
    case KernelIsa::kNeonDot:
      if ((cpu.linux_hwcap & kHwcapAsimdDp) == 0) return false;
      out = KernelSet{isa, &convNeonDot, &convFloatNeon};
      return true;
    default:
      return false;
  }
}
}  // namespace detail

}  // namespace gatsbi::vision
