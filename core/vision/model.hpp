#pragma once
// The crack-detector model file (.gcm), version 1. Written by tools/crackdet/export.py; parsed here
// from bytes (the caller reads the file). All numbers little-endian, no padding, no alignment.
//
//   header, 36 bytes:
//     char[4] magic "GCMF"; u16 version (1); u16 header_bytes (36); u32 file_bytes;
//     u16 tensor_count; u16 op_count; u16 input_tensor; u16 output_tensor;
//     u16 input_channels (3); u16 max_down (stride of the coarsest tensor); f32 threshold_logit;
//     u32 param_count; u32 flags (0)
//   tensor_count × 12 bytes: u16 channels; u16 down (1, 2, 4, 8, …); f32 scale; i32 zero_point
//   op_count × (16 bytes + payload):
//     u8 kind (1 conv, 2 upsample ×2 nearest, 3 concat); u8 kernel (1 or 3); u8 stride (1 or 2);
//     u8 relu (0/1); u16 in0; u16 in1 (concat only, else 0xFFFF); u16 out; u16 cin; u16 cout; u16 0
//     conv payload: i8 weights[cout][ky][kx][cin]; i32 bias[cout] (scale s_in·s_w[c]);
//                   i32 multiplier[cout] (0 or [2^30, 2^31)); i8 shift[cout] ([0, 31]);
//                   f32 weight_scale[cout]; f32 weights[cout][ky][kx][cin]; f32 bias[cout]
//   u32 CRC-32 (IEEE 802.3, reflected, as zlib.crc32) of every byte before it.
//
// Conv padding is kernel / 2 ("same"); output size = input size / stride. Tensors are NHWC.
// Concat and upsample must not change quantization: their inputs and output share scale and
// zero point (the exporter calibrates them jointly), so they are exact copies in int8.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace gatsbi::vision {

enum class ModelError : std::uint8_t {
  kOk = 0,
  kTooShort,          // fewer bytes than a header and a checksum
  kBadMagic,
  kBadVersion,        // a version this build does not read
  kSizeMismatch,      // header's file_bytes differs from the bytes given (truncated or padded)
  kBadChecksum,
  kBadHeader,         // header_bytes, counts or tensor ids out of range
  kBadTensor,         // zero channels, bad down factor, non-finite or non-positive scale, zp out of int8
  kBadOp,             // unknown kind, kernel, stride, tensor ids, or shapes that do not chain
  kBadQuantization,   // multiplier or shift outside the format's ranges, non-finite floats
  kTrailingBytes,     // ops end before the checksum
  kTooLarge,          // more tensors, ops or channels than this build holds
};
std::string_view toString(ModelError e);

enum class OpKind : std::uint8_t { kConv = 1, kUpsample2 = 2, kConcat = 3 };

struct TensorInfo {
  std::uint16_t channels = 0;
  std::uint16_t down = 1;
  float scale = 1.0f;
  std::int32_t zero_point = 0;
};

// A view into the model bytes; the bytes must outlive it. Arrays are unaligned: read them with
// the accessors (memcpy), never by casting.
struct OpInfo {
  OpKind kind = OpKind::kConv;
  std::uint8_t kernel = 1;
  std::uint8_t stride = 1;
  bool relu = false;
  std::uint16_t in0 = 0;
  std::uint16_t in1 = 0xFFFF;
  std::uint16_t out = 0;
  std::uint16_t cin = 0;
  std::uint16_t cout = 0;
  const std::uint8_t* weights_q = nullptr;   // i8 [cout][k][k][cin]
  const std::uint8_t* bias_q = nullptr;      // i32 [cout]
  const std::uint8_t* multiplier = nullptr;  // i32 [cout]
  const std::uint8_t* shift = nullptr;       // i8 [cout]
  const std::uint8_t* weight_scale = nullptr;  // f32 [cout]
  const std::uint8_t* weights_f = nullptr;   // f32 [cout][k][k][cin]
  const std::uint8_t* bias_f = nullptr;      // f32 [cout]

  std::size_t weightCount() const { return static_cast<std::size_t>(cout) * kernel * kernel * cin; }
  std::int8_t weightQ(std::size_t i) const { return static_cast<std::int8_t>(weights_q[i]); }
  std::int32_t biasQ(std::size_t c) const;
  std::int32_t multiplierAt(std::size_t c) const;
  std::int8_t shiftAt(std::size_t c) const { return static_cast<std::int8_t>(shift[c]); }
  float weightScale(std::size_t c) const;
  float weightF(std::size_t i) const;
  float biasF(std::size_t c) const;
};

class Model {
 public:
  static constexpr std::uint32_t kMagic = 0x464D4347u;  // "GCMF" read little-endian
  static constexpr std::uint16_t kVersion = 1;
  static constexpr std::size_t kHeaderBytes = 36;
  static constexpr std::size_t kOpHeaderBytes = 16;
  static constexpr std::size_t kMaxTensors = 32;
  static constexpr std::size_t kMaxOps = 32;
  static constexpr std::uint16_t kMaxChannels = 256;
  static constexpr std::uint16_t kMaxDown = 64;

  // Checks everything (checksum, ranges, that every op's shapes chain) and keeps views into bytes.
  ModelError parse(std::span<const std::uint8_t> bytes);

  bool valid() const { return valid_; }
  std::size_t tensorCount() const { return tensor_count_; }
  std::size_t opCount() const { return op_count_; }
  const TensorInfo& tensor(std::size_t i) const { return tensors_[i]; }
  const OpInfo& op(std::size_t i) const { return ops_[i]; }
  std::uint16_t inputTensor() const { return input_tensor_; }
  std::uint16_t outputTensor() const { return output_tensor_; }
  std::uint16_t maxDown() const { return max_down_; }
  float thresholdLogit() const { return threshold_logit_; }
  std::uint32_t paramCount() const { return param_count_; }

 private:
  bool valid_ = false;
  std::size_t tensor_count_ = 0;
  std::size_t op_count_ = 0;
  std::array<TensorInfo, kMaxTensors> tensors_{};
  std::array<OpInfo, kMaxOps> ops_{};
  std::uint16_t input_tensor_ = 0;
  std::uint16_t output_tensor_ = 0;
  std::uint16_t max_down_ = 1;
  float threshold_logit_ = 0.0f;
  std::uint32_t param_count_ = 0;
};

// CRC-32 (IEEE, reflected, init and final xor 0xFFFFFFFF), the same as zlib.crc32.
std::uint32_t crc32(std::span<const std::uint8_t> bytes);

}  // namespace gatsbi::vision
