#pragma once
// Conv kernels behind one interface: a kernel computes output rows [y0, y1) of one conv layer.
// Every int8 kernel is bit-exact with the scalar reference (kernels_scalar.cpp); the SIMD ones
// live in kernels_x86.cpp (AVX2, AVX-VNNI, AVX-512 VNNI through target attributes, chosen at run
// time by CPU feature) and kernels_neon.cpp (AArch64 NEON, and the ARMv8.2 dot product through a
// target attribute). Other builds have the reference only.
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace gatsbi::vision {

// New values go at the end: the numbers are what --isa and the tests name.
enum class KernelIsa : std::uint8_t { kScalar = 0, kAvx2, kAvxVnni, kAvx512Vnni, kNeon, kNeonDot };
std::string_view toString(KernelIsa isa);

// What the kernels may use beyond what this code can find out itself. x86-64 features come from
// CPUID, an instruction, read here. AArch64 features are only reported by the OS kernel
// (getauxval(AT_HWCAP) on Linux), a call core/ does not make, so the platform passes its HWCAP
// word in. 0 means "not told": plain NEON only, which every AArch64 CPU has.
struct CpuInfo {
  std::uint64_t linux_hwcap = 0;  // getauxval(AT_HWCAP)
};
inline constexpr std::uint64_t kHwcapAsimdDp = 1u << 20;  // Linux arm64 HWCAP_ASIMDDP (uapi hwcap.h)

bool isaAvailable(KernelIsa isa, const CpuInfo& cpu = {});
// A rough order across architectures, for "the best at or below": scalar 0; AVX2, NEON 1;
// AVX-VNNI, NEON dot product 2; AVX-512 VNNI 3.
int isaLevel(KernelIsa isa);
// The preferred available ISA whose level is at most level(cap) (AVX-VNNI before AVX-512 VNNI:
// the same 256-bit work without the frequency penalty).
KernelIsa bestIsaAtOrBelow(KernelIsa cap, const CpuInfo& cpu = {});
KernelIsa bestIsa(const CpuInfo& cpu = {});

// A tensor plane in NHWC with a one-pixel border on every side (filled with the zero point, or 0.0
// in float), so that 3×3 "same" convs read no out-of-range pixel. data points at pixel (0, 0).
// A plane may be a channel slice of a wider one (a concat input written in place): then
// pixel_stride, the elements between neighbouring pixels, is larger than channels.
template <typename T>
struct Plane {
  T* data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 0;
  std::ptrdiff_t row_stride = 0;    // elements between rows: (width + 2) · pixel_stride
  std::ptrdiff_t pixel_stride = 0;  // elements between pixels: channels, or the parent's channels
  T* at(int y, int x) const { return data + y * row_stride + x * pixel_stride; }
};

// One conv layer, prepared by the engine at configure time (packed weights, adjusted biases).
struct ConvLayer {
  int kernel = 1;
  int stride = 1;
  int cin = 0;
  int cout = 0;
  int k_real = 0;     // kernel² · cin
  int k_padded = 0;   // k_real rounded up to 4
  int cout_padded = 0;  // cout rounded up to 8
  // int8
  const std::int8_t* weights = nullptr;        // [cout][ky][kx][cin] as in the file
  const std::int32_t* bias = nullptr;          // [cout] file bias (scale s_in · s_w)
  const std::int32_t* bias_raw = nullptr;      // [cout_padded] bias − zp_in · Σw (for Σ w · x)
  const std::int32_t* bias_u8 = nullptr;       // [cout_padded] bias − (zp_in + 128) · Σw (for Σ w · (x ^ 0x80))
  const std::int32_t* multiplier = nullptr;    // [cout_padded]
  const std::int32_t* shift = nullptr;         // [cout_padded]
  const std::int8_t* packed_i8 = nullptr;      // [cout_padded / 8][k_padded / 4][8][4]
  const std::int16_t* packed_i16 = nullptr;    // [cout_padded / 8][k_padded / 2][8][2]
  std::int32_t zp_in = 0;
  std::int32_t zp_out = 0;
  std::int32_t lo = -128;  // zp_out when the ReLU is fused
  std::int32_t hi = 127;
  // float
  const float* weights_f = nullptr;   // [cout][ky][kx][cin]
  const float* packed_f = nullptr;    // [cout_padded / 8][k_real][8]
  const float* bias_f = nullptr;      // [cout_padded]
  bool relu = false;
};

// Scratch memory for one row of im2col, sized by the engine for the widest layer.
struct Scratch {
  void* data = nullptr;
  std::size_t bytes = 0;
};

using ConvInt8Fn = void (*)(const ConvLayer&, const Plane<std::int8_t>& in, const Plane<std::int8_t>& out, int y0,
                            int y1, const Scratch& scratch);
using ConvFloatFn = void (*)(const ConvLayer&, const Plane<float>& in, const Plane<float>& out, int y0, int y1,
                             const Scratch& scratch);

struct KernelSet {
  KernelIsa isa = KernelIsa::kScalar;
  ConvInt8Fn conv_int8 = nullptr;
  ConvFloatFn conv_float = nullptr;
};

// The kernels for isa (the reference when isa is not available on this CPU or build).
KernelSet kernelsFor(KernelIsa isa, const CpuInfo& cpu = {});

// Bytes of scratch a kernel set needs for a layer whose output row is out_width wide.
std::size_t scratchBytes(const ConvLayer& layer, int out_width);

namespace detail {
void convInt8Reference(const ConvLayer&, const Plane<std::int8_t>&, const Plane<std::int8_t>&, int, int,
                       const Scratch&);
void convFloatReference(const ConvLayer&, const Plane<float>&, const Plane<float>&, int, int, const Scratch&);
// The SIMD kernels of this build for isa, false when the build or the CPU lacks them. Provided by
// kernels_x86.cpp (x86-64), kernels_neon.cpp (AArch64) or kernels_none.cpp (anything else).
bool simdKernels(KernelIsa isa, const CpuInfo& cpu, KernelSet& out);
}  // namespace detail

}  // namespace gatsbi::vision
