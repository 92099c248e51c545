#pragma once
// Crack map → boxes: 8-connected components of the thresholded output map, each reported as a
// Detection in full-resolution image pixels. Fixed capacity; label memory is reserved by
// configure() for the largest map, find() never allocates. Components beyond the capacity are
// counted in dropped(), not stored.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/vision/engine.hpp"

namespace gatsbi::vision {

struct BoxPx {
  std::int32_t x_min = 0;  // inclusive, full-resolution pixels
  std::int32_t y_min = 0;
  std::int32_t x_max = 0;  // exclusive
  std::int32_t y_max = 0;
  std::int32_t width() const { return x_max - x_min; }
  std::int32_t height() const { return y_max - y_min; }
};

struct Detection {
  BoxPx box_px;
  float confidence = 0.0f;   // the largest crack probability in the component
  std::uint32_t area_px = 0; // full-resolution pixels covered by the component
  float centroid_x_px = 0.0f;  // mean position of the component, full-resolution pixels
  float centroid_y_px = 0.0f;
};

class BoxFinder {
 public:
  static constexpr std::size_t kMaxDetections = 64;

  // max_map_px: the largest output map (width × height of the engine's output).
  void configure(std::size_t max_map_px, std::uint32_t min_area_px = 16);

  // Reads a finished map's decisions. Returns the number of detections (largest area first).
  std::size_t find(const CrackMap& map);
  const std::array<Detection, kMaxDetections>& detections() const { return detections_; }
  std::size_t count() const { return count_; }
  std::size_t dropped() const { return dropped_; }

 private:
  std::uint32_t findRoot(std::uint32_t a);
  std::vector<std::uint32_t> parent_;
  std::vector<std::uint32_t> labels_;
  struct Acc {
    std::int32_t x0, y0, x1, y1;
    std::uint32_t n;
    double sx, sy;
    float max_logit;
  };
  std::vector<Acc> acc_;
  std::uint32_t min_area_px_ = 16;
  std::array<Detection, kMaxDetections> detections_{};
  std::size_t count_ = 0;
  std::size_t dropped_ = 0;
};

}  // namespace gatsbi::vision
