#pragma once
// The detector as an anytime scheduler task: submit() hands it a picture, run(budget) advances
// the inference a row band at a time and, when the map is complete, extracts the boxes. The
// mission task polls ready() and takes the detections. Refused pictures are counted by reason.
#include <array>
#include <cstdint>

#include "core/exec/scheduler.hpp"
#include "core/vision/detect.hpp"
#include "core/vision/engine.hpp"

namespace gatsbi::vision {

class DetectorTask : public exec::Task {
 public:
  DetectorTask(Engine& engine, BoxFinder& boxes) : engine_(engine), boxes_(boxes) {}

  // Starts a new picture (dropping one in progress). The pixels must stay valid until ready().
  EngineError submit(const ImageView& image, Precision precision = Precision::kInt8) {
    ready_ = false;
    busy_ = false;
    const EngineError e = engine_.begin(image, precision);
    if (e != EngineError::kOk) {
      ++refused_[static_cast<std::size_t>(engine_.imageError())];
      return e;
    }
    busy_ = true;
    return e;
  }

  void run(exec::Budget& budget) override {
    if (!busy_) return;
    if (engine_.step(budget)) {
      boxes_.find(engine_);
      busy_ = false;
      ready_ = true;
      ++frames_;
    }
  }

  bool busy() const { return busy_; }
  bool ready() const { return ready_; }
  const BoxFinder& boxes() const { return boxes_; }
  std::uint64_t frames() const { return frames_; }
  std::uint64_t refused(ImageError reason) const { return refused_[static_cast<std::size_t>(reason)]; }

 private:
  Engine& engine_;
  BoxFinder& boxes_;
  bool busy_ = false;
  bool ready_ = false;
  std::uint64_t frames_ = 0;
  std::array<std::uint64_t, 16> refused_{};
};

}  // namespace gatsbi::vision
