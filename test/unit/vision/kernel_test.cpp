// Every SIMD int8 kernel against the scalar reference, bit for bit, on random layers and inputs
// (odd widths, channel counts that are not multiples of 8, saturating inputs, extreme shifts);
// the SIMD float kernel against the float reference within rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/vision/engine.hpp"
#include "test/unit/vision/model_builder.hpp"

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

std::vector<KernelIsa> simdIsas() {
  std::vector<KernelIsa> out;
  for (KernelIsa isa : {KernelIsa::kAvx2, KernelIsa::kAvxVnni, KernelIsa::kAvx512Vnni}) {
    if (isaAvailable(isa)) out.push_back(isa);
  }
  return out;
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
        ASSERT_EQ(simd.configure(model, EngineConfig{64, 64, true, false, isa, true}), EngineError::kOk);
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
        simd.runConvWith(1, kernelsFor(isa), in, pb);
        expectPlanesEqual(pa, pb, "full-range int8");
      }
    }
  }
}

TEST(VisionKernels, SimdFloatMatchesReference) {
  if (!isaAvailable(KernelIsa::kAvx2)) GTEST_SKIP() << "no AVX2";
  std::uint32_t seed = 100;
  for (const LayerCase& c : kCases) {
    const auto bytes = testing::serialize(testing::threeLayerModel(seed++, c.cin, c.cout, c.k, c.stride, c.relu));
    Model model;
    ASSERT_EQ(model.parse(bytes), ModelError::kOk);
    Engine ref, simd;
    ASSERT_EQ(ref.configure(model, EngineConfig{64, 64, false, true, KernelIsa::kScalar, true}), EngineError::kOk);
    ASSERT_EQ(simd.configure(model, EngineConfig{64, 64, false, true, KernelIsa::kAvx2, true}), EngineError::kOk);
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
            ASSERT_NEAR(u, v, 1e-3f * (1.0f + std::fabs(u))) << "tensor " << t;
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace gatsbi::vision
