#include "core/motion/collision_checker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gatsbi::motion {

const char* toString(CheckerStatus s) {
  switch (s) {
    case CheckerStatus::kOk: return "ok";
    case CheckerStatus::kNotPrepared: return "collision checker not prepared";
    case CheckerStatus::kInvalidBounds: return "invalid planning bounds";
    case CheckerStatus::kInvalidResolution: return "invalid map resolution";
    case CheckerStatus::kInvalidVehicle: return "invalid vehicle radius or margin";
    case CheckerStatus::kRegionTooLarge: return "planning region needs more voxels than max_cells";
    case CheckerStatus::kResolutionTooFine: return "collision radius spans too many voxels";
    case CheckerStatus::kAllocationFailed: return "out of memory building the collision model";
  }
  return "unknown";
}

const char* toString(PointClass c) {
  switch (c) {
    case PointClass::kFree: return "free";
    case PointClass::kOccupied: return "occupied";
    case PointClass::kUnknown: return "unknown";
    case PointClass::kTooClose: return "within the safety radius of an obstacle or unknown space";
    case PointClass::kOutsideBounds: return "outside the planning bounds";
    case PointClass::kInvalid: return "invalid point or no map";
  }
  return "unknown";
}

double segmentBoxDistanceSq(const Vec3& p0, const Vec3& p1, const Vec3& lo, const Vec3& hi) {
  const double a[3] = {p0.x, p0.y, p0.z};
  const double e[3] = {p1.x - p0.x, p1.y - p0.y, p1.z - p0.z};
  const double l[3] = {lo.x, lo.y, lo.z};
  const double h[3] = {hi.x, hi.y, hi.z};
  // Breakpoints where an axis enters or leaves the slab [lo, hi]: at most six.
  double s[8];
  int n = 0;
  s[n++] = 0.0;
  for (int ax = 0; ax < 3; ++ax) {
    if (e[ax] == 0.0) continue;
    const double t0 = (l[ax] - a[ax]) / e[ax];
    const double t1 = (h[ax] - a[ax]) / e[ax];
    if (t0 > 0.0 && t0 < 1.0) s[n++] = t0;
    if (t1 > 0.0 && t1 < 1.0) s[n++] = t1;
  }
  s[n++] = 1.0;
  for (int p = 2; p < n - 1; ++p) {  // insertion sort of the (at most six) breakpoints
    const double v = s[p];
    int q = p;
    while (q > 1 && s[q - 1] > v) {
      s[q] = s[q - 1];
      --q;
    }
    s[q] = v;
  }
  double best = std::numeric_limits<double>::infinity();
  for (int iv = 0; iv + 1 < n; ++iv) {
    const double u = s[iv], v = s[iv + 1];
    const double mid = 0.5 * (u + v);
    // On this interval every axis is below, inside or above its slab: f(s) = A s^2 + B s + C.
    double A = 0.0, B = 0.0, C = 0.0;
    for (int ax = 0; ax < 3; ++ax) {
      const double x = a[ax] + mid * e[ax];
      double bound;
      if (x < l[ax]) {
        bound = l[ax];
      } else if (x > h[ax]) {
        bound = h[ax];
      } else {
        continue;
      }
      const double c = a[ax] - bound;
      A += e[ax] * e[ax];
      B += 2.0 * e[ax] * c;
      C += c * c;
    }
    double t = u;
    if (A > 0.0) t = std::clamp(-B / (2.0 * A), u, v);
    const double f = std::max(0.0, (A * t + B) * t + C);
    best = std::min(best, f);
    if (best == 0.0) break;
  }
  return best;
}

CollisionChecker::CollisionChecker(const CheckerConfig& config)
    : config_(config),
      cells_(static_cast<std::size_t>(std::max<std::int64_t>(config.max_cells, 1)), 0),
      clearance_(static_cast<std::size_t>(std::max<std::int64_t>(config.max_cells, 1)), 0) {}

