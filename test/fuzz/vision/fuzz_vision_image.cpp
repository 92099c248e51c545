// libFuzzer entry: arbitrary bytes as a camera picture (binary PPM / PGM, core's only decoder),
// then handed to the detector engine, which must accept or refuse it with a reason.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/vision/engine.hpp"
#include "core/vision/image.hpp"
#include "test/unit/vision/model_builder.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gatsbi::vision;
  static std::vector<std::uint8_t> buffer(96 * 96 * 3);
  const PnmResult r = decodePnm(std::span<const std::uint8_t>(data, size), buffer, 96);
  if (r.error != ImageError::kOk) return 0;
  static const std::vector<std::uint8_t> model_bytes = testing::serialize(testing::threeLayerModel(1, 4, 8, 3, 2, true));
  static Model model;
  static Engine engine;
  static bool ready = model.parse(model_bytes) == ModelError::kOk &&
                      engine.configure(model, EngineConfig{64, 64, true, false, KernelIsa::kAvxVnni, false}) ==
                          EngineError::kOk;
  if (!ready) __builtin_trap();
  if (engine.begin(r.view, Precision::kInt8) != EngineError::kOk) return 0;
  gatsbi::exec::Budget budget = gatsbi::exec::Budget::unlimited();
  if (!engine.step(budget)) __builtin_trap();
  return 0;
}
