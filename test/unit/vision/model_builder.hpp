#pragma once
// Writes .gcm model files from arrays (the same layout as tools/crackdet/export.py), for tests
// and fuzz seeds: small random models, and corrupted variants with a repaired checksum.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "core/vision/model.hpp"

namespace gatsbi::vision::testing {

struct BuildTensor {
  std::uint16_t channels = 1;
  std::uint16_t down = 1;
  float scale = 1.0f;
  std::int32_t zero_point = 0;
};

struct BuildOp {
  OpKind kind = OpKind::kConv;
  std::uint8_t kernel = 1, stride = 1;
  bool relu = false;
  std::uint16_t in0 = 0, in1 = 0xFFFF, out = 0, cin = 0, cout = 0;
  std::vector<std::int8_t> wq;
  std::vector<std::int32_t> bias, mult;
  std::vector<std::int8_t> shift;
  std::vector<float> wscale, wf, bf;
};

struct BuildModel {
  std::vector<BuildTensor> tensors;
  std::vector<BuildOp> ops;
  std::uint16_t input = 0, output = 0, max_down = 1;
  float threshold_logit = 0.0f;
};

template <typename T>
void put(std::vector<std::uint8_t>& b, T v) {
  std::uint8_t tmp[sizeof(T)];
  std::memcpy(tmp, &v, sizeof(T));
  b.insert(b.end(), tmp, tmp + sizeof(T));
}

inline void fixChecksum(std::vector<std::uint8_t>& b) {
  if (b.size() < 4) return;
  const std::uint32_t crc = crc32(std::span<const std::uint8_t>(b.data(), b.size() - 4));
  std::memcpy(b.data() + b.size() - 4, &crc, 4);
}

inline std::vector<std::uint8_t> serialize(const BuildModel& m) {
  std::vector<std::uint8_t> b;
  put<std::uint32_t>(b, Model::kMagic);
  put<std::uint16_t>(b, Model::kVersion);
  put<std::uint16_t>(b, Model::kHeaderBytes);
  put<std::uint32_t>(b, 0);  // file size, patched below
  put<std::uint16_t>(b, static_cast<std::uint16_t>(m.tensors.size()));
  put<std::uint16_t>(b, static_cast<std::uint16_t>(m.ops.size()));
  put<std::uint16_t>(b, m.input);
  put<std::uint16_t>(b, m.output);
  put<std::uint16_t>(b, 3);
  put<std::uint16_t>(b, m.max_down);
  put<float>(b, m.threshold_logit);
  put<std::uint32_t>(b, 0);
  put<std::uint32_t>(b, 0);
  for (const auto& t : m.tensors) {
    put(b, t.channels);
    put(b, t.down);
    put(b, t.scale);
    put(b, t.zero_point);
  }
  for (const auto& o : m.ops) {
    put<std::uint8_t>(b, static_cast<std::uint8_t>(o.kind));
    put<std::uint8_t>(b, o.kernel);
    put<std::uint8_t>(b, o.stride);
    put<std::uint8_t>(b, o.relu ? 1 : 0);
    put(b, o.in0);
    put(b, o.in1);
    put(b, o.out);
    put(b, o.cin);
    put(b, o.cout);
    put<std::uint16_t>(b, 0);
    if (o.kind != OpKind::kConv) continue;
    for (auto v : o.wq) put(b, v);
    for (auto v : o.bias) put(b, v);
    for (auto v : o.mult) put(b, v);
    for (auto v : o.shift) put(b, v);
    for (auto v : o.wscale) put(b, v);
    for (auto v : o.wf) put(b, v);
    for (auto v : o.bf) put(b, v);
  }
  put<std::uint32_t>(b, 0);
  const std::uint32_t size = static_cast<std::uint32_t>(b.size());
  std::memcpy(b.data() + 8, &size, 4);
  fixChecksum(b);
  return b;
}

// A conv op with random int8 weights and requantization that keeps outputs mostly in range.
inline BuildOp randomConv(std::mt19937& rng, std::uint16_t in, std::uint16_t out, int cin, int cout, int k,
                          int stride, bool relu) {
  BuildOp o;
  o.kind = OpKind::kConv;
  o.kernel = static_cast<std::uint8_t>(k);
  o.stride = static_cast<std::uint8_t>(stride);
  o.relu = relu;
  o.in0 = in;
  o.out = out;
  o.cin = static_cast<std::uint16_t>(cin);
  o.cout = static_cast<std::uint16_t>(cout);
  const int n = cout * k * k * cin;
  std::uniform_int_distribution<int> w(-127, 127), bias(-20000, 20000), mant(1 << 30, 0x7FFFFFFF);
  const double typical = std::sqrt(static_cast<double>(k * k * cin)) * 127.0 * 60.0;
  const int base_shift = static_cast<int>(std::ceil(std::log2(typical / 100.0)));
  std::uniform_int_distribution<int> jitter(-1, 1);
  for (int i = 0; i < n; ++i) {
    o.wq.push_back(static_cast<std::int8_t>(w(rng)));
    o.wf.push_back(static_cast<float>(o.wq.back()) * 0.01f);
  }
  for (int c = 0; c < cout; ++c) {
    o.bias.push_back(bias(rng));
    o.mult.push_back(c == 1 ? 0 : mant(rng));  // one dead channel
    int s = base_shift + jitter(rng);
    if (c == 2) s = 0;  // extreme shifts too
    if (c == 3) s = 31;
    o.shift.push_back(static_cast<std::int8_t>(s < 0 ? 0 : (s > 31 ? 31 : s)));
    o.wscale.push_back(0.01f);
    o.bf.push_back(0.0f);
  }
  return o;
}

// input (3 ch) → 1×1 conv to cin → the conv under test (cin → cout, k, stride) → 1×1 conv to 1.
inline BuildModel threeLayerModel(std::uint32_t seed, int cin, int cout, int k, int stride, bool relu) {
  std::mt19937 rng(seed);
  BuildModel m;
  m.tensors = {{3, 1, 1.0f / 255.0f, -128},
               {static_cast<std::uint16_t>(cin), 1, 0.05f, -3},
               {static_cast<std::uint16_t>(cout), static_cast<std::uint16_t>(stride), 0.07f, relu ? -128 : 5},
               {1, static_cast<std::uint16_t>(stride), 0.1f, 10}};
  m.ops.push_back(randomConv(rng, 0, 1, 3, cin, 1, 1, false));
  m.ops.push_back(randomConv(rng, 1, 2, cin, cout, k, stride, relu));
  m.ops.push_back(randomConv(rng, 2, 3, cout, 1, 1, 1, false));
  m.input = 0;
  m.output = 3;
  m.max_down = static_cast<std::uint16_t>(stride);
  return m;
}

}  // namespace gatsbi::vision::testing
