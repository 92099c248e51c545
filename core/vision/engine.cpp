#include "core/vision/engine.hpp"

#include <cmath>
#include <cstring>
#include <limits>

namespace gatsbi::vision {

std::string_view toString(EngineError e) {
  switch (e) {
    case EngineError::kOk: return "ok";
    case EngineError::kModelInvalid: return "model not parsed or invalid";
    case EngineError::kBadConfig: return "engine configuration invalid";
    case EngineError::kNotConfigured: return "engine not configured";
    case EngineError::kPrecisionOff: return "precision not enabled at configure time";
    case EngineError::kImage: return "image refused";
  }
  return "unknown engine error";
}

namespace {
int roundUp(int v, int m) { return (v + m - 1) / m * m; }

template <typename T>
void fillBorder(const Plane<T>& p, T value) {
  const int c = p.channels;
  T* top = p.data - p.row_stride - c;
  T* bottom = p.data + p.height * p.row_stride - c;
  for (std::ptrdiff_t i = 0; i < p.row_stride; ++i) {
    top[i] = value;
    bottom[i] = value;
  }
  for (int y = 0; y < p.height; ++y) {
    T* left = p.data + y * p.row_stride - c;
    T* right = p.data + y * p.row_stride + static_cast<std::ptrdiff_t>(p.width) * c;
    for (int k = 0; k < c; ++k) {
      left[k] = value;
      right[k] = value;
    }
  }
}

template <typename T>
void upsampleRow(const Plane<T>& in, const Plane<T>& out, int y) {
  const std::size_t n = static_cast<std::size_t>(out.channels) * sizeof(T);
  if (y % 2 == 1 && out.pixel_stride == out.channels) {
    std::memcpy(out.at(y, 0), out.at(y - 1, 0), n * static_cast<std::size_t>(out.width));
    return;
  }
  for (int x = 0; x < out.width; ++x) std::memcpy(out.at(y, x), in.at(y / 2, x / 2), n);
}

template <typename T>
void concatRow(const Plane<T>& a, const Plane<T>& b, const Plane<T>& out, int y) {
  const std::size_t na = static_cast<std::size_t>(a.channels) * sizeof(T);
  const std::size_t nb = static_cast<std::size_t>(b.channels) * sizeof(T);
  for (int x = 0; x < out.width; ++x) {
    T* dst = out.at(y, x);
    std::memcpy(dst, a.at(y, x), na);
    std::memcpy(dst + a.channels, b.at(y, x), nb);
  }
}
}  // namespace

EngineError Engine::configure(const Model& model, const EngineConfig& config) {
  model_ = nullptr;
  running_ = false;
  if (!model.valid()) return EngineError::kModelInvalid;
  const std::uint32_t down = model.maxDown();
  if (config.max_width_px == 0 || config.max_height_px == 0 || config.max_width_px % down != 0 ||
      config.max_height_px % down != 0 || config.max_width_px > 8192 || config.max_height_px > 8192 ||
      (!config.int8 && !config.float_path)) {
    return EngineError::kBadConfig;
  }
  config_ = config;
  // Exactly the requested ISA, or the best this CPU has at or below its level.
  kernels_ = kernelsFor(config.force_isa ? config.isa : bestIsaAtOrBelow(config.isa, config.cpu), config.cpu);

  bytes_ = 0;
  const std::size_t nt = model.tensorCount();
  op_count_ = model.opCount();
  ops_.assign(op_count_, {});
  // Concats are done in place when both inputs can be channel slices of the output: the
  // producers then write straight into it and the copy disappears. Slices do not nest.
  alias_parent_.assign(nt, -1);
  alias_offset_.assign(nt, 0);
  {
    std::vector<bool> is_parent(nt, false);
    for (std::size_t i = 0; i < op_count_; ++i) {
      const OpInfo& op = model.op(i);
      if (op.kind != OpKind::kConcat) continue;
      auto free_input = [&](std::uint16_t t) {
        return t != model.inputTensor() && alias_parent_[t] < 0 && !is_parent[t];
      };
      if (op.in0 == op.in1 || !free_input(op.in0) || !free_input(op.in1) || alias_parent_[op.out] >= 0) continue;
      alias_parent_[op.in0] = op.out;
      alias_parent_[op.in1] = op.out;
      alias_offset_[op.in1] = model.tensor(op.in0).channels;
      is_parent[op.out] = true;
      ops_[i].in_place = true;
    }
  }
  store_q_.assign(config.int8 ? nt : 0, {});
  store_f_.assign(config.float_path ? nt : 0, {});
  planes_q_.assign(nt, {});
  planes_f_.assign(nt, {});
  for (std::size_t t = 0; t < nt; ++t) {
    if (alias_parent_[t] >= 0) continue;
    const TensorInfo& ti = model.tensor(t);
    const std::size_t w = config.max_width_px / ti.down + 2, h = config.max_height_px / ti.down + 2;
    const std::size_t n = w * h * ti.channels;
    if (config.int8) store_q_[t].assign(n, static_cast<std::int8_t>(ti.zero_point));
    if (config.float_path) store_f_[t].assign(n, 0.0f);
    bytes_ += (config.int8 ? n : 0) + (config.float_path ? 4 * n : 0);
  }

  // Sizes of the per-conv arrays, then one allocation each, then the pointers.
  std::size_t nw = 0, np = 0, n8 = 0, n16 = 0, nf = 0, scratch = 0;
  for (std::size_t i = 0; i < op_count_; ++i) {
    const OpInfo& op = model.op(i);
    if (op.kind != OpKind::kConv) continue;
    ConvLayer& l = ops_[i].conv;
    l.kernel = op.kernel;
    l.stride = op.stride;
    l.cin = op.cin;
    l.cout = op.cout;
    l.k_real = op.kernel * op.kernel * op.cin;
    l.k_padded = roundUp(l.k_real, 4);
    l.cout_padded = roundUp(l.cout, 8);
    nw += op.weightCount();
    np += l.cout + 4 * static_cast<std::size_t>(l.cout_padded);
    n8 += static_cast<std::size_t>(l.cout_padded) * l.k_padded;
    n16 += static_cast<std::size_t>(l.cout_padded) * l.k_padded;
    nf += op.weightCount() + static_cast<std::size_t>(l.cout_padded) * l.k_real + l.cout_padded;
    const int out_w = static_cast<int>(config.max_width_px / model.tensor(op.out).down);
    const std::size_t s = scratchBytes(l, out_w);
    if (s > scratch) scratch = s;
  }
  weights_q_.assign(nw, 0);
  params_.assign(np, 0);
  packed_i8_.assign(n8, 0);
  packed_i16_.assign(n16, 0);
  floats_.assign(nf, 0.0f);
  scratch_store_.assign(scratch + 64, 0);
  bytes_ += nw + 4 * np + n8 + 2 * n16 + 4 * nf + scratch_store_.size();
  // 64-byte aligned scratch.
  {
    auto addr = reinterpret_cast<std::uintptr_t>(scratch_store_.data());
    scratch_.data = scratch_store_.data() + ((64 - addr % 64) % 64);
    scratch_.bytes = scratch;
  }
  std::size_t ow = 0, opar = 0, o8 = 0, o16 = 0, of = 0;
  for (std::size_t i = 0; i < op_count_; ++i) {
    const OpInfo& op = model.op(i);
    if (op.kind != OpKind::kConv) continue;
    ConvLayer& l = ops_[i].conv;
    const std::size_t n = op.weightCount();
    std::int8_t* wq = weights_q_.data() + ow;
    ow += n;
    for (std::size_t k = 0; k < n; ++k) wq[k] = op.weightQ(k);
    std::int32_t* bias = params_.data() + opar;
    std::int32_t* bias_raw = bias + l.cout;
    std::int32_t* bias_u8 = bias_raw + l.cout_padded;
    std::int32_t* mult = bias_u8 + l.cout_padded;
    std::int32_t* shift = mult + l.cout_padded;
    opar += l.cout + 4 * static_cast<std::size_t>(l.cout_padded);
    const std::int32_t zp_in = model.tensor(op.in0).zero_point;
    for (int c = 0; c < l.cout; ++c) {
      std::int32_t sum_w = 0;
      for (int k = 0; k < l.k_real; ++k) sum_w += wq[static_cast<std::size_t>(c) * l.k_real + k];
      bias[c] = op.biasQ(c);
      // The zero-point folds are computed in 64 bits: a model file is outside input, and a bias
      // near the int32 limits (valid on its own) would overflow once folded. Such a model is refused.
      const std::int64_t raw = static_cast<std::int64_t>(bias[c]) - static_cast<std::int64_t>(zp_in) * sum_w;
      const std::int64_t u8 = static_cast<std::int64_t>(bias[c]) - (static_cast<std::int64_t>(zp_in) + 128) * sum_w;
      constexpr std::int64_t kMin = std::numeric_limits<std::int32_t>::min(), kMax = std::numeric_limits<std::int32_t>::max();
      if (raw < kMin || raw > kMax || u8 < kMin || u8 > kMax) {
        model_ = nullptr;
        return EngineError::kModelInvalid;
      }
      bias_raw[c] = static_cast<std::int32_t>(raw);
      bias_u8[c] = static_cast<std::int32_t>(u8);
      mult[c] = op.multiplierAt(c);
      shift[c] = op.shiftAt(c);
    }
    std::int8_t* p8 = packed_i8_.data() + o8;
    std::int16_t* p16 = packed_i16_.data() + o16;
    o8 += static_cast<std::size_t>(l.cout_padded) * l.k_padded;
    o16 += static_cast<std::size_t>(l.cout_padded) * l.k_padded;
    float* wf = floats_.data() + of;
    float* pf = wf + n;
    float* bf = pf + static_cast<std::size_t>(l.cout_padded) * l.k_real;
    of += n + static_cast<std::size_t>(l.cout_padded) * l.k_real + l.cout_padded;
    for (std::size_t k = 0; k < n; ++k) wf[k] = op.weightF(k);
    for (int c = 0; c < l.cout; ++c) bf[c] = op.biasF(c);
    const int k4n = l.k_padded / 4, k2n = l.k_padded / 2;
    for (int c = 0; c < l.cout; ++c) {
      const int cb = c / 8, j = c % 8;
      for (int k = 0; k < l.k_real; ++k) {
        const std::int8_t w = wq[static_cast<std::size_t>(c) * l.k_real + k];
        p8[(static_cast<std::size_t>(cb) * k4n + k / 4) * 32 + j * 4 + k % 4] = w;
        p16[(static_cast<std::size_t>(cb) * k2n + k / 2) * 16 + j * 2 + k % 2] = w;
        pf[(static_cast<std::size_t>(cb) * l.k_real + k) * 8 + j] = wf[static_cast<std::size_t>(c) * l.k_real + k];
      }
    }
    l.weights = wq;
    l.bias = bias;
    l.bias_raw = bias_raw;
    l.bias_u8 = bias_u8;
    l.multiplier = mult;
    l.shift = shift;
    l.packed_i8 = p8;
    l.packed_i16 = p16;
    l.weights_f = wf;
    l.packed_f = pf;
    l.bias_f = bf;
    l.zp_in = zp_in;
    l.zp_out = model.tensor(op.out).zero_point;
    l.relu = op.relu;
    l.lo = op.relu ? (l.zp_out > -128 ? l.zp_out : -128) : -128;
    l.hi = 127;
  }

  const TensorInfo& in = model.tensor(model.inputTensor());
  for (int p = 0; p < 256; ++p) {
    const double q = std::round(p / 255.0 / static_cast<double>(in.scale)) + in.zero_point;
    input_lut_[p] = static_cast<std::int8_t>(q < -128 ? -128 : (q > 127 ? 127 : q));
  }
  const TensorInfo& out = model.tensor(model.outputTensor());
  output_down_ = out.down;
  threshold_q_ = 128;
  for (int q = -128; q <= 127; ++q) {
    if ((q - out.zero_point) * static_cast<double>(out.scale) >= model.thresholdLogit()) {
      threshold_q_ = q;
      break;
    }
  }
  model_ = &model;
  return EngineError::kOk;
}

void Engine::setupPlanes(int width, int height) {
  for (std::size_t t = 0; t < model_->tensorCount(); ++t) {
    if (alias_parent_[t] >= 0) continue;
    const TensorInfo& ti = model_->tensor(t);
    const int w = width / ti.down, h = height / ti.down, c = ti.channels;
    const std::ptrdiff_t rs = static_cast<std::ptrdiff_t>(w + 2) * c;
    if (!store_q_.empty()) {
      planes_q_[t] = Plane<std::int8_t>{store_q_[t].data() + rs + c, w, h, c, rs, c};
      fillBorder(planes_q_[t], static_cast<std::int8_t>(ti.zero_point));
    }
    if (!store_f_.empty()) {
      planes_f_[t] = Plane<float>{store_f_[t].data() + rs + c, w, h, c, rs, c};
      fillBorder(planes_f_[t], 0.0f);
    }
  }
  // Slices share the parent's border (same zero point: the parser checks concat quantization).
  for (std::size_t t = 0; t < model_->tensorCount(); ++t) {
    const int parent = alias_parent_[t];
    if (parent < 0) continue;
    const int c = model_->tensor(t).channels, off = alias_offset_[t];
    if (!store_q_.empty()) {
      const Plane<std::int8_t>& p = planes_q_[static_cast<std::size_t>(parent)];
      planes_q_[t] = Plane<std::int8_t>{p.data + off, p.width, p.height, c, p.row_stride, p.pixel_stride};
    }
    if (!store_f_.empty()) {
      const Plane<float>& p = planes_f_[static_cast<std::size_t>(parent)];
      planes_f_[t] = Plane<float>{p.data + off, p.width, p.height, c, p.row_stride, p.pixel_stride};
    }
  }
}

EngineError Engine::begin(const ImageView& image, Precision precision) {
  running_ = false;
  image_error_ = ImageError::kOk;
  if (model_ == nullptr) return EngineError::kNotConfigured;
  if ((precision == Precision::kInt8 && !config_.int8) || (precision == Precision::kFloat && !config_.float_path)) {
    return EngineError::kPrecisionOff;
  }
  if (image.rgb == nullptr || image.width_px == 0 || image.height_px == 0) {
    image_error_ = ImageError::kEmpty;
  } else if (image.stride_bytes < 3 * static_cast<std::size_t>(image.width_px)) {
    image_error_ = ImageError::kBadStride;
  } else if (image.width_px > config_.max_width_px || image.height_px > config_.max_height_px) {
    image_error_ = ImageError::kTooLarge;
  } else if (image.width_px % model_->maxDown() != 0 || image.height_px % model_->maxDown() != 0) {
    image_error_ = ImageError::kBadSize;
  }
  if (image_error_ != ImageError::kOk) return EngineError::kImage;
  image_ = image;
  precision_ = precision;
  cur_w_ = static_cast<int>(image.width_px);
  cur_h_ = static_cast<int>(image.height_px);
  setupPlanes(cur_w_, cur_h_);
  out_w_ = cur_w_ / output_down_;
  out_h_ = cur_h_ / output_down_;
  op_ = 0;
  row_ = 0;
  running_ = true;
  return EngineError::kOk;
}

bool Engine::step(exec::Budget& budget) {
  if (!running_) return false;
  while (op_ <= op_count_) {
    if (budget.exhausted()) return false;
    if (op_ == 0) {
      const std::uint8_t* src = image_.row(static_cast<std::uint32_t>(row_));
      const std::size_t n = 3 * static_cast<std::size_t>(cur_w_);
      if (precision_ == Precision::kInt8) {
        std::int8_t* dst = planes_q_[model_->inputTensor()].at(row_, 0);
        for (std::size_t i = 0; i < n; ++i) dst[i] = input_lut_[src[i]];
      } else {
        float* dst = planes_f_[model_->inputTensor()].at(row_, 0);
        for (std::size_t i = 0; i < n; ++i) dst[i] = static_cast<float>(src[i]) / 255.0f;
      }
      budget.charge();
      if (++row_ == cur_h_) {
        op_ = 1;
        row_ = 0;
      }
      continue;
    }
    if (stepOp(op_ - 1, budget)) {
      ++op_;
      row_ = 0;
    }
  }
  return true;
}

// One output row of op i; true when the op is complete.
bool Engine::stepOp(std::size_t i, exec::Budget& budget) {
  const OpInfo& op = model_->op(i);
  const int y = row_;
  if (ops_[i].in_place) return true;  // the producers already wrote the concat
  if (precision_ == Precision::kInt8) {
    const Plane<std::int8_t>& out = planes_q_[op.out];
    switch (op.kind) {
      case OpKind::kConv: kernels_.conv_int8(ops_[i].conv, planes_q_[op.in0], out, y, y + 1, scratch_); break;
      case OpKind::kUpsample2: upsampleRow(planes_q_[op.in0], out, y); break;
      case OpKind::kConcat: concatRow(planes_q_[op.in0], planes_q_[op.in1], out, y); break;
    }
    budget.charge();
    return ++row_ == out.height;
  }
  const Plane<float>& out = planes_f_[op.out];
  switch (op.kind) {
    case OpKind::kConv: kernels_.conv_float(ops_[i].conv, planes_f_[op.in0], out, y, y + 1, scratch_); break;
    case OpKind::kUpsample2: upsampleRow(planes_f_[op.in0], out, y); break;
    case OpKind::kConcat: concatRow(planes_f_[op.in0], planes_f_[op.in1], out, y); break;
  }
  budget.charge();
  return ++row_ == out.height;
}

std::int8_t Engine::logitQ(int x, int y) const { return *planes_q_[model_->outputTensor()].at(y, x); }

float Engine::logit(int x, int y) const {
  if (precision_ == Precision::kFloat) return *planes_f_[model_->outputTensor()].at(y, x);
  const TensorInfo& t = model_->tensor(model_->outputTensor());
  return static_cast<float>(logitQ(x, y) - t.zero_point) * t.scale;
}

bool Engine::crack(int x, int y) const {
  if (precision_ == Precision::kFloat) return logit(x, y) >= model_->thresholdLogit();
  return logitQ(x, y) >= threshold_q_;
}

Plane<std::int8_t> Engine::planeQ(std::size_t tensor) const { return planes_q_[tensor]; }
Plane<float> Engine::planeF(std::size_t tensor) const { return planes_f_[tensor]; }

const ConvLayer* Engine::convLayer(std::size_t op) const {
  if (model_ == nullptr || op >= op_count_ || model_->op(op).kind != OpKind::kConv) return nullptr;
  return &ops_[op].conv;
}

void Engine::runConvWith(std::size_t op, const KernelSet& kernels, const Plane<std::int8_t>& in,
                         const Plane<std::int8_t>& out) const {
  kernels.conv_int8(ops_[op].conv, in, out, 0, out.height, scratch_);
}

}  // namespace gatsbi::vision
