// Writes the committed seed corpora: make_seeds MODEL_DIR IMAGE_DIR.
#include <cstdio>
#include <string>
#include <vector>

#include "test/unit/vision/model_builder.hpp"

namespace {
void write(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return;
  std::fwrite(b.data(), 1, b.size(), f);
  std::fclose(f);
}
std::vector<std::uint8_t> text(const std::string& s) { return {s.begin(), s.end()}; }
}  // namespace

int main(int argc, char** argv) {
  using namespace gatsbi::vision;
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_seeds MODEL_DIR IMAGE_DIR\n");
    return 2;
  }
  const std::string md = argv[1], id = argv[2];
  const auto good = testing::serialize(testing::threeLayerModel(1, 4, 8, 3, 2, true));
  write(md + "/small_3layer.gcm", good);
  write(md + "/k1_stride1.gcm", testing::serialize(testing::threeLayerModel(2, 3, 5, 1, 1, false)));
  auto truncated = good;
  truncated.resize(good.size() / 2);
  write(md + "/truncated.gcm", truncated);
  auto version = good;
  version[4] = 9;
  testing::fixChecksum(version);
  write(md + "/bad_version.gcm", version);
  auto corrupt = good;
  corrupt[60] ^= 0x11;
  write(md + "/bad_crc.gcm", corrupt);
  // A concat/upsample graph: input → conv s2 (A) → conv s2 → up2 → concat with A → conv 1×1 → 1.
  {
    std::mt19937 rng(9);
    testing::BuildModel m;
    m.tensors = {{3, 1, 1.0f / 255.0f, -128}, {4, 2, 0.05f, -128}, {4, 4, 0.05f, -128},
                 {4, 2, 0.05f, -128},         {8, 2, 0.05f, -128}, {1, 2, 0.1f, 0}};
    m.ops.push_back(testing::randomConv(rng, 0, 1, 3, 4, 3, 2, true));
    m.ops.push_back(testing::randomConv(rng, 1, 2, 4, 4, 3, 2, true));
    testing::BuildOp up;
    up.kind = OpKind::kUpsample2;
    up.in0 = 2;
    up.out = 3;
    m.ops.push_back(up);
    testing::BuildOp cat;
    cat.kind = OpKind::kConcat;
    cat.in0 = 3;
    cat.in1 = 1;
    cat.out = 4;
    m.ops.push_back(cat);
    m.ops.push_back(testing::randomConv(rng, 4, 5, 8, 1, 1, 1, false));
    m.output = 5;
    m.max_down = 4;
    write(md + "/concat_upsample.gcm", testing::serialize(m));
  }
  std::vector<std::uint8_t> p6 = text("P6\n16 8\n255\n");
  for (int i = 0; i < 16 * 8 * 3; ++i) p6.push_back(static_cast<std::uint8_t>(i * 7));
  write(id + "/rgb_16x8.ppm", p6);
  std::vector<std::uint8_t> p5 = text("P5 # grey\n# comment line\n32 16 255\n");
  for (int i = 0; i < 32 * 16; ++i) p5.push_back(static_cast<std::uint8_t>(i));
  write(id + "/grey_32x16.pgm", p5);
  auto cut = p6;
  cut.resize(p6.size() - 10);
  write(id + "/truncated.ppm", cut);
  write(id + "/maxval_65535.ppm", text("P6 4 4 65535\n"));
  write(id + "/odd_size_15x7.ppm", [] {
    std::vector<std::uint8_t> b = text("P6\n15 7\n255\n");
    b.resize(b.size() + 15 * 7 * 3, 90);
    return b;
  }());
  write(id + "/huge_header.ppm", text("P6 99999999 99999999 255\n"));
  return 0;
}
