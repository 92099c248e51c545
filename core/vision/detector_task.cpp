#include "core/vision/detector_task.hpp"

namespace gatsbi::vision {

void DefectLogger::onPicture(const Capture& capture, std::span<const DefectEntry> defects) {
  for (const DefectEntry& e : defects) {
    const CropName crop = cropFileName(e.capture_index, e.index);
    if (writer_.write(capture.t_us, toLogRecord(e, name_crops_ ? crop.view() : std::string_view{}))) {
      ++logged_;
    } else {
      ++dropped_;
    }
  }
  if (next_ != nullptr) next_->onPicture(capture, defects);
}

void DetectorTask::connect(ImageSource& source, const PinholeCamera& camera, const RayCaster& map,
                           DefectSink& sink, Precision precision) {
  source_ = &source;
  camera_ = camera;
  map_ = &map;
  sink_ = &sink;
  source_precision_ = precision;
}

EngineError DetectorTask::start(const ImageView& image, Precision precision) {
  ready_ = false;
  busy_ = false;
  const EngineError e = engine_.begin(image, precision);
  if (e != EngineError::kOk) {
    ++counters_.refused;
    ++refused_[static_cast<std::size_t>(engine_.imageError())];
    last_refusal_ = engine_.imageError();
    last_engine_error_ = e;
    return e;
  }
  busy_ = true;
  return e;
}

void DetectorTask::releaseCapture() {
  if (!holding_) return;
  holding_ = false;
  source_->release(capture_);
  capture_ = Capture{};
  for (std::size_t i = 0; i < defect_count_; ++i) defects_[i].image = {};
}

EngineError DetectorTask::submit(const ImageView& image, Precision precision) {
  if (holding_) {
    ++counters_.abandoned;
    releaseCapture();
  }
  return start(image, precision);
}

void DetectorTask::placeDefects() {
  defect_count_ = 0;
  const auto cast = [this](const Vec3& origin, const Vec3& dir) { return map_->cast(origin, dir); };
  for (std::size_t i = 0; i < boxes_.count() && defect_count_ < kMaxDefects; ++i) {
    const std::optional<DefectRecord> rec = georeference(boxes_.detections()[i], camera_, capture_.pose, cast);
    if (!rec) {
      ++counters_.unplaced;
      continue;
    }
    DefectEntry& e = defects_[defect_count_];
    e.capture_index = capture_.capture_index;
    e.index = static_cast<std::uint32_t>(defect_count_);
    e.image = capture_.image_name;
    e.defect = *rec;
    ++defect_count_;
  }
  counters_.defects += defect_count_;
}

void DetectorTask::run(exec::Budget& budget) {
  // At most one new picture per call: the camera is far slower than the frame rate.
  if (!busy_ && source_ != nullptr && !budget.exhausted()) {
    Capture next;
    if (source_->next(next)) {
      if (start(next.image, source_precision_) != EngineError::kOk) {
        source_->release(next);
        return;
      }
      capture_ = next;
      holding_ = true;
    }
  }
  if (!busy_ || !engine_.step(budget)) return;
  boxes_.find(engine_);
  busy_ = false;
  ready_ = true;
  ++counters_.frames;
  counters_.detections += boxes_.count();
  counters_.boxes_dropped += boxes_.dropped();
  if (!holding_) return;
  // Bounded: at most kMaxDefects ray casts.
  placeDefects();
  sink_->onPicture(capture_, defects());
  releaseCapture();
}

}  // namespace gatsbi::vision
