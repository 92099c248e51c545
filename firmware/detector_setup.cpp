#include "firmware/detector_setup.hpp"

#include <sys/auxv.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "drivers/linux/files.hpp"

namespace gatsbi::firmware {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A short name of what is wrong, for the ground station.
std::string_view shortReason(vision::ModelError e) {
  switch (e) {
    case vision::ModelError::kTooShort:
    case vision::ModelError::kSizeMismatch: return "model truncated";
    case vision::ModelError::kBadChecksum: return "model corrupt";
    case vision::ModelError::kBadVersion: return "model version";
    case vision::ModelError::kBadMagic: return "not a model file";
    default: return "model invalid";
  }
}

DetectorSetup refuse(std::string reason, std::string_view short_reason) {
  DetectorSetup s;
  s.reason = "crack detector off: " + reason;
  s.ground_text = "Detector off: " + std::string(short_reason);
  if (s.ground_text.size() > kGroundTextChars) s.ground_text.resize(kGroundTextChars);
  return s;
}

std::string describeModelError(vision::ModelError e, std::span<const std::uint8_t> bytes) {
  std::string text(vision::toString(e));
  if (e == vision::ModelError::kBadVersion && bytes.size() >= 6) {
    std::uint16_t found = 0;
    std::memcpy(&found, bytes.data() + 4, 2);
    text += " " + std::to_string(found) + " (this build reads version " + std::to_string(vision::Model::kVersion) + ")";
  } else if (e == vision::ModelError::kSizeMismatch && bytes.size() >= 12) {
    std::uint32_t header_bytes = 0;
    std::memcpy(&header_bytes, bytes.data() + 8, 4);
    text += ": " + std::to_string(bytes.size()) + " bytes, the header says " + std::to_string(header_bytes);
  }
  return text;
}

}  // namespace

DetectorOptions detectorOptionsFrom(const config::Params& params) {
  DetectorOptions o;
  o.image_width_px = params.camera.image_width_px;
  o.image_height_px = params.camera.image_height_px;
  o.half_fov_deg = params.view.half_fov_deg;
  // Linux reports CPU features through the auxiliary vector; the AArch64 dot-product kernels
  // need it (core/vision cannot ask the OS). On x86-64 the word is ignored (CPUID is read there).
  o.cpu.linux_hwcap = ::getauxval(AT_HWCAP);
  return o;
}

DetectorSetup setUpDetectorFromBytes(std::vector<std::uint8_t> bytes, std::string_view source,
                                     const DetectorOptions& options) {
  const std::string file(source);
  auto parts = std::make_unique<DetectorParts>();
  parts->model_bytes = std::move(bytes);
  const vision::ModelError me = parts->model.parse(parts->model_bytes);
  if (me != vision::ModelError::kOk) {
    return refuse(file + ": " + describeModelError(me, parts->model_bytes), shortReason(me));
  }
  const std::uint32_t w = options.image_width_px, h = options.image_height_px;
  const std::uint32_t down = parts->model.maxDown();
  const std::string size = std::to_string(w) + "x" + std::to_string(h) + " px";
  if (w == 0 || h == 0 || w % down != 0 || h % down != 0) {
    return refuse("camera pictures of " + size + " (camera.image_width_px, camera.image_height_px) are not a multiple of " +
                      std::to_string(down) + " px, the stride of " + file,
                  "image size " + std::to_string(w) + "x" + std::to_string(h));
  }
  if (!(options.half_fov_deg > 0.0 && options.half_fov_deg < 90.0)) {
    return refuse("half field of view " + std::to_string(options.half_fov_deg) + " deg is outside (0, 90) (view.half_fov_deg)",
                  "camera field of view");
  }
  vision::EngineConfig ec;
  ec.max_width_px = w;
  ec.max_height_px = h;
  ec.int8 = true;
  ec.float_path = false;
  ec.cpu = options.cpu;
  const vision::EngineError ee = parts->engine.configure(parts->model, ec);
  if (ee != vision::EngineError::kOk) {
    return refuse(file + " with " + size + " pictures: " + std::string(vision::toString(ee)), "engine setup");
  }
  const std::size_t map_px = static_cast<std::size_t>(w / parts->engine.outputDown()) * (h / parts->engine.outputDown());
  parts->boxes.configure(map_px, options.min_area_px);

  const double fx = 0.5 * w / std::tan(options.half_fov_deg * kPi / 180.0);
  parts->camera = vision::PinholeCamera{fx, fx, 0.5 * w, 0.5 * h, w, h};

  DetectorSetup s;
  char mb[32];
  std::snprintf(mb, sizeof(mb), "%.1f MB", static_cast<double>(parts->engine.bytesAllocated()) / 1e6);
  s.summary = "crack detector on: " + file + ", " + size + ", int8 " + std::string(vision::toString(parts->engine.isa())) +
              ", " + mb;
  s.parts = std::move(parts);
  return s;
}

DetectorSetup setUpDetector(const std::string& model_path, const DetectorOptions& options) {
  if (model_path.empty()) return refuse("no model file configured", "no model file");
  linux_io::FileText file = linux_io::readTextFile(model_path, kMaxModelFileBytes);
  if (!file.text) return refuse(file.error, "model file unreadable");
  std::vector<std::uint8_t> bytes(file.text->begin(), file.text->end());
  return setUpDetectorFromBytes(std::move(bytes), model_path, options);
}

DetectorSetup setUpDetector(const std::string& model_path, const config::Params& params) {
  return setUpDetector(model_path, detectorOptionsFrom(params));
}

}  // namespace gatsbi::firmware
