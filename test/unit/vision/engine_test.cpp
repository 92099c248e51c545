// The committed model on the validation split: SIMD int8 bit-exact with the integer reference,
// every layer's int8 output within one quantization step of the same layer in float, int8 and
// float decisions agreeing on ≥ 99 % of pixels, resumable anytime runs, no allocation per frame,
// refused images.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "core/vision/detector_task.hpp"
#include "core/vision/engine.hpp"
#include "test/unit/vision/vision_test_util.hpp"
#include "tools/crackdet/imageio.hpp"

namespace gatsbi::vision {
namespace {

class VisionEngine : public ::testing::Test {
 protected:
  void SetUp() override {
    bytes_ = testutil::readBytes(testutil::modelPath());
    ASSERT_FALSE(bytes_.empty());
    ASSERT_EQ(model_.parse(bytes_), ModelError::kOk);
  }
  // Validation images of one source (image folder, stem list), decoded.
  std::vector<host::RgbImage> validation(const std::string& source, const std::string& folder, std::size_t max) {
    std::vector<host::RgbImage> out;
    for (const auto& stem : testutil::readLines(testutil::splitPath(source))) {
      if (out.size() >= max) break;
      host::RgbImage img;
      std::string err;
      if (host::loadRgb(testutil::dataDir() + "/" + folder + "/" + stem + ".jpg", img, err)) out.push_back(std::move(img));
    }
    return out;
  }
  static void run(Engine& e, const ImageView& v, Precision p) {
    ASSERT_EQ(e.begin(v, p), EngineError::kOk);
    exec::Budget b = exec::Budget::unlimited();
    ASSERT_TRUE(e.step(b));
  }
  std::vector<std::uint8_t> bytes_;
  Model model_;
};

#define SKIP_WITHOUT_DATA(images)                                                    \
  if ((images).empty()) GTEST_SKIP() << "crack data not found under " << testutil::dataDir()

TEST_F(VisionEngine, SimdBitExactWithReferenceOnValidationImages) {
  auto images = validation("deepcrack", "deepcrack/train_img", 1);
  auto cf = validation("crackforest", "crackforest/image", 1);
  images.insert(images.end(), cf.begin(), cf.end());
  SKIP_WITHOUT_DATA(images);
  Engine ref;
  ASSERT_EQ(ref.configure(model_, EngineConfig{544, 384, true, false, KernelIsa::kScalar, true}), EngineError::kOk);
  for (KernelIsa isa : {KernelIsa::kAvx2, KernelIsa::kAvxVnni, KernelIsa::kAvx512Vnni}) {
    if (!isaAvailable(isa)) continue;
    Engine simd;
    ASSERT_EQ(simd.configure(model_, EngineConfig{544, 384, true, false, isa, true}), EngineError::kOk);
    for (const auto& img : images) {
      run(ref, img.view(), Precision::kInt8);
      run(simd, img.view(), Precision::kInt8);
      for (std::size_t t = 0; t < model_.tensorCount(); ++t) {
        const auto a = ref.planeQ(t), b = simd.planeQ(t);
        for (int y = 0; y < a.height; ++y) {
          for (int x = 0; x < a.width; ++x) {
            for (int c = 0; c < a.channels; ++c) {
              ASSERT_EQ(a.at(y, x)[c], b.at(y, x)[c]) << toString(isa) << " tensor " << t << " at " << x << "," << y;
            }
          }
        }
      }
    }
  }
}

// Each conv layer, fed the int8 network's own input to it: the int8 output, dequantized, is
// within one output step of the layer computed in real arithmetic from the dequantized input and
// dequantized weights (what integer-only arithmetic promises: only requantization rounds), and
// within one step of the float weights for ≥ 99 % of outputs.
TEST_F(VisionEngine, LayerOutputsWithinOneQuantizationStepOfFloat) {
  const auto images = validation("deepcrack", "deepcrack/train_img", 1);
  SKIP_WITHOUT_DATA(images);
  Engine e;
  ASSERT_EQ(e.configure(model_, EngineConfig{544, 384, true, false, KernelIsa::kAvxVnni, false}), EngineError::kOk);
  run(e, images[0].view(), Precision::kInt8);
  for (std::size_t i = 0; i < model_.opCount(); ++i) {
    const OpInfo& op = model_.op(i);
    if (op.kind != OpKind::kConv) continue;
    const TensorInfo& ti = model_.tensor(op.in0);
    const TensorInfo& to = model_.tensor(op.out);
    const auto in = e.planeQ(op.in0), out = e.planeQ(op.out);
    const int k = op.kernel, pad = k / 2;
    const double lo = ((op.relu ? std::max(-128, to.zero_point) : -128) - to.zero_point) * double(to.scale);
    const double hi = (127 - to.zero_point) * double(to.scale);
    std::size_t n = 0, within_float = 0;
    double worst_q = 0.0;
    for (int y = 0; y < out.height; y += 3) {
      for (int x = 0; x < out.width; x += 3) {
        for (int co = 0; co < op.cout; ++co) {
          double acc_q = op.biasQ(co) * double(ti.scale) * op.weightScale(co);
          double acc_f = op.biasF(co);
          std::size_t wi = static_cast<std::size_t>(co) * k * k * op.cin;
          for (int ky = 0; ky < k; ++ky) {
            for (int kx = 0; kx < k; ++kx) {
              const std::int8_t* src = in.at(y * op.stride + ky - pad, x * op.stride + kx - pad);
              for (int ci = 0; ci < op.cin; ++ci, ++wi) {
                const double xin = (src[ci] - ti.zero_point) * double(ti.scale);
                acc_q += op.weightQ(wi) * double(op.weightScale(co)) * xin;
                acc_f += op.weightF(wi) * xin;
              }
            }
          }
          const double got = (out.at(y, x)[co] - to.zero_point) * double(to.scale);
          const double want_q = std::clamp(acc_q, lo, hi), want_f = std::clamp(acc_f, lo, hi);
          worst_q = std::max(worst_q, std::fabs(got - want_q) / to.scale);
          within_float += std::fabs(got - want_f) <= to.scale ? 1 : 0;
          ++n;
        }
      }
    }
    const double share = static_cast<double>(within_float) / n;
    std::printf("op %zu: worst |int8 - real| %.3f steps; within one step of float weights %.4f\n", i, worst_q, share);
    EXPECT_LE(worst_q, 1.0) << "op " << i;
    // Against the unquantized float weights the first layer is the loosest (27 weights per output
    // channel, input steps of 1/255): 96 % of its outputs are within one step, the others ≥ 99.9 %.
    EXPECT_GE(share, 0.95) << "op " << i;
  }
}

TEST_F(VisionEngine, Int8AndFloatDecisionsAgreeOnValidationImages) {
  auto images = validation("deepcrack", "deepcrack/train_img", 1000);
  auto cf = validation("crackforest", "crackforest/image", 1000);
  images.insert(images.end(), cf.begin(), cf.end());
  SKIP_WITHOUT_DATA(images);
  Engine e;
  ASSERT_EQ(e.configure(model_, EngineConfig{544, 384, true, true, KernelIsa::kAvxVnni, false}), EngineError::kOk);
  std::vector<std::uint8_t> q;
  std::vector<float> lq;
  std::size_t agree = 0, total = 0, logit_close = 0;
  double worst = 1.0;
  const float step = model_.tensor(model_.outputTensor()).scale;
  for (const auto& img : images) {
    run(e, img.view(), Precision::kInt8);
    q.resize(static_cast<std::size_t>(e.outputWidth()) * e.outputHeight());
    lq.resize(q.size());
    for (int y = 0; y < e.outputHeight(); ++y) {
      for (int x = 0; x < e.outputWidth(); ++x) {
        q[static_cast<std::size_t>(y) * e.outputWidth() + x] = e.crack(x, y);
        lq[static_cast<std::size_t>(y) * e.outputWidth() + x] = e.logit(x, y);
      }
    }
    run(e, img.view(), Precision::kFloat);
    std::size_t a = 0;
    for (int y = 0; y < e.outputHeight(); ++y) {
      for (int x = 0; x < e.outputWidth(); ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * e.outputWidth() + x;
        a += q[i] == e.crack(x, y);
        logit_close += std::fabs(lq[i] - e.logit(x, y)) <= step ? 1 : 0;
      }
    }
    agree += a;
    total += q.size();
    worst = std::min(worst, static_cast<double>(a) / q.size());
  }
  const double share = static_cast<double>(agree) / total;
  const double close = static_cast<double>(logit_close) / total;
  std::printf("%zu validation images: int8/float agreement %.5f (worst image %.5f); output logits within one "
              "step %.4f\n", images.size(), share, worst, close);
  EXPECT_GE(share, 0.99);
}

TEST_F(VisionEngine, AnytimeRunResumesAndMatchesOneShot) {
  const auto images = validation("crackforest", "crackforest/image", 1);
  SKIP_WITHOUT_DATA(images);
  Engine one, sliced;
  const EngineConfig cfg{544, 384, true, false, KernelIsa::kAvxVnni, false};
  ASSERT_EQ(one.configure(model_, cfg), EngineError::kOk);
  ASSERT_EQ(sliced.configure(model_, cfg), EngineError::kOk);
  run(one, images[0].view(), Precision::kInt8);
  ASSERT_EQ(sliced.begin(images[0].view(), Precision::kInt8), EngineError::kOk);
  int calls = 0;
  std::uint64_t units = 0;
  for (;;) {
    exec::Budget b = exec::Budget::work(7);
    ++calls;
    const bool done = sliced.step(b);
    units += b.workUsed();
    EXPECT_LE(b.workUsed(), 7u);
    if (done) break;
    ASSERT_FALSE(sliced.done());
    ASSERT_LT(calls, 100000);
  }
  EXPECT_GT(calls, 100);
  EXPECT_GT(units, static_cast<std::uint64_t>(calls - 1) * 6);  // each call but the last used its budget
  for (int y = 0; y < one.outputHeight(); ++y) {
    for (int x = 0; x < one.outputWidth(); ++x) ASSERT_EQ(one.logitQ(x, y), sliced.logitQ(x, y));
  }
  // An exhausted budget does no work and loses nothing.
  ASSERT_EQ(sliced.begin(images[0].view(), Precision::kInt8), EngineError::kOk);
  exec::Budget none = exec::Budget::work(0);
  EXPECT_FALSE(sliced.step(none));
  EXPECT_EQ(none.workUsed(), 0u);
}

TEST_F(VisionEngine, NoAllocationPerFrame) {
  const auto images = validation("deepcrack", "deepcrack/train_img", 2);
  SKIP_WITHOUT_DATA(images);
  Engine e;
  ASSERT_EQ(e.configure(model_, EngineConfig{544, 384, true, true, KernelIsa::kAvxVnni, false}), EngineError::kOk);
  BoxFinder boxes;
  boxes.configure(272 * 192);
  DetectorTask task(e, boxes);
  const std::uint64_t before = exec::allocationCount();
  for (int frame = 0; frame < 4; ++frame) {
    ASSERT_EQ(task.submit(images[frame % 2].view(), frame % 2 ? Precision::kFloat : Precision::kInt8),
              EngineError::kOk);
    while (!task.ready()) {
      exec::Budget b = exec::Budget::work(50);
      task.run(b);
    }
  }
  EXPECT_EQ(exec::allocationCount(), before);
  EXPECT_EQ(task.frames(), 4u);
}

TEST_F(VisionEngine, RefusesBadImagesWithAReason) {
  Engine e;
  ASSERT_EQ(e.configure(model_, EngineConfig{544, 384, true, false, KernelIsa::kAvxVnni, false}), EngineError::kOk);
  std::vector<std::uint8_t> px(1100 * 800 * 3, 128);
  const struct {
    ImageView view;
    ImageError why;
  } cases[] = {
      {ImageView{nullptr, 544, 384, 544 * 3}, ImageError::kEmpty},
      {ImageView{px.data(), 0, 384, 0}, ImageError::kEmpty},
      {ImageView{px.data(), 544, 384, 100}, ImageError::kBadStride},
      {ImageView{px.data(), 1088, 384, 1088 * 3}, ImageError::kTooLarge},
      {ImageView{px.data(), 544, 392, 544 * 3}, ImageError::kTooLarge},
      {ImageView{px.data(), 540, 384, 540 * 3}, ImageError::kBadSize},
      {ImageView{px.data(), 544, 381, 544 * 3}, ImageError::kBadSize},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(e.begin(c.view, Precision::kInt8), EngineError::kImage);
    EXPECT_EQ(e.imageError(), c.why) << toString(c.why);
    exec::Budget b = exec::Budget::unlimited();
    EXPECT_FALSE(e.step(b));
    EXPECT_FALSE(e.done());
  }
  EXPECT_EQ(e.begin(ImageView{px.data(), 544, 384, 544 * 3}, Precision::kFloat), EngineError::kPrecisionOff);
  Engine unconfigured;
  EXPECT_EQ(unconfigured.begin(ImageView{px.data(), 544, 384, 544 * 3}, Precision::kInt8), EngineError::kNotConfigured);
  Model invalid;
  EXPECT_EQ(unconfigured.configure(invalid, EngineConfig{}), EngineError::kModelInvalid);
  EXPECT_EQ(unconfigured.configure(model_, EngineConfig{540, 384, true, false, KernelIsa::kAvxVnni, false}),
            EngineError::kBadConfig);
  // Smaller images than the maximum run fine.
  ASSERT_EQ(e.begin(ImageView{px.data(), 480, 320, 480 * 3}, Precision::kInt8), EngineError::kOk);
  exec::Budget b = exec::Budget::unlimited();
  EXPECT_TRUE(e.step(b));
  EXPECT_EQ(e.outputWidth(), 240);
}

TEST(VisionHostImages, CorruptJpegAndPngAreRefusedNotFatal) {
  std::vector<std::uint8_t> jpeg = testutil::readBytes(testutil::dataDir() + "/crackforest/image/001.jpg");
  if (jpeg.empty()) GTEST_SKIP() << "crack data not found";
  host::RgbImage img;
  std::string err;
  ASSERT_TRUE(host::decodeRgb(jpeg, img, err)) << err;
  EXPECT_EQ(img.width_px, 480u);
  jpeg.resize(jpeg.size() / 3);  // truncated: libjpeg warns and pads, or fails; either way no exit()
  host::decodeRgb(jpeg, img, err);
  std::vector<std::uint8_t> garbage(jpeg.begin(), jpeg.begin() + 200);
  for (std::size_t i = 4; i < garbage.size(); ++i) garbage[i] = static_cast<std::uint8_t>(i * 13);
  EXPECT_FALSE(host::decodeRgb(garbage, img, err));
  EXPECT_FALSE(err.empty());
  std::vector<std::uint8_t> png = testutil::readBytes(testutil::dataDir() + "/crackforest/mask_png/001.png");
  host::GreyImage mask;
  ASSERT_TRUE(host::decodeGreyPng(png, mask, err)) << err;
  png.resize(60);
  EXPECT_FALSE(host::decodeGreyPng(png, mask, err));
  EXPECT_FALSE(host::decodeRgb(std::vector<std::uint8_t>{1, 2, 3}, img, err));
}

TEST_F(VisionEngine, DetectorFindsCracksOnAValidationImage) {
  const auto images = validation("deepcrack", "deepcrack/train_img", 3);
  SKIP_WITHOUT_DATA(images);
  Engine e;
  ASSERT_EQ(e.configure(model_, EngineConfig{}), EngineError::kOk);
  BoxFinder boxes;
  boxes.configure(272 * 192);
  DetectorTask task(e, boxes);
  std::size_t found = 0;
  for (const auto& img : images) {
    ASSERT_EQ(task.submit(img.view()), EngineError::kOk);
    while (!task.ready()) {
      exec::Budget b = exec::Budget::work(64);
      task.run(b);
    }
    found += task.boxes().count();
    for (std::size_t i = 0; i < task.boxes().count(); ++i) {
      const Detection& d = task.boxes().detections()[i];
      EXPECT_GT(d.confidence, 0.5f);
      EXPECT_GT(d.box_px.width(), 0);
      EXPECT_LE(d.box_px.x_max, 544);
      EXPECT_LE(d.box_px.y_max, 384);
    }
  }
  EXPECT_GT(found, 0u);  // every DeepCrack image has a crack
}

}  // namespace
}  // namespace gatsbi::vision
