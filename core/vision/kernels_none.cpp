// Builds without SIMD kernels (neither x86-64 nor AArch64) run the reference kernels.
#include "core/vision/kernels.hpp"

namespace gatsbi::vision::detail {
bool simdKernels(KernelIsa, const CpuInfo&, KernelSet&) { return false; }
}  // namespace gatsbi::vision::detail
