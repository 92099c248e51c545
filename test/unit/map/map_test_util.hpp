#pragma once
// Small synthetic scenes for the map tests: axis-aligned boxes and a ground plane, ray-cast from a
// sensor origin with a seeded generator.
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "core/map/semantic_map.hpp"

namespace gatsbi::map::test {

struct SceneBox {
  Eigen::Vector3d lo, hi;
  bool infrastructure;
};

struct TestScan {
  Eigen::Vector3d origin;
  std::vector<Eigen::Vector3f> points;
  std::vector<PointClass> classes;
  ScanInput input() const { return ScanInput{origin, points, classes}; }
};

inline double castRay(const std::vector<SceneBox>& scene, bool ground, const Eigen::Vector3d& o, const Eigen::Vector3d& d, bool& infra) {
  double best = std::numeric_limits<double>::infinity();
  infra = false;
  if (ground && d.z() < 0) {
    const double t = -o.z() / d.z();
    if (t > 0) best = t;
  }
  for (const SceneBox& b : scene) {
    double t0 = 0, t1 = best;
    bool hit = true;
    for (int a = 0; a < 3 && hit; ++a) {
      if (std::fabs(d[a]) < 1e-12) {
        hit = o[a] >= b.lo[a] && o[a] <= b.hi[a];
        continue;
      }
      double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      hit = t0 <= t1;
    }
    if (hit && t0 > 0 && t0 < best) {
      best = t0;
      infra = b.infrastructure;
    }
  }
  return best;
}

// rays random directions (uniform on the sphere); misses return a point at no_return_m.
inline TestScan randomScan(const std::vector<SceneBox>& scene, bool ground, const Eigen::Vector3d& origin, int rays, double no_return_m,
                           std::mt19937& rng) {
  TestScan s;
  s.origin = origin;
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int r = 0; r < rays; ++r) {
    Eigen::Vector3d d(n01(rng), n01(rng), n01(rng));
    if (d.norm() < 1e-9) continue;
    d.normalize();
    bool infra = false;
    double t = castRay(scene, ground, origin, d, infra);
    const bool hit = std::isfinite(t);
    if (!hit) t = no_return_m;
    s.points.emplace_back((origin + t * d).cast<float>());
    s.classes.push_back(!hit ? PointClass::kUnknown : (infra ? PointClass::kInfrastructure : PointClass::kObstacle));
  }
  return s;
}

inline bool occupiedLabel(Label l) { return l == Label::kObstacle || l == Label::kInfraUninspected || l == Label::kInfraInspected; }

}  // namespace gatsbi::map::test
