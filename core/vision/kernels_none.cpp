// Builds without x86-64 SIMD kernels (aarch64 and others) run the reference kernels.
#include "core/vision/kernels.hpp"

namespace gatsbi::vision::detail {
bool x86Kernels(KernelIsa, KernelSet&) { return false; }
}  // namespace gatsbi::vision::detail
