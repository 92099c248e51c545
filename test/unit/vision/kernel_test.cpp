// Every SIMD int8 kernel against the scalar reference, bit for bit, on random layers and inputs
// (odd widths, channel counts that are not multiples of 8, saturating inputs, extreme shifts);
// the SIMD float kernels against the float reference within rounding; the committed model
// through every kernel set. Built for x86-64 (AVX2 / VNNI) and for AArch64 (NEON, dot product;
// run under qemu-aarch64-static on an x86 host, see test/unit/vision/cross/).
#include <gtest/gtest.h>
#include <sys/auxv.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "core/vision/engine.hpp"
#include "test/unit/vision/model_builder.hpp"
#include "test/unit/vision/vision_test_util.hpp"

namespace gatsbi::vision {
namespace {

struct LayerCase {
  int cin, cout, k, stride;
  bool relu;
};

constexpr LayerCase kCases[] = {
    {3, 16, 3, 2, true}, {16, 32, 3, 2, true}, {48, 48, 3, 1, true}, {80, 32, 1, 1, true}, {16, 8, 3, 1, true},
    {8, 1, 1, 1, false}, {5, 13, 3, 1, false}, {7, 9, 3, 2, true},   {32, 24, 3, 1, false}, {1, 3, 3, 1, true},
};

// What firmware/ tells the engine on Linux (the dot-product kernels need it on AArch64).
CpuInfo thisCpu() { return CpuInfo{getauxval(AT_HWCAP)}; }

std::vector<KernelIsa> simdIsas() {
  std::vector<KernelIsa> out;
  for (KernelIsa isa : {KernelIsa::kAvx2, KernelIsa::kAvxVnni, KernelIsa::kAvx512Vnni, KernelIsa::kNeon,
                        KernelIsa::kNeonDot}) {
    if (isaAvailable(isa, thisCpu())) out.push_back(isa);
  }
  return out;
}

TEST(VisionKernels, IsaSelection) {
  const CpuInfo cpu = thisCpu();
  EXPECT_EQ(bestIsaAtOrBelow(KernelIsa::kScalar, cpu), KernelIsa::kScalar);
  for (KernelIsa cap : {KernelIsa::kAvx2, KernelIsa::kAvxVnni, KernelIsa::kAvx512Vnni, KernelIsa::kNeon,
                        KernelIsa::kNeonDot}) {
    const KernelIsa got = bestIsaAtOrBelow(cap, cpu);
    EXPECT_LE(isaLevel(got), isaLevel(cap)) << toString(cap);
    EXPECT_TRUE(isaAvailable(got, cpu)) << toString(got);
  }
  // The dot-product kernels need the platform's word for it; NEON needs nothing.
  EXPECT_FALSE(isaAvailable(KernelIsa::kNeonDot, CpuInfo{}));
  EXPECT_EQ(kernelsFor(KernelIsa::kNeonDot, CpuInfo{}).isa, KernelIsa::kScalar);
  for (KernelIsa isa : simdIsas()) {
    EXPECT_EQ(kernelsFor(isa, cpu).isa, isa);
    EXPECT_NE(toString(isa), "unknown");
  }
  std::printf("[ info ] SIMD kernels here:");
  for (KernelIsa isa : simdIsas()) std::printf(" %s", std::string(toString(isa)).c_str());
  std::printf("\n");
}

std::vector<std::uint8_t> randomImage(std::mt19937& rng, int w, int h) {
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 3);
  std::uniform_int_distribution<int> d(0, 255);
  for (auto& p : px) p = static_cast<std::uint8_t>(d(rng));
  return px;
}

void runAll(Engine& e, const ImageView& img, Precision p) {
  ASSERT_EQ(e.begin(img, p), EngineError::kOk);
  exec::Budget b = exec::Budget::unlimited();
  ASSERT_TRUE(e.step(b));
}

template <typename T>
void expectPlanesEqual(const Plane<T>& a, const Plane<T>& b, const char* what) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      for (int c = 0; c < a.channels; ++c) {
        ASSERT_EQ(a.at(y, x)[c], b.at(y, x)[c]) << what << " at " << x << "," << y << " c" << c;
      }
    }
  }
}

