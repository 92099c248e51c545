// libFuzzer entry: arbitrary bytes as a crack-detector model file (as given, and with the checksum repaired). Whatever parses must also
// configure and run on a small image, int8 and float, without crashing.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "core/vision/engine.hpp"
#include "core/vision/model.hpp"

namespace {
void runOne(std::span<const std::uint8_t> bytes) {
  using namespace gatsbi::vision;
  Model model;
  if (model.parse(bytes) != ModelError::kOk) return;
  Engine engine;
  EngineConfig cfg;
  cfg.max_width_px = 64;
  cfg.max_height_px = 64;
  cfg.float_path = true;
  if (engine.configure(model, cfg) != EngineError::kOk) return;
  static std::uint8_t pixels[64 * 64 * 3];
  for (std::size_t i = 0; i < sizeof pixels; ++i) pixels[i] = static_cast<std::uint8_t>(i * 31);
  const std::uint32_t side = 64 / model.maxDown() * model.maxDown();
  const ImageView image{pixels, side, side, 64 * 3};
  for (Precision p : {Precision::kInt8, Precision::kFloat}) {
    if (engine.begin(image, p) != EngineError::kOk) continue;
    gatsbi::exec::Budget budget = gatsbi::exec::Budget::unlimited();
    engine.step(budget);
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  runOne(std::span<const std::uint8_t>(data, size));
  // The checksum stops almost every mutation at the door; also try the same bytes with the size
  // field and the CRC repaired, so the fuzzer reaches the table and op validation behind it.
  if (size >= gatsbi::vision::Model::kHeaderBytes + 4) {
    std::vector<std::uint8_t> fixed(data, data + size);
    const auto n = static_cast<std::uint32_t>(size);
    std::memcpy(fixed.data() + 8, &n, 4);
    const std::uint32_t crc = gatsbi::vision::crc32(std::span<const std::uint8_t>(fixed.data(), size - 4));
    std::memcpy(fixed.data() + size - 4, &crc, 4);
    runOne(fixed);
  }
  return 0;
}
