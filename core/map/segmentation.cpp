#include "core/map/segmentation.hpp"

#include <cmath>

namespace gatsbi::map {

Segmenter::Segmenter(const SegmentationConfig& config)
    : use_point_classes_(config.use_point_classes),
      ground_height_m_(std::isnan(config.ground_height_m) ? -std::numeric_limits<double>::infinity() : config.ground_height_m),
      ground_mode_(config.ground_mode) {
  for (const GeofencePrism& in : config.infrastructure_prisms) {
    const std::size_t n = in.polygon_xy_m.size();
    bool ok = prism_count_ < kMaxPrisms && n >= 3 && n <= kMaxPolygonVertices && std::isfinite(in.z_min_m) &&
              std::isfinite(in.z_max_m) && in.z_min_m <= in.z_max_m;
    for (std::size_t i = 0; ok && i < n; ++i) ok = in.polygon_xy_m[i].allFinite();
    if (!ok) {
      ++rejected_prisms_;
      continue;
    }
    Prism& p = prisms_[prism_count_++];
    p.n = n;
    p.lo = p.hi = in.polygon_xy_m[0];
    for (std::size_t i = 0; i < n; ++i) {
      p.v[i] = in.polygon_xy_m[i];
      p.lo = p.lo.cwiseMin(p.v[i]);
      p.hi = p.hi.cwiseMax(p.v[i]);
    }
    p.z_min_m = in.z_min_m;
    p.z_max_m = in.z_max_m;
  }
}

bool Segmenter::insidePolygon(const Prism& prism, double x, double y) {
  // Even-odd crossing test; points exactly on an edge may fall either way.
  bool inside = false;
  for (std::size_t i = 0, j = prism.n - 1; i < prism.n; j = i++) {
    const Eigen::Vector2d& a = prism.v[i];
    const Eigen::Vector2d& b = prism.v[j];
    if ((a.y() > y) != (b.y() > y)) {
      const double x_cross = a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (x < x_cross) inside = !inside;
    }
  }
  return inside;
}

bool Segmenter::insideAnyPrism(const Eigen::Vector3d& p) const {
  for (std::size_t k = 0; k < prism_count_; ++k) {
    const Prism& prism = prisms_[k];
    if (p.z() < prism.z_min_m || p.z() > prism.z_max_m) continue;
    if (p.x() < prism.lo.x() || p.x() > prism.hi.x() || p.y() < prism.lo.y() || p.y() > prism.hi.y()) continue;
    if (insidePolygon(prism, p.x(), p.y())) return true;
  }
  return false;
}

PointRole Segmenter::classify(const Eigen::Vector3d& p, PointClass source) const {
  if (p.z() < ground_height_m_) return ground_mode_ == GroundMode::kDrop ? PointRole::kGroundDropped : PointRole::kObstacle;
  if (use_point_classes_) {
    if (source == PointClass::kInfrastructure) return PointRole::kInfrastructure;
    if (source == PointClass::kObstacle) return PointRole::kObstacle;
  }
  return insideAnyPrism(p) ? PointRole::kInfrastructure : PointRole::kObstacle;
}

}  // namespace gatsbi::map