CheckerStatus CollisionChecker::prepare(const OccupancyView& view, const Aabb& bounds_m) {
  prepared_ = false;
  blocked_voxels_ = 0;
  near_voxels_ = 0;
  reached_voxels_ = 0;
  if (!bounds_m.valid()) return CheckerStatus::kInvalidBounds;
  const double r = view.resolutionM();
  if (!std::isfinite(r) || r <= 0.0) return CheckerStatus::kInvalidResolution;
  const VehicleShape& v = config_.vehicle;
  if (!std::isfinite(v.radius_m) || !std::isfinite(v.margin_m) || v.radius_m < 0.0 || v.margin_m < 0.0 || !(v.reach_margin_m >= 0.0)) {
    return CheckerStatus::kInvalidVehicle;
  }
  const double reach = (v.collisionRadiusM() + kNumericPadM) / r;  // in voxels
  if (reach >= 7.0) return CheckerStatus::kResolutionTooFine;
  // A blocked box within R of a point in voxel v is at most m voxels away along every axis.
  const std::int32_t m = static_cast<std::int32_t>(std::floor(reach)) + 1;
  const std::int32_t pad = m + 1;
  const VoxelKey lo = voxelKeyOf(bounds_m.min_m, r);
  const VoxelKey hi = voxelKeyOf(bounds_m.max_m, r);
  const std::int64_t nx = static_cast<std::int64_t>(hi.i) - lo.i + 1 + 2 * pad;
  const std::int64_t ny = static_cast<std::int64_t>(hi.j) - lo.j + 1 + 2 * pad;
  const std::int64_t nz = static_cast<std::int64_t>(hi.k) - lo.k + 1 + 2 * pad;
  if (nx <= 0 || ny <= 0 || nz <= 0 || nx * ny * nz > config_.max_cells) return CheckerStatus::kRegionTooLarge;

  resolution_m_ = r;
  inv_resolution_ = 1.0 / r;
  reach_cells_ = reach;
  reach_cells_sq_ = reach * reach;
  const double reached = (v.reachRadiusM() + kNumericPadM) / r;
  reached_cells_sq_ = reached * reached;
  bounds_ = bounds_m;
  pad_ = pad;
  nx_ = static_cast<std::int32_t>(nx);
  ny_ = static_cast<std::int32_t>(ny);
  nz_ = static_cast<std::int32_t>(nz);
  origin_key_ = {lo.i - pad, lo.j - pad, lo.k - pad};
  origin_m_ = voxelMin(origin_key_, r);
  lo_[0] = pad, lo_[1] = pad, lo_[2] = pad;
  hi_[0] = nx_ - pad - 1, hi_[1] = ny_ - pad - 1, hi_[2] = nz_ - pad - 1;

  // Neighbour table: voxels whose box can come within R of some point of the centre voxel.
  offset_count_ = 0;
  for (std::int32_t dz = -m; dz <= m; ++dz)
    for (std::int32_t dy = -m; dy <= m; ++dy)
      for (std::int32_t dx = -m; dx <= m; ++dx) {
        const auto gap = [](std::int32_t d) { return std::max(0, std::abs(d) - 1); };
        const double bb = static_cast<double>(gap(dx) * gap(dx) + gap(dy) * gap(dy) + gap(dz) * gap(dz));
        if (bb > reach_cells_sq_) continue;
        if (offset_count_ >= kMaxOffsets) return CheckerStatus::kResolutionTooFine;
        Offset& o = offsets_[static_cast<std::size_t>(offset_count_++)];
        o.dx = static_cast<std::int8_t>(dx), o.dy = static_cast<std::int8_t>(dy), o.dz = static_cast<std::int8_t>(dz);
        o.linear = dx + static_cast<std::int64_t>(nx_) * (dy + static_cast<std::int64_t>(ny_) * dz);
      }
  // Nearest first: a collision, if any, is found sooner.
  const auto centreGap = [](const Offset& o) {
    const auto g = [](int d) { return std::max(0.0, std::abs(d) - 0.5); };
    return g(o.dx) * g(o.dx) + g(o.dy) * g(o.dy) + g(o.dz) * g(o.dz);
  };
  std::sort(offsets_.begin(), offsets_.begin() + offset_count_,
            [&](const Offset& a, const Offset& b) { return centreGap(a) < centreGap(b); });

  // Copy the states, a run of a row at a time; every free voxel starts safe.
  constexpr std::int32_t kRun = 64;
  Occupancy run[kRun];
  for (std::int32_t k = 0; k < nz_; ++k)
    for (std::int32_t j = 0; j < ny_; ++j)
      for (std::int32_t i0 = 0; i0 < nx_; i0 += kRun) {
        const std::int32_t n = std::min(kRun, nx_ - i0);
        view.atRun({origin_key_.i + i0, origin_key_.j + j, origin_key_.k + k}, n, run);
        for (std::int32_t d = 0; d < n; ++d) {
          const std::int32_t i = i0 + d;
          const std::uint8_t s = static_cast<std::uint8_t>(run[d]) & kStateMask;
          cells_[linear(i, j, k)] = s == 0 ? kSafeBit : s;
          clearance_[linear(i, j, k)] = 0;
          if (s != 0) ++blocked_voxels_;
        }
      }

  // Surfaces reaching on: a free voxel across a face that an occupied voxel's surface crosses is
  // blocked (the map has not hit the surface in it yet). Marked voxels are not asked again.
  static constexpr int kStep[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (std::int32_t k = 0; k < nz_; ++k)
    for (std::int32_t j = 0; j < ny_; ++j)
      for (std::int32_t i = 0; i < nx_; ++i) {
        if (cells_[linear(i, j, k)] != static_cast<std::uint8_t>(Occupancy::kOccupied)) continue;
        const std::uint8_t faces = view.surfaceFaces({origin_key_.i + i, origin_key_.j + j, origin_key_.k + k});
        if (faces == 0) continue;
        for (int f = 0; f < 6; ++f) {
          if (!(faces & (1u << f))) continue;
          const std::int32_t a = i + kStep[f][0], b = j + kStep[f][1], c = k + kStep[f][2];
          if (a < 0 || a >= nx_ || b < 0 || b >= ny_ || c < 0 || c >= nz_) continue;
          std::uint8_t& cell = cells_[linear(a, b, c)];
          if ((cell & kStateMask) != 0) continue;
          cell = static_cast<std::uint8_t>(Occupancy::kOccupied) | kReachedBit;
          ++blocked_voxels_;
          ++reached_voxels_;
        }
      }

  // Dilate: a blocked voxel takes away "safe" from every voxel within R of its box. Only blocked
  // voxels with a free face neighbour need to (the nearest blocked box of a free voxel always
  // has one).
  for (std::int32_t k = 0; k < nz_; ++k)
    for (std::int32_t j = 0; j < ny_; ++j)
      for (std::int32_t i = 0; i < nx_; ++i) {
        const std::size_t idx = linear(i, j, k);
        if ((cells_[idx] & kStateMask) == 0) continue;
        const auto freeAt = [&](std::int32_t a, std::int32_t b, std::int32_t c) {
          return a >= 0 && a < nx_ && b >= 0 && b < ny_ && c >= 0 && c < nz_ && (cells_[linear(a, b, c)] & kStateMask) == 0;
        };
        if (!freeAt(i - 1, j, k) && !freeAt(i + 1, j, k) && !freeAt(i, j - 1, k) && !freeAt(i, j + 1, k) &&
            !freeAt(i, j, k - 1) && !freeAt(i, j, k + 1)) {
          continue;
        }
        const bool interior = i >= m && i < nx_ - m && j >= m && j < ny_ - m && k >= m && k < nz_ - m;
        for (std::int32_t o = 0; o < offset_count_; ++o) {
          const Offset& off = offsets_[static_cast<std::size_t>(o)];
          if (interior) {
            cells_[static_cast<std::size_t>(static_cast<std::int64_t>(idx) + off.linear)] &= static_cast<std::uint8_t>(~kSafeBit);
          } else {
            const std::int32_t a = i + off.dx, b = j + off.dy, c = k + off.dz;
            if (a >= 0 && a < nx_ && b >= 0 && b < ny_ && c >= 0 && c < nz_) cells_[linear(a, b, c)] &= static_cast<std::uint8_t>(~kSafeBit);
          }
        }
      }

  // Centre clearance of the non-safe free voxels inside the bounds (a cheap early accept).
  for (std::int32_t k = lo_[2]; k <= hi_[2]; ++k)
    for (std::int32_t j = lo_[1]; j <= hi_[1]; ++j)
      for (std::int32_t i = lo_[0]; i <= hi_[0]; ++i) {
        const std::size_t idx = linear(i, j, k);
        if (cells_[idx] != 0) continue;  // blocked, or free and safe
        ++near_voxels_;
        double best = std::numeric_limits<double>::infinity();
        for (std::int32_t o = 0; o < offset_count_; ++o) {
          const Offset& off = offsets_[static_cast<std::size_t>(o)];
          if ((cells_[static_cast<std::size_t>(static_cast<std::int64_t>(idx) + off.linear)] & kStateMask) == 0) continue;
          const auto g = [](int d) { return std::max(0.0, std::abs(d) - 0.5); };
          best = std::min(best, g(off.dx) * g(off.dx) + g(off.dy) * g(off.dy) + g(off.dz) * g(off.dz));
        }
        const double q = std::floor(std::sqrt(best) * kClearanceSteps);
        clearance_[idx] = static_cast<std::uint8_t>(std::clamp(q, 0.0, 255.0));
      }
  prepared_ = true;
  return CheckerStatus::kOk;
}

void CollisionChecker::localCell(const Vec3& u, std::int32_t& i, std::int32_t& j, std::int32_t& k) const {
  i = std::clamp(static_cast<std::int32_t>(std::floor(u.x)), lo_[0], hi_[0]);
  j = std::clamp(static_cast<std::int32_t>(std::floor(u.y)), lo_[1], hi_[1]);
  k = std::clamp(static_cast<std::int32_t>(std::floor(u.z)), lo_[2], hi_[2]);
}

PointClass CollisionChecker::classify(const Vec3& p_m) const {
  ++counters_.point_checks;
  if (!prepared_ || !isFinite(p_m)) return PointClass::kInvalid;
  if (!bounds_.contains(p_m)) return PointClass::kOutsideBounds;
  const Vec3 u = (p_m - origin_m_) * inv_resolution_;
  std::int32_t i, j, k;
  localCell(u, i, j, k);
  const std::size_t idx = linear(i, j, k);
  const std::uint8_t c = cells_[idx];
  if (c & kSafeBit) return PointClass::kFree;
  if ((c & kStateMask) == static_cast<std::uint8_t>(Occupancy::kOccupied)) return PointClass::kOccupied;
  if ((c & kStateMask) == static_cast<std::uint8_t>(Occupancy::kUnknown)) return PointClass::kUnknown;
  return nearVoxelFree(idx, i, j, k, u, u) ? PointClass::kFree : PointClass::kTooClose;
}

bool CollisionChecker::nearVoxelFree(std::size_t idx, std::int32_t i, std::int32_t j, std::int32_t k,
                                     const Vec3& p0, const Vec3& p1) const {
  ++counters_.exact_voxels;
  // Early accept: the clearance of the voxel centre minus how far the piece strays from it.
  const std::uint8_t q = clearance_[idx];
  if (q > 0) {
    const Vec3 c{i + 0.5, j + 0.5, k + 0.5};
    const double stray = std::sqrt(std::max(squaredDistance(p0, c), squaredDistance(p1, c)));
    if (static_cast<double>(q) / kClearanceSteps - stray > reach_cells_) return true;
  }
  const Vec3 smin{std::min(p0.x, p1.x), std::min(p0.y, p1.y), std::min(p0.z, p1.z)};
  const Vec3 smax{std::max(p0.x, p1.x), std::max(p0.y, p1.y), std::max(p0.z, p1.z)};
  for (std::int32_t o = 0; o < offset_count_; ++o) {
    const Offset& off = offsets_[static_cast<std::size_t>(o)];
    if ((cells_[static_cast<std::size_t>(static_cast<std::int64_t>(idx) + off.linear)] & kStateMask) == 0) continue;
    const Vec3 lo{static_cast<double>(i + off.dx), static_cast<double>(j + off.dy), static_cast<double>(k + off.dz)};
    const Vec3 hi{lo.x + 1.0, lo.y + 1.0, lo.z + 1.0};
    // Cheap reject on the bounding boxes first.
    const double gx = std::max({0.0, lo.x - smax.x, smin.x - hi.x});
    const double gy = std::max({0.0, lo.y - smax.y, smin.y - hi.y});
    const double gz = std::max({0.0, lo.z - smax.z, smin.z - hi.z});
    // A reached voxel (a surface may run into it) is kept at the reach radius.
    const double limit = (cells_[static_cast<std::size_t>(static_cast<std::int64_t>(idx) + off.linear)] & kReachedBit) ? reached_cells_sq_ : reach_cells_sq_;
    if (gx * gx + gy * gy + gz * gz > limit) continue;
    ++counters_.box_tests;
    if (segmentBoxDistanceSq(p0, p1, lo, hi) <= limit) return false;
  }
  return true;
}

bool CollisionChecker::segmentFree(const Vec3& a_m, const Vec3& b_m) const {
  ++counters_.segment_checks;
  if (!prepared_ || !isFinite(a_m) || !isFinite(b_m) || !bounds_.contains(a_m) || !bounds_.contains(b_m)) return false;
  // Work in grid-local voxel units.
  const Vec3 a = (a_m - origin_m_) * inv_resolution_;
  const Vec3 b = (b_m - origin_m_) * inv_resolution_;
  const Vec3 d = b - a;
  std::int32_t c[3], e[3];
  localCell(a, c[0], c[1], c[2]);
  localCell(b, e[0], e[1], e[2]);
  const double pa[3] = {a.x, a.y, a.z};
  const double pd[3] = {d.x, d.y, d.z};
  const std::int64_t stride[3] = {1, nx_, static_cast<std::int64_t>(nx_) * ny_};
  std::int32_t step[3], left[3];
  double t_max[3], t_delta[3];
  for (int ax = 0; ax < 3; ++ax) {
    left[ax] = std::abs(e[ax] - c[ax]);
    step[ax] = e[ax] > c[ax] ? 1 : -1;
    if (left[ax] == 0 || pd[ax] == 0.0) {
      t_max[ax] = std::numeric_limits<double>::infinity();
      t_delta[ax] = 0.0;
    } else {
      const double boundary = step[ax] > 0 ? c[ax] + 1.0 : static_cast<double>(c[ax]);
      t_max[ax] = std::max(0.0, (boundary - pa[ax]) / pd[ax]);
      t_delta[ax] = std::abs(1.0 / pd[ax]);
    }
  }
  std::int64_t idx = static_cast<std::int64_t>(linear(c[0], c[1], c[2]));
  double t_in = 0.0;
  // Exactly |di| + |dj| + |dk| steps: the walk always ends in b's voxel, whatever the rounding.
  for (;;) {
    ++counters_.voxels_visited;
    const bool last = left[0] + left[1] + left[2] == 0;
    int ax = 0;
    if (!last) {
      ax = -1;
      for (int q = 0; q < 3; ++q) {
        if (left[q] > 0 && (ax < 0 || t_max[q] < t_max[ax])) ax = q;
      }
    }
    const double t_out = last ? 1.0 : std::clamp(t_max[ax], t_in, 1.0);
    const std::uint8_t cell = cells_[static_cast<std::size_t>(idx)];
    if (!(cell & kSafeBit)) {
      if (cell & kStateMask) return false;
      // The piece of the segment inside this voxel, widened a little against rounding.
      const double s0 = std::max(0.0, t_in - 1e-9), s1 = std::min(1.0, t_out + 1e-9);
      if (!nearVoxelFree(static_cast<std::size_t>(idx), c[0], c[1], c[2], a + d * s0, a + d * s1)) return false;
    }
    if (last) break;
    c[ax] += step[ax];
    idx += step[ax] * stride[ax];
    --left[ax];
    t_in = t_out;
    t_max[ax] = left[ax] > 0 ? t_max[ax] + t_delta[ax] : std::numeric_limits<double>::infinity();
  }
  ++counters_.segments_free;
  return true;
}

}  // namespace gatsbi::motion
