#include "core/vision/detect.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::vision {

namespace {
constexpr std::uint32_t kNone = 0xFFFFFFFFu;
}

void BoxFinder::configure(std::size_t max_map_px, std::uint32_t min_area_px) {
  parent_.assign(max_map_px, 0);
  labels_.assign(max_map_px, kNone);
  acc_.assign(max_map_px, Acc{});
  min_area_px_ = min_area_px;
  count_ = 0;
  dropped_ = 0;
}

std::uint32_t BoxFinder::findRoot(std::uint32_t a) {
  while (parent_[a] != a) {
    parent_[a] = parent_[parent_[a]];  // path halving keeps the trees flat
    a = parent_[a];
  }
  return a;
}

std::size_t BoxFinder::find(const CrackMap& map) {
  count_ = 0;
  dropped_ = 0;
  const int w = map.mapWidth(), h = map.mapHeight(), d = map.mapDown();
  if (w <= 0 || h <= 0 || d <= 0) return 0;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  if (n > labels_.size()) return 0;
  // Pass 1: provisional labels, union with the already-labelled 8-neighbours (W, NW, N, NE).
  std::uint32_t next = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      labels_[i] = kNone;
      if (!map.crack(x, y)) continue;
      std::uint32_t label = kNone;
      const int nx[4] = {x - 1, x - 1, x, x + 1};
      const int ny[4] = {y, y - 1, y - 1, y - 1};
      for (int k = 0; k < 4; ++k) {
        if (nx[k] < 0 || nx[k] >= w || ny[k] < 0) continue;
        const std::uint32_t l = labels_[static_cast<std::size_t>(ny[k]) * w + nx[k]];
        if (l == kNone) continue;
        if (label == kNone) {
          label = findRoot(l);
        } else {
          const std::uint32_t a = findRoot(l);
          if (a != label) {
            const std::uint32_t lo = std::min(a, label), hi = std::max(a, label);
            parent_[hi] = lo;
            label = lo;
          }
        }
      }
      if (label == kNone) {
        label = next++;
        parent_[label] = label;
      }
      labels_[i] = label;
    }
  }
  // Pass 2: accumulate per root.
  for (std::uint32_t l = 0; l < next; ++l) acc_[l] = Acc{w, h, -1, -1, 0, 0.0, 0.0, -1e30f};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::uint32_t l0 = labels_[static_cast<std::size_t>(y) * w + x];
      if (l0 == kNone) continue;
      Acc& a = acc_[findRoot(l0)];
      a.x0 = std::min(a.x0, x);
      a.y0 = std::min(a.y0, y);
      a.x1 = std::max(a.x1, x);
      a.y1 = std::max(a.y1, y);
      ++a.n;
      a.sx += x;
      a.sy += y;
      a.max_logit = std::max(a.max_logit, map.logit(x, y));
    }
  }
  // Keep the largest components, in order of area.
  for (std::uint32_t l = 0; l < next; ++l) {
    const Acc& a = acc_[l];
    if (a.n == 0 || parent_[l] != l) continue;
    Detection det;
    det.box_px = BoxPx{a.x0 * d, a.y0 * d, (a.x1 + 1) * d, (a.y1 + 1) * d};
    det.area_px = a.n * static_cast<std::uint32_t>(d * d);
    if (det.area_px < min_area_px_) continue;
    det.confidence = 1.0f / (1.0f + std::exp(-a.max_logit));
    det.centroid_x_px = static_cast<float>((a.sx / a.n + 0.5) * d);
    det.centroid_y_px = static_cast<float>((a.sy / a.n + 0.5) * d);
    if (count_ < kMaxDetections) {
      detections_[count_++] = det;
    } else {
      ++dropped_;
      // Replace the smallest kept one if this is larger.
      auto smallest = std::min_element(detections_.begin(), detections_.end(),
                                       [](const Detection& p, const Detection& q) { return p.area_px < q.area_px; });
      if (smallest->area_px < det.area_px) *smallest = det;
    }
  }
  std::sort(detections_.begin(), detections_.begin() + static_cast<std::ptrdiff_t>(count_),
            [](const Detection& p, const Detection& q) { return p.area_px > q.area_px; });
  return count_;
}

}  // namespace gatsbi::vision
