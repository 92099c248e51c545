// The model-file parser: the committed model reads; corrupt, truncated, wrong-version and
// out-of-range files are refused with the right reason and never crash.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "core/vision/engine.hpp"
#include "core/vision/model.hpp"
#include "test/unit/vision/model_builder.hpp"
#include "test/unit/vision/vision_test_util.hpp"

namespace gatsbi::vision {
namespace {

std::vector<std::uint8_t> smallModel() { return testing::serialize(testing::threeLayerModel(7, 8, 16, 3, 2, true)); }

TEST(VisionModel, Crc32MatchesZlib) {
  const char* text = "123456789";
  EXPECT_EQ(crc32(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text), 9)), 0xCBF43926u);
}

TEST(VisionModel, CommittedModelParses) {
  const auto bytes = testutil::readBytes(testutil::modelPath());
  ASSERT_FALSE(bytes.empty()) << testutil::modelPath();
  Model m;
  ASSERT_EQ(m.parse(bytes), ModelError::kOk);
  EXPECT_EQ(m.tensor(m.inputTensor()).channels, 3);
  EXPECT_EQ(m.tensor(m.outputTensor()).channels, 1);
  EXPECT_EQ(m.maxDown(), 8);
  EXPECT_GE(m.paramCount(), 20000u);
  EXPECT_LE(m.paramCount(), 60000u);
}

TEST(VisionModel, BuiltModelParses) {
  const auto bytes = smallModel();
  Model m;
  ASSERT_EQ(m.parse(bytes), ModelError::kOk);
  EXPECT_EQ(m.opCount(), 3u);
}

TEST(VisionModel, RefusesCorruptTruncatedAndWrongVersion) {
  const auto good = smallModel();
  Model m;
  {
    auto b = good;
    b[b.size() / 2] ^= 0x40;
    EXPECT_EQ(m.parse(b), ModelError::kBadChecksum);
    EXPECT_FALSE(m.valid());
  }
  {
    auto b = good;
    b.resize(b.size() - 9);
    EXPECT_EQ(m.parse(b), ModelError::kSizeMismatch);
  }
  {
    auto b = good;
    b.resize(20);
    EXPECT_EQ(m.parse(b), ModelError::kTooShort);
  }
  {
    auto b = good;
    b[4] = 2;  // version 2
    testing::fixChecksum(b);
    EXPECT_EQ(m.parse(b), ModelError::kBadVersion);
  }
  {
    auto b = good;
    b[0] = 'X';
    EXPECT_EQ(m.parse(b), ModelError::kBadMagic);
  }
  EXPECT_EQ(m.parse(std::span<const std::uint8_t>()), ModelError::kTooShort);
}

TEST(VisionModel, RefusesOutOfRangeFields) {
  auto bm = testing::threeLayerModel(3, 8, 16, 3, 2, true);
  Model m;
  {
    auto x = bm;
    x.ops[1].mult[0] = 12345;  // below 2^30 and not 0
    EXPECT_EQ(m.parse(testing::serialize(x)), ModelError::kBadQuantization);
  }
  {
    auto x = bm;
    x.ops[1].shift[0] = 40;
    EXPECT_EQ(m.parse(testing::serialize(x)), ModelError::kBadQuantization);
  }
  {
    auto x = bm;
    x.ops[1].wq[0] = -128;  // weights are symmetric: −128 is not a weight
    EXPECT_EQ(m.parse(testing::serialize(x)), ModelError::kBadQuantization);
  }
  {
    auto x = bm;
    x.tensors[1].scale = -1.0f;
    EXPECT_EQ(m.parse(testing::serialize(x)), ModelError::kBadTensor);
  }
  {
    auto x = bm;
    x.tensors[2].down = 4;  // conv stride 2 from down 1 must give down 2
    x.max_down = 4;
    EXPECT_EQ(m.parse(testing::serialize(x)), ModelError::kBadOp);
  }
  {
    auto x = bm;
    x.ops[2].in0 = 3;  // consumes its own output
    EXPECT_EQ(m.parse(testing::serialize(x)), ModelError::kBadOp);
  }
  {
    auto x = bm;
    x.ops[1].cin = 9;  // does not match the tensor
    EXPECT_EQ(m.parse(testing::serialize(x)), ModelError::kBadOp);
  }
  {
    auto b = testing::serialize(bm);
    b.insert(b.end() - 4, 0);  // a stray byte before the checksum
    const std::uint32_t size = static_cast<std::uint32_t>(b.size());
    std::memcpy(b.data() + 8, &size, 4);
    testing::fixChecksum(b);
    EXPECT_EQ(m.parse(b), ModelError::kTrailingBytes);
  }
}

TEST(VisionModel, RandomMutationsWithRepairedChecksumNeverCrash) {
  const auto good = smallModel();
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::size_t> pos(0, good.size() - 5);
  std::uniform_int_distribution<int> byte(0, 255);
  int refused = 0;
  for (int i = 0; i < 3000; ++i) {
    auto b = good;
    const int flips = 1 + i % 4;
    for (int k = 0; k < flips; ++k) b[pos(rng)] = static_cast<std::uint8_t>(byte(rng));
    testing::fixChecksum(b);
    Model m;
    if (m.parse(b) != ModelError::kOk) {
      ++refused;
      continue;
    }
    // Whatever parses must also run.
    Engine e;
    if (e.configure(m, EngineConfig{64, 64, true, true, KernelIsa::kAvxVnni, false}) != EngineError::kOk) continue;
    std::vector<std::uint8_t> px(32 * 16 * 3, 100);
    const ImageView img{px.data(), 32, 16, 96};
    for (auto p : {Precision::kInt8, Precision::kFloat}) {
      if (e.begin(img, p) != EngineError::kOk) continue;
      exec::Budget budget = exec::Budget::unlimited();
      EXPECT_TRUE(e.step(budget));
    }
  }
  EXPECT_GT(refused, 0);
}

}  // namespace
}  // namespace gatsbi::vision
