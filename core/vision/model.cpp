#include "core/vision/model.hpp"

#include <cmath>
#include <cstring>

namespace gatsbi::vision {
namespace {

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

// Bounded little-endian reader: every read checks the remaining length first.
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool has(std::size_t n) const { return n <= size_ - pos_; }
  const std::uint8_t* take(std::size_t n) {
    const std::uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  template <typename T>
  T get() {
    T v = load<T>(data_ + pos_);
    pos_ += sizeof(T);
    return v;
  }
  std::size_t pos() const { return pos_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

constexpr std::uint16_t kNoTensor = 0xFFFF;

bool isPow2(std::uint32_t v) { return v != 0 && (v & (v - 1)) == 0; }

}  // namespace

std::string_view toString(ModelError e) {
  switch (e) {
    case ModelError::kOk: return "ok";
    case ModelError::kTooShort: return "model file too short";
    case ModelError::kBadMagic: return "not a GATSBI crack model (bad magic)";
    case ModelError::kBadVersion: return "unsupported model file version";
    case ModelError::kSizeMismatch: return "model file size differs from its header (truncated?)";
    case ModelError::kBadChecksum: return "model file checksum mismatch (corrupt)";
    case ModelError::kBadHeader: return "model header out of range";
    case ModelError::kBadTensor: return "model tensor table invalid";
    case ModelError::kBadOp: return "model op list invalid";
    case ModelError::kBadQuantization: return "model quantization parameters out of range";
    case ModelError::kTrailingBytes: return "model file has bytes after its op list";
    case ModelError::kTooLarge: return "model larger than this build supports";
  }
  return "unknown model error";
}

std::int32_t OpInfo::biasQ(std::size_t c) const { return load<std::int32_t>(bias_q + 4 * c); }
std::int32_t OpInfo::multiplierAt(std::size_t c) const { return load<std::int32_t>(multiplier + 4 * c); }
float OpInfo::weightScale(std::size_t c) const { return load<float>(weight_scale + 4 * c); }
float OpInfo::weightF(std::size_t i) const { return load<float>(weights_f + 4 * i); }
float OpInfo::biasF(std::size_t c) const { return load<float>(bias_f + 4 * c); }

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  static constexpr auto kTable = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::uint8_t b : bytes) crc = kTable[(crc ^ b) & 0xFFu] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

ModelError Model::parse(std::span<const std::uint8_t> bytes) {
  valid_ = false;
  tensor_count_ = 0;
  op_count_ = 0;
  if (bytes.size() < kHeaderBytes + 4) return ModelError::kTooShort;
  const std::uint8_t* d = bytes.data();
  if (load<std::uint32_t>(d) != kMagic) return ModelError::kBadMagic;
  if (load<std::uint16_t>(d + 4) != kVersion) return ModelError::kBadVersion;
  if (load<std::uint16_t>(d + 6) != kHeaderBytes) return ModelError::kBadHeader;
  if (load<std::uint32_t>(d + 8) != bytes.size()) return ModelError::kSizeMismatch;
  const std::size_t body = bytes.size() - 4;
  if (crc32(bytes.first(body)) != load<std::uint32_t>(d + body)) return ModelError::kBadChecksum;

  Reader r(d, body);
  r.take(12);
  const auto tensor_count = r.get<std::uint16_t>();
  const auto op_count = r.get<std::uint16_t>();
  const auto input = r.get<std::uint16_t>();
  const auto output = r.get<std::uint16_t>();
  const auto input_channels = r.get<std::uint16_t>();
  const auto max_down = r.get<std::uint16_t>();
  const auto threshold = r.get<float>();
  const auto param_count = r.get<std::uint32_t>();
  const auto flags = r.get<std::uint32_t>();
  if (tensor_count > kMaxTensors || op_count > kMaxOps) return ModelError::kTooLarge;
  if (tensor_count < 2 || op_count < 1 || input >= tensor_count || output >= tensor_count || input == output ||
      input_channels != 3 || !isPow2(max_down) || max_down > kMaxDown || !std::isfinite(threshold) || flags != 0) {
    return ModelError::kBadHeader;
  }
  if (!r.has(static_cast<std::size_t>(tensor_count) * 12)) return ModelError::kBadHeader;
  for (std::size_t i = 0; i < tensor_count; ++i) {
    TensorInfo t;
    t.channels = r.get<std::uint16_t>();
    t.down = r.get<std::uint16_t>();
    t.scale = r.get<float>();
    t.zero_point = r.get<std::int32_t>();
    if (t.channels > kMaxChannels) return ModelError::kTooLarge;
    if (t.channels == 0 || !isPow2(t.down) || t.down > max_down || !std::isfinite(t.scale) || !(t.scale > 0.0f) ||
        t.zero_point < -128 || t.zero_point > 127) {
      return ModelError::kBadTensor;
    }
    tensors_[i] = t;
  }
  const TensorInfo& in = tensors_[input];
  if (in.channels != input_channels || in.down != 1) return ModelError::kBadTensor;

  // Each tensor is produced exactly once, by an op that comes before its consumers.
  std::array<bool, kMaxTensors> produced{};
  produced[input] = true;
  for (std::size_t i = 0; i < op_count; ++i) {
    if (!r.has(kOpHeaderBytes)) return ModelError::kBadOp;
    OpInfo op;
    const auto kind = r.get<std::uint8_t>();
    op.kernel = r.get<std::uint8_t>();
    op.stride = r.get<std::uint8_t>();
    const auto relu = r.get<std::uint8_t>();
    op.in0 = r.get<std::uint16_t>();
    op.in1 = r.get<std::uint16_t>();
    op.out = r.get<std::uint16_t>();
    op.cin = r.get<std::uint16_t>();
    op.cout = r.get<std::uint16_t>();
    const auto reserved = r.get<std::uint16_t>();
    if (kind < 1 || kind > 3 || relu > 1 || reserved != 0) return ModelError::kBadOp;
    op.kind = static_cast<OpKind>(kind);
    op.relu = relu == 1;
    if (op.in0 >= tensor_count || op.out >= tensor_count || !produced[op.in0] || produced[op.out]) {
      return ModelError::kBadOp;
    }
    const TensorInfo& a = tensors_[op.in0];
    const TensorInfo& o = tensors_[op.out];
    const bool same_quant = a.scale == o.scale && a.zero_point == o.zero_point;
    if (op.kind == OpKind::kConv) {
      if ((op.kernel != 1 && op.kernel != 3) || (op.stride != 1 && op.stride != 2) || op.in1 != kNoTensor ||
          op.cin != a.channels || op.cout != o.channels || o.down != a.down * op.stride) {
        return ModelError::kBadOp;
      }
      const std::size_t n = op.weightCount();
      const std::size_t payload = n + 4 * op.cout * 3 + op.cout + 4 * n + 4 * op.cout;
      if (!r.has(payload)) return ModelError::kBadOp;
      op.weights_q = r.take(n);
      op.bias_q = r.take(4 * static_cast<std::size_t>(op.cout));
      op.multiplier = r.take(4 * static_cast<std::size_t>(op.cout));
      op.shift = r.take(op.cout);
      op.weight_scale = r.take(4 * static_cast<std::size_t>(op.cout));
      op.weights_f = r.take(4 * n);
      op.bias_f = r.take(4 * static_cast<std::size_t>(op.cout));
      for (std::size_t c = 0; c < op.cout; ++c) {
        const std::int32_t m = op.multiplierAt(c);
        const int s = op.shiftAt(c);
        const float ws = op.weightScale(c);
        if ((m != 0 && m < (1 << 30)) || m < 0 || s < 0 || s > 31 || !std::isfinite(ws) || ws < 0.0f ||
            !std::isfinite(op.biasF(c))) {
          return ModelError::kBadQuantization;
        }
      }
      for (std::size_t k = 0; k < n; ++k) {
        if (!std::isfinite(op.weightF(k)) || op.weightQ(k) == -128) return ModelError::kBadQuantization;
      }
    } else if (op.kind == OpKind::kUpsample2) {
      if (op.in1 != kNoTensor || o.channels != a.channels || a.down != 2 * o.down || !same_quant) {
        return ModelError::kBadOp;
      }
    } else {
      if (op.in1 >= tensor_count || !produced[op.in1]) return ModelError::kBadOp;
      const TensorInfo& b = tensors_[op.in1];
      if (a.down != o.down || b.down != o.down || a.channels + b.channels != o.channels || !same_quant ||
          b.scale != o.scale || b.zero_point != o.zero_point) {
        return ModelError::kBadOp;
      }
    }
    produced[op.out] = true;
    ops_[i] = op;
  }
  if (r.pos() != body) return ModelError::kTrailingBytes;
  if (!produced[output] || tensors_[output].channels != 1) return ModelError::kBadOp;

  tensor_count_ = tensor_count;
  op_count_ = op_count;
  input_tensor_ = input;
  output_tensor_ = output;
  max_down_ = max_down;
  threshold_logit_ = threshold;
  param_count_ = param_count;
  valid_ = true;
  return ModelError::kOk;
}

}  // namespace gatsbi::vision
