#pragma once
// Start-up of the onboard crack detector (core/vision). Reads the model file the configuration
// names, checks it, checks the camera's picture size against the network, and builds the engine,
// the box finder and the anytime task. Nothing here is fatal: a missing, truncated, corrupt or
// wrong-version model file, or a picture size the network cannot take, comes back as a reason,
// and the executive flies without the detector, writing `reason` to the flight log and
// `ground_text` to the ground station.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/config/params.hpp"
#include "core/vision/detector_task.hpp"
#include "core/vision/engine.hpp"
#include "core/vision/model.hpp"

namespace gatsbi::firmware {

// The detector's pieces, at fixed addresses (the engine views the model, the model views the
// bytes, the task holds the engine and the box finder).
struct DetectorParts {
  std::vector<std::uint8_t> model_bytes;
  vision::Model model;
  vision::Engine engine;
  vision::BoxFinder boxes;
  vision::DetectorTask task{engine, boxes};
  vision::PinholeCamera camera;  // the pictures' intrinsics, for DetectorTask::connect
};

struct DetectorSetup {
  std::unique_ptr<DetectorParts> parts;  // null: fly without the detector
  std::string summary;      // on: "crack detector on: <file>, 544x384 px, int8 neon-dotprod, 7.6 MB"
  std::string reason;       // off: one line naming the file and what is wrong with it
  std::string ground_text;  // off: at most kGroundTextChars, for a MAVLink STATUSTEXT
  bool ok() const { return parts != nullptr; }
};

inline constexpr std::size_t kGroundTextChars = 50;     // STATUSTEXT's text field
inline constexpr std::size_t kMaxModelFileBytes = 16u << 20;  // v1 models are ~270 kB

struct DetectorOptions {
  std::uint32_t image_width_px = 544;   // what the camera delivers (camera.image_width_px)
  std::uint32_t image_height_px = 384;  // camera.image_height_px
  double half_fov_deg = 30.0;           // horizontal, square pixels (view.half_fov_deg)
  std::uint32_t min_area_px = 16;       // smaller crack components are ignored
  vision::CpuInfo cpu{};                // the platform's CPU features (getauxval(AT_HWCAP))
};

// The options from the configuration, with this process's HWCAP.
DetectorOptions detectorOptionsFrom(const config::Params& params);

// Reads model_path (already resolved, e.g. config::resolveBeside(config_path, <model key>)); an
// empty path means "no model configured" and is refused like the rest.
DetectorSetup setUpDetector(const std::string& model_path, const DetectorOptions& options);
DetectorSetup setUpDetector(const std::string& model_path, const config::Params& params);

// The same from bytes already read (tests); source names the file in the messages.
DetectorSetup setUpDetectorFromBytes(std::vector<std::uint8_t> bytes, std::string_view source,
                                     const DetectorOptions& options);

}  // namespace gatsbi::firmware
