#pragma once
// The detector as an anytime scheduler task. Two ways in:
//  - connect(source, camera, map, sink): run() takes the next picture from an ImageSource,
//    advances the inference a row band at a time, then finds the boxes, casts each box's
//    centroid ray into the map (georef.hpp) and hands the picture and its defects to the
//    DefectSink while the pixels are still valid, then releases the picture;
//  - submit(image): one picture with no pose, for tests and benchmarks; the boxes only.
// Refused pictures are counted by reason and the last reason is kept for the log.
#include <array>
#include <cstdint>
#include <span>

#include "core/exec/scheduler.hpp"
#include "core/log/writer.hpp"
#include "core/vision/defects.hpp"
#include "core/vision/detect.hpp"
#include "core/vision/engine.hpp"
#include "core/vision/georef.hpp"
#include "core/vision/image_source.hpp"

namespace gatsbi::vision {

class DefectSink {
 public:
  virtual ~DefectSink() = default;
  // Once per finished picture from the source, with the defects found on it (possibly none).
  // The pixels and the names are valid only during the call: cut crops here.
  virtual void onPicture(const Capture& capture, std::span<const DefectEntry> defects) = 0;
};

// The flight-log side: one log::DefectRecord per defect, stamped with the exposure time, then
// the picture goes on to `next` (the run folder's writer, if any). name_crops: whether crops are
// kept (the record then names the crop file, else its crop field is empty).
class DefectLogger final : public DefectSink {
 public:
  explicit DefectLogger(log::FlightLogWriter& writer, DefectSink* next = nullptr, bool name_crops = true)
      : writer_(writer), next_(next), name_crops_(name_crops) {}
  void onPicture(const Capture& capture, std::span<const DefectEntry> defects) override;
  std::uint64_t logged() const { return logged_; }
  std::uint64_t dropped() const { return dropped_; }  // records the log buffer refused

 private:
  log::FlightLogWriter& writer_;
  DefectSink* next_;
  bool name_crops_;
  std::uint64_t logged_ = 0;
  std::uint64_t dropped_ = 0;
};

struct DetectorCounters {
  std::uint64_t frames = 0;         // pictures fully processed
  std::uint64_t refused = 0;        // pictures the engine refused (by reason: DetectorTask::refused)
  std::uint64_t abandoned = 0;      // source pictures dropped unfinished by a submit()
  std::uint64_t detections = 0;     // boxes found
  std::uint64_t defects = 0;        // boxes placed on a voxel face
  std::uint64_t unplaced = 0;       // boxes whose ray hit nothing in the map (or a bad pose)
  std::uint64_t boxes_dropped = 0;  // boxes beyond BoxFinder's capacity
};

class DetectorTask : public exec::Task {
 public:
  static constexpr std::size_t kMaxDefects = BoxFinder::kMaxDetections;

  DetectorTask(Engine& engine, BoxFinder& boxes) : engine_(engine), boxes_(boxes) {}

  // Pictures from source, placed with camera (intrinsics of the pictures) and the map's ray cast,
  // results to sink. All four must outlive the task.
  void connect(ImageSource& source, const PinholeCamera& camera, const RayCaster& map, DefectSink& sink,
               Precision precision = Precision::kInt8);

  // Starts a new picture (dropping one in progress). The pixels must stay valid until ready().
  EngineError submit(const ImageView& image, Precision precision = Precision::kInt8);

  void run(exec::Budget& budget) override;

  bool busy() const { return busy_; }
  bool ready() const { return ready_; }
  const BoxFinder& boxes() const { return boxes_; }
  // The defects of the last finished source picture (their image names are cleared once the
  // picture is released).
  std::span<const DefectEntry> defects() const { return {defects_.data(), defect_count_}; }
  std::uint64_t frames() const { return counters_.frames; }
  std::uint64_t refused(ImageError reason) const { return refused_[static_cast<std::size_t>(reason)]; }
  // Why the last refused picture was refused (kOk: none refused, or the engine itself was not ready).
  ImageError lastRefusal() const { return last_refusal_; }
  EngineError lastEngineError() const { return last_engine_error_; }
  const DetectorCounters& counters() const { return counters_; }

 private:
  EngineError start(const ImageView& image, Precision precision);
  void placeDefects();
  void releaseCapture();

  Engine& engine_;
  BoxFinder& boxes_;
  ImageSource* source_ = nullptr;
  const RayCaster* map_ = nullptr;
  DefectSink* sink_ = nullptr;
  PinholeCamera camera_{};
  Precision source_precision_ = Precision::kInt8;
  Capture capture_{};
  bool holding_ = false;  // capture_ came from source_ and is not released yet
  bool busy_ = false;
  bool ready_ = false;
  std::array<DefectEntry, kMaxDefects> defects_{};
  std::size_t defect_count_ = 0;
  DetectorCounters counters_{};
  std::array<std::uint64_t, 16> refused_{};
  ImageError last_refusal_ = ImageError::kOk;
  EngineError last_engine_error_ = EngineError::kOk;
};

}  // namespace gatsbi::vision
