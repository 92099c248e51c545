// The reference kernels: direct convolution, one output at a time, written for clarity. Every
// SIMD kernel must match convInt8Reference bit for bit.
#include "core/vision/kernels.hpp"
#include "core/vision/quant.hpp"

namespace gatsbi::vision {

std::string_view toString(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::kScalar: return "scalar";
    case KernelIsa::kAvx2: return "avx2";
    case KernelIsa::kAvxVnni: return "avx-vnni";
    case KernelIsa::kAvx512Vnni: return "avx512-vnni";
    case KernelIsa::kNeon: return "neon";
    case KernelIsa::kNeonDot: return "neon-dotprod";
  }
  return "unknown";
}

namespace detail {

void convInt8Reference(const ConvLayer& l, const Plane<std::int8_t>& in, const Plane<std::int8_t>& out, int y0,
                       int y1, const Scratch&) {
  const int pad = l.kernel / 2;
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < out.width; ++x) {
      std::int8_t* dst = out.at(y, x);
      for (int co = 0; co < l.cout; ++co) {
        std::int32_t acc = l.bias[co];
        const std::int8_t* w = l.weights + static_cast<std::ptrdiff_t>(co) * l.k_real;
        for (int ky = 0; ky < l.kernel; ++ky) {
          for (int kx = 0; kx < l.kernel; ++kx) {
            // The border holds zp_in, so padded taps contribute w · 0.
            const std::int8_t* src = in.at(y * l.stride + ky - pad, x * l.stride + kx - pad);
            for (int ci = 0; ci < l.cin; ++ci) acc += static_cast<std::int32_t>(*w++) * (src[ci] - l.zp_in);
          }
        }
        dst[co] = static_cast<std::int8_t>(requantize(acc, l.multiplier[co], l.shift[co], l.zp_out, l.lo, l.hi));
      }
    }
  }
}

void convFloatReference(const ConvLayer& l, const Plane<float>& in, const Plane<float>& out, int y0, int y1,
                        const Scratch&) {
  const int pad = l.kernel / 2;
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < out.width; ++x) {
      float* dst = out.at(y, x);
      for (int co = 0; co < l.cout; ++co) {
        float acc = l.bias_f[co];
        const float* w = l.weights_f + static_cast<std::ptrdiff_t>(co) * l.k_real;
        for (int ky = 0; ky < l.kernel; ++ky) {
          for (int kx = 0; kx < l.kernel; ++kx) {
            const float* src = in.at(y * l.stride + ky - pad, x * l.stride + kx - pad);
            for (int ci = 0; ci < l.cin; ++ci) acc += *w++ * src[ci];
          }
        }
        dst[co] = (l.relu && acc < 0.0f) ? 0.0f : acc;
      }
    }
  }
}

}  // namespace detail

bool isaAvailable(KernelIsa isa, const CpuInfo& cpu) {
  if (isa == KernelIsa::kScalar) return true;
  KernelSet ks;
  return detail::simdKernels(isa, cpu, ks);
}

int isaLevel(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::kScalar: return 0;
    case KernelIsa::kAvx2:
    case KernelIsa::kNeon: return 1;
    case KernelIsa::kAvxVnni:
    case KernelIsa::kNeonDot: return 2;
    case KernelIsa::kAvx512Vnni: return 3;
  }
  return 0;
}

KernelIsa bestIsaAtOrBelow(KernelIsa cap, const CpuInfo& cpu) {
  constexpr KernelIsa kPreference[] = {KernelIsa::kAvxVnni, KernelIsa::kAvx512Vnni, KernelIsa::kAvx2,
                                       KernelIsa::kNeonDot, KernelIsa::kNeon};
  for (KernelIsa isa : kPreference) {
    if (isaLevel(isa) <= isaLevel(cap) && isaAvailable(isa, cpu)) return isa;
  }
  return KernelIsa::kScalar;
}

KernelIsa bestIsa(const CpuInfo& cpu) { return bestIsaAtOrBelow(KernelIsa::kAvx512Vnni, cpu); }

KernelSet kernelsFor(KernelIsa isa, const CpuInfo& cpu) {
  KernelSet ks{KernelIsa::kScalar, &detail::convInt8Reference, &detail::convFloatReference};
  if (isa != KernelIsa::kScalar) {
    KernelSet simd;
    if (detail::simdKernels(isa, cpu, simd)) ks = simd;
  }
  return ks;
}

std::size_t scratchBytes(const ConvLayer& layer, int out_width) {
  // The largest of the three im2col rows: u8 / i16 (k_padded) and float (k_real), plus a row of
  // 8 int32 or float lanes for partial stores.
  const std::size_t w = static_cast<std::size_t>(out_width) + 4;  // the 4-pixel micro-kernel may read past
  const std::size_t i16 = w * static_cast<std::size_t>(layer.k_padded) * 2;
  const std::size_t f32 = w * static_cast<std::size_t>(layer.k_real) * 4;
  return (i16 > f32 ? i16 : f32) + 64;
}

}  // namespace gatsbi::vision
