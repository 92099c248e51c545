#pragma once
// Runs a parsed Model on one image at a time, int8 (integer-only) or float, as an anytime
// computation: begin() takes the image, step(budget) computes row bands until the budget is spent
// and resumes there on the next call. All memory is allocated by configure() for the largest
// image it is told about; begin() and step() never allocate.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "core/exec/budget.hpp"
#include "core/vision/image.hpp"
#include "core/vision/kernels.hpp"
#include "core/vision/model.hpp"

namespace gatsbi::vision {

enum class Precision : std::uint8_t { kInt8, kFloat };

// A finished crack map: decisions and logits on a grid `down` times coarser than the image.
class CrackMap {
 public:
  virtual ~CrackMap() = default;
  virtual int mapWidth() const = 0;
  virtual int mapHeight() const = 0;
  virtual int mapDown() const = 0;
  virtual bool crack(int x, int y) const = 0;
  virtual float logit(int x, int y) const = 0;
};

struct EngineConfig {
  std::uint32_t max_width_px = 544;
  std::uint32_t max_height_px = 384;
  bool int8 = true;
  bool float_path = false;  // float buffers cost 4× the int8 ones; tests and benchmarks turn it on
  KernelIsa isa = KernelIsa::kAvxVnni;  // the best available at or below this level is used (isaLevel)
  bool force_isa = false;  // use exactly isa (the reference if the CPU lacks it)
  CpuInfo cpu{};           // what the platform reports (AArch64: HWCAP, for the dot-product kernels)
};

enum class EngineError : std::uint8_t {
  kOk = 0,
  kModelInvalid,
  kBadConfig,      // zero or unaligned maximum size, no precision enabled
  kNotConfigured,
  kPrecisionOff,   // begin() asked for a precision configure() did not enable
  kImage,          // see imageError()
};
std::string_view toString(EngineError e);

class Engine final : public CrackMap {
 public:
  // The model (and the bytes it views) must outlive the engine.
  EngineError configure(const Model& model, const EngineConfig& config);

  // Validates the image and starts a new inference. Sizes must be multiples of model.maxDown().
  EngineError begin(const ImageView& image, Precision precision);
  ImageError imageError() const { return image_error_; }

  // Computes until the budget is exhausted or the output is complete; true when complete.
  // One work unit is charged per output row of any op (and per input row converted).
  bool step(exec::Budget& budget);
  bool done() const { return running_ && op_ == op_count_ + 1; }

  // Output map (the model's output tensor, 1/outputDown() of the image), valid once done().
  int outputWidth() const { return out_w_; }
  int outputHeight() const { return out_h_; }
  int outputDown() const { return output_down_; }
  float logit(int x, int y) const override;
  bool crack(int x, int y) const override;
  int mapWidth() const override { return done() ? out_w_ : 0; }
  int mapHeight() const override { return done() ? out_h_ : 0; }
  int mapDown() const override { return output_down_; }
  std::int8_t logitQ(int x, int y) const;  // int8 runs only
  Precision precision() const { return precision_; }
  KernelIsa isa() const { return kernels_.isa; }
  std::int32_t thresholdQ() const { return threshold_q_; }

  // Tests: a tensor's plane for the current image.
  Plane<std::int8_t> planeQ(std::size_t tensor) const;
  Plane<float> planeF(std::size_t tensor) const;
  std::size_t bytesAllocated() const { return bytes_; }
  const ConvLayer* convLayer(std::size_t op) const;
  // Runs one conv op of the int8 path with another kernel set (tests compare kernels).
  void runConvWith(std::size_t op, const KernelSet& kernels, const Plane<std::int8_t>& in,
                   const Plane<std::int8_t>& out) const;

 private:
  struct OpState {
    ConvLayer conv;         // conv ops only
    bool in_place = false;  // concat whose inputs are written straight into its output
  };
  void setupPlanes(int width, int height);
  bool stepOp(std::size_t i, exec::Budget& budget);

  const Model* model_ = nullptr;
  EngineConfig config_{};
  KernelSet kernels_{};
  std::size_t op_count_ = 0;
  std::vector<OpState> ops_;
  // Storage: one buffer per tensor for each precision, sized for the maximum image.
  std::vector<std::vector<std::int8_t>> store_q_;
  std::vector<std::vector<float>> store_f_;
  std::vector<Plane<std::int8_t>> planes_q_;
  std::vector<Plane<float>> planes_f_;
  // A concat input written in place is a channel slice of the concat's output: parent and offset.
  std::vector<int> alias_parent_;
  std::vector<int> alias_offset_;
  std::vector<std::int8_t> weights_q_;
  std::vector<std::int32_t> params_;
  std::vector<std::int8_t> packed_i8_;
  std::vector<std::int16_t> packed_i16_;
  std::vector<float> floats_;
  std::vector<unsigned char> scratch_store_;
  Scratch scratch_{};
  std::int8_t input_lut_[256] = {};
  std::size_t bytes_ = 0;

  // Current run.
  ImageView image_{};
  ImageError image_error_ = ImageError::kOk;
  Precision precision_ = Precision::kInt8;
  bool running_ = false;
  std::size_t op_ = 0;  // 0 = converting the input, i = op i − 1, op_count_ + 1 = done
  int row_ = 0;
  int cur_w_ = 0;
  int cur_h_ = 0;
  int out_w_ = 0;
  int out_h_ = 0;
  int output_down_ = 1;
  std::int32_t threshold_q_ = 0;
};

}  // namespace gatsbi::vision