TEST(VisionKernels, SimdInt8IsBitExactWithReferenceOnRandomLayers) {
  const auto isas = simdIsas();
  if (isas.empty()) GTEST_SKIP() << "no SIMD kernels on this CPU/build";
  std::uint32_t seed = 1;
  for (const LayerCase& c : kCases) {
    for (int wpx : {38, 22}) {
      const int hpx = c.stride == 2 ? 14 : 13;
      const auto bytes = testing::serialize(testing::threeLayerModel(seed++, c.cin, c.cout, c.k, c.stride, c.relu));
      Model model;
      ASSERT_EQ(model.parse(bytes), ModelError::kOk);
      EngineConfig ref_cfg{64, 64, true, false, KernelIsa::kScalar, true};
      Engine ref;
      ASSERT_EQ(ref.configure(model, ref_cfg), EngineError::kOk);
      std::mt19937 rng(seed);
      const auto px = randomImage(rng, wpx, hpx);
      const ImageView img{px.data(), static_cast<std::uint32_t>(wpx), static_cast<std::uint32_t>(hpx),
                          3 * static_cast<std::size_t>(wpx)};
      runAll(ref, img, Precision::kInt8);
      for (KernelIsa isa : isas) {
        Engine simd;
        ASSERT_EQ(simd.configure(model, EngineConfig{64, 64, true, false, isa, true, thisCpu()}), EngineError::kOk);
        ASSERT_EQ(simd.isa(), isa);
        runAll(simd, img, Precision::kInt8);
        for (std::size_t t = 1; t < model.tensorCount(); ++t) {
          SCOPED_TRACE(::testing::Message() << toString(isa) << " cin " << c.cin << " cout " << c.cout << " k "
                                            << c.k << " s " << c.stride << " w " << wpx << " tensor " << t);
          expectPlanesEqual(ref.planeQ(t), simd.planeQ(t), "int8");
        }
        // Full-range inputs into the layer under test (saturation, ±128 extremes).
        // (A private copy of the layer's input plane, border included, so ref stays untouched.)
        const Plane<std::int8_t> src = ref.planeQ(1);
        std::vector<std::int8_t> in_store(static_cast<std::size_t>((src.height + 2) * src.row_stride));
        std::copy(src.data - src.row_stride - src.pixel_stride,
                  src.data - src.row_stride - src.pixel_stride + in_store.size(), in_store.begin());
        Plane<std::int8_t> in = src;
        in.data = in_store.data() + src.row_stride + src.pixel_stride;
        std::uniform_int_distribution<int> q(-128, 127);
        for (int y = 0; y < in.height; ++y) {
          for (int x = 0; x < in.width; ++x) {
            for (int ch = 0; ch < in.channels; ++ch) in.at(y, x)[ch] = static_cast<std::int8_t>(q(rng));
          }
        }
        std::vector<std::int8_t> out_a(4096 * 64), out_b(4096 * 64);
        const Plane<std::int8_t> ref_out = ref.planeQ(2);
        Plane<std::int8_t> pa = ref_out, pb = ref_out;
        pa.data = out_a.data() + pa.row_stride + pa.channels;
        pb.data = out_b.data() + pb.row_stride + pb.channels;
        ASSERT_LE(static_cast<std::size_t>((pa.height + 2) * pa.row_stride), out_a.size());
        simd.runConvWith(1, kernelsFor(KernelIsa::kScalar), in, pa);
        simd.runConvWith(1, kernelsFor(isa, thisCpu()), in, pb);
        expectPlanesEqual(pa, pb, "full-range int8");
      }
    }
  }
}

TEST(VisionKernels, SimdFloatMatchesReference) {
  std::vector<KernelIsa> isas;
  for (KernelIsa isa : {KernelIsa::kAvx2, KernelIsa::kNeon}) {
    if (isaAvailable(isa, thisCpu())) isas.push_back(isa);
  }
  if (isas.empty()) GTEST_SKIP() << "no SIMD float kernel on this CPU/build";
  for (KernelIsa isa : isas) {
    std::uint32_t seed = 100;
    for (const LayerCase& c : kCases) {
      const auto bytes = testing::serialize(testing::threeLayerModel(seed++, c.cin, c.cout, c.k, c.stride, c.relu));
      Model model;
      ASSERT_EQ(model.parse(bytes), ModelError::kOk);
      Engine ref, simd;
      ASSERT_EQ(ref.configure(model, EngineConfig{64, 64, false, true, KernelIsa::kScalar, true}), EngineError::kOk);
      ASSERT_EQ(simd.configure(model, EngineConfig{64, 64, false, true, isa, true, thisCpu()}), EngineError::kOk);
      ASSERT_EQ(simd.isa(), isa);
      std::mt19937 rng(seed);
      const auto px = randomImage(rng, 30, 14);
      const ImageView img{px.data(), 30, 14, 90};
      runAll(ref, img, Precision::kFloat);
      runAll(simd, img, Precision::kFloat);
      for (std::size_t t = 1; t < model.tensorCount(); ++t) {
        const Plane<float> a = ref.planeF(t), b = simd.planeF(t);
        for (int y = 0; y < a.height; ++y) {
          for (int x = 0; x < a.width; ++x) {
            for (int ch = 0; ch < a.channels; ++ch) {
              const float u = a.at(y, x)[ch], v = b.at(y, x)[ch];
              ASSERT_NEAR(u, v, 1e-3f * (1.0f + std::fabs(u))) << toString(isa) << " tensor " << t;
            }
          }
        }
      }
    }
  }
}

// The committed network (every layer shape it really has, in-place concats, the 1-channel head)
// on a random picture: every int8 tensor of every kernel set equals the reference's.
TEST(VisionKernels, CommittedModelIsBitExactOnEveryKernelSet) {
  const auto bytes = testutil::readBytes(testutil::modelPath());
  ASSERT_FALSE(bytes.empty()) << testutil::modelPath();
  Model model;
  ASSERT_EQ(model.parse(bytes), ModelError::kOk);
  const auto isas = simdIsas();
  if (isas.empty()) GTEST_SKIP() << "no SIMD kernels on this CPU/build";
  constexpr std::uint32_t kW = 272, kH = 192;  // a quarter frame keeps the emulated run short
  std::mt19937 rng(8);
  const auto px = randomImage(rng, kW, kH);
  const ImageView img{px.data(), kW, kH, 3 * kW};
  Engine ref;
  ASSERT_EQ(ref.configure(model, EngineConfig{kW, kH, true, false, KernelIsa::kScalar, true}), EngineError::kOk);
  runAll(ref, img, Precision::kInt8);
  for (KernelIsa isa : isas) {
    Engine simd;
    ASSERT_EQ(simd.configure(model, EngineConfig{kW, kH, true, false, isa, true, thisCpu()}), EngineError::kOk);
    runAll(simd, img, Precision::kInt8);
    for (std::size_t t = 1; t < model.tensorCount(); ++t) {
      SCOPED_TRACE(::testing::Message() << toString(isa) << " tensor " << t);
      expectPlanesEqual(ref.planeQ(t), simd.planeQ(t), "int8");
    }
  }
}

}  // namespace
}  // namespace gatsbi::vision
