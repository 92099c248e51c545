// vision_frame_time [FRAMES]: milliseconds per 544×384 int8 frame of the committed model with each
// kernel set this build and CPU have, on a random picture. Under qemu-aarch64 the figures say
// how fast the emulator is, not the kernels; on the target they are real (one thread).
#include <sys/auxv.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "core/vision/engine.hpp"

using namespace gatsbi::vision;

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 3;
  const std::string path = std::string(GATSBI_SOURCE_DIR) + "/models/crackdet-v1.gcm";
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Model model;
  if (const ModelError e = model.parse(bytes); e != ModelError::kOk) {
    std::fprintf(stderr, "vision_frame_time: %s: %s\n", path.c_str(), std::string(toString(e)).c_str());
    return 2;
  }
  constexpr std::uint32_t kW = 544, kH = 384;
  std::vector<std::uint8_t> px(kW * kH * 3);
  std::mt19937 rng(1);
  for (auto& p : px) p = static_cast<std::uint8_t>(rng() & 0xFF);
  const ImageView img{px.data(), kW, kH, 3 * kW};
  const CpuInfo cpu{getauxval(AT_HWCAP)};
  for (KernelIsa isa : {KernelIsa::kScalar, KernelIsa::kAvx2, KernelIsa::kAvxVnni, KernelIsa::kAvx512Vnni,
                        KernelIsa::kNeon, KernelIsa::kNeonDot}) {
    if (!isaAvailable(isa, cpu)) continue;
    Engine e;
    if (e.configure(model, EngineConfig{kW, kH, true, false, isa, true, cpu}) != EngineError::kOk) return 2;
    const int n = isa == KernelIsa::kScalar ? 1 : frames;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) {
      e.begin(img, Precision::kInt8);
      gatsbi::exec::Budget b = gatsbi::exec::Budget::unlimited();
      e.step(b);
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / n;
    std::printf("{\"isa\": \"%s\", \"ms_per_frame_int8\": %.1f, \"frames\": %d}\n", std::string(toString(isa)).c_str(),
                ms, n);
  }
  return 0;
}
