#pragma once
// The crack detector's place in the topology: the semantic map as the detector's ray caster, and
// the scheduler shell of the detector task (anytime: one picture at a time, a row band per slice;
// idle when the detector is off or no camera feeds it).
#include <cmath>
#include <optional>

#include "core/exec/scheduler.hpp"
#include "core/map/semantic_map.hpp"
#include "core/vision/detector_task.hpp"
#include "core/vision/georef.hpp"

namespace gatsbi::firmware {

// Where a ray first enters an occupied voxel of the map (obstacle or infrastructure), walked in
// steps of a tenth of a voxel up to max_range_m; unknown space is passed through.
class MapRayCaster final : public vision::RayCaster {
 public:
  MapRayCaster(const map::SemanticMap& map, double max_range_m) : map_(map), max_range_m_(max_range_m) {}
  std::optional<vision::Hit> cast(const vision::Vec3& o, const vision::Vec3& d) const override {
    const double n = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    if (!(n > 0) || !std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.z)) return std::nullopt;
    const double r = map_.resolutionM(), step = 0.1 * r;
    const Eigen::Vector3d u(d.x / n, d.y / n, d.z / n), p0(o.x, o.y, o.z);
    for (double t = 0.0; t <= max_range_m_; t += step) {
      const Eigen::Vector3d p = p0 + u * t;
      const auto v = map_.indexAt(p);
      if (!v) return std::nullopt;
      const map::Label l = map_.label(*v);
      if (l == map::Label::kObstacle || l == map::Label::kInfraUninspected || l == map::Label::kInfraInspected) {
        vision::Hit h;
        h.position_enu_m = {p.x(), p.y(), p.z()};
        h.voxel = {v->i, v->j, v->k};
        h.face = vision::entryFace(h.position_enu_m, h.voxel, r, {u.x(), u.y(), u.z()});
        return h;
      }
    }
    return std::nullopt;
  }

 private:
  const map::SemanticMap& map_;
  double max_range_m_;
};

class DetectorShell final : public exec::Task {
 public:
  void set(vision::DetectorTask* task) { task_ = task; }
  void run(exec::Budget& budget) override {
    if (task_ != nullptr) task_->run(budget);
  }

 private:
  vision::DetectorTask* task_ = nullptr;
};

}  // namespace gatsbi::firmware
