#include "tools/sitl/world/voxels.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/inspect/view.hpp"

namespace gatsbi::sitl {
namespace {

// Separating-axis triangle/box test (Akenine-Möller), box centred at the origin, half size h.
bool triangleBoxOverlap(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& h) {
  const Vec3 v[3] = {a, b, c};
  // Box axes.
  for (int ax = 0; ax < 3; ++ax) {
    const double mn = std::min({a[ax], b[ax], c[ax]}), mx = std::max({a[ax], b[ax], c[ax]});
    if (mn > h[ax] || mx < -h[ax]) return false;
  }
  // Triangle plane.
  const Vec3 e[3] = {b - a, c - b, a - c};
  const Vec3 n = e[0].cross(e[1]);
  const double r_plane = h.x() * std::abs(n.x()) + h.y() * std::abs(n.y()) + h.z() * std::abs(n.z());
  if (std::abs(n.dot(a)) > r_plane) return false;
  // Edge × box axis.
  for (int i = 0; i < 3; ++i) {
    for (int ax = 0; ax < 3; ++ax) {
      Vec3 unit = Vec3::Zero();
      unit[ax] = 1.0;
      const Vec3 axis = e[i].cross(unit);
      if (axis.squaredNorm() < 1e-30) continue;
      const double p0 = axis.dot(v[0]), p1 = axis.dot(v[1]), p2 = axis.dot(v[2]);
      const double r = h.x() * std::abs(axis.x()) + h.y() * std::abs(axis.y()) + h.z() * std::abs(axis.z());
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r) return false;
    }
  }
  return true;
}

std::int32_t floorKey(double x, double r) { return static_cast<std::int32_t>(std::floor(x / r)); }

}  // namespace

const char* toString(VoxelState s) {
  switch (s) {
    case VoxelState::kFree: return "free";
    case VoxelState::kInfrastructure: return "infrastructure";
    case VoxelState::kObstacle: return "obstacle";
    case VoxelState::kEnclosed: return "enclosed";
  }
  return "?";
}

const char* faceName(FaceDir d) {
  static constexpr const char* kNames[kFaceDirCount] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  return kNames[static_cast<std::size_t>(d) % kFaceDirCount];
}

Vec3 faceNormal(FaceDir d) {
  const int axis = static_cast<int>(d) / 2;
  Vec3 n = Vec3::Zero();
  n[axis] = (static_cast<int>(d) % 2 == 0) ? 1.0 : -1.0;
  return n;
}

VoxelKey neighbour(const VoxelKey& v, FaceDir d) {
  VoxelKey n = v;
  const int s = (static_cast<int>(d) % 2 == 0) ? 1 : -1;
  switch (static_cast<int>(d) / 2) {
    case 0: n.i += s; break;
    case 1: n.j += s; break;
    default: n.k += s; break;
  }
  return n;
}

Result<VoxelGrid> VoxelGrid::build(const World& world, const VoxeliseOptions& options) {
  if (!(options.resolution_m > 0.0) || !std::isfinite(options.resolution_m))
    return Result<VoxelGrid>::failure("voxel resolution must be positive");
  if (world.triangles().empty()) return Result<VoxelGrid>::failure("world is empty");
  VoxelGrid g;
  const double r = options.resolution_m;
  g.r_ = r;
  Aabb focus = world.infrastructureAabb().empty() ? world.aabb() : world.infrastructureAabb();
  Vec3 lo = focus.min_enu_m - Vec3::Constant(options.margin_m);
  Vec3 hi = focus.max_enu_m + Vec3::Constant(options.margin_m);
  lo = lo.cwiseMax(world.aabb().min_enu_m - Vec3::Constant(r));
  hi = hi.cwiseMin(world.aabb().max_enu_m + Vec3::Constant(r));
  g.lo_ = {floorKey(lo.x(), r), floorKey(lo.y(), r), floorKey(lo.z(), r)};
  g.hi_ = {floorKey(hi.x(), r), floorKey(hi.y(), r), floorKey(hi.z(), r)};
  g.nx_ = static_cast<std::size_t>(g.hi_.i - g.lo_.i + 1);
  g.ny_ = static_cast<std::size_t>(g.hi_.j - g.lo_.j + 1);
  g.nz_ = static_cast<std::size_t>(g.hi_.k - g.lo_.k + 1);
  const double cells = static_cast<double>(g.nx_) * static_cast<double>(g.ny_) * static_cast<double>(g.nz_);
  if (cells > static_cast<double>(options.max_cells))
    return Result<VoxelGrid>::failure("voxel grid would need " + std::to_string(static_cast<std::uint64_t>(cells)) +
                                      " cells (limit " + std::to_string(options.max_cells) +
                                      "): use a coarser resolution or a smaller margin");
  g.cells_.assign(g.nx_ * g.ny_ * g.nz_, static_cast<std::uint8_t>(VoxelState::kFree));

  // Half-open boxes: the box is tested shifted down by a hair, so a surface exactly on k·r belongs
  // to layer k only (as floor(z / r) would put a point there).
  const double shift = r * 1e-7;
  const Vec3 half = Vec3::Constant(0.5 * r);
  for (const Triangle& t : world.triangles()) {
    Aabb tb;
    tb.extend(t.a_enu_m);
    tb.extend(t.b_enu_m);
    tb.extend(t.c_enu_m);
    const VoxelKey k0{std::max(g.lo_.i, floorKey(tb.min_enu_m.x() + shift, r)),
                      std::max(g.lo_.j, floorKey(tb.min_enu_m.y() + shift, r)),
                      std::max(g.lo_.k, floorKey(tb.min_enu_m.z() + shift, r))};
    const VoxelKey k1{std::min(g.hi_.i, floorKey(tb.max_enu_m.x() + shift, r)),
                      std::min(g.hi_.j, floorKey(tb.max_enu_m.y() + shift, r)),
                      std::min(g.hi_.k, floorKey(tb.max_enu_m.z() + shift, r))};
    const auto value = static_cast<std::uint8_t>(t.tag == SurfaceTag::kInfrastructure ? VoxelState::kInfrastructure
                                                                                        : VoxelState::kObstacle);
    for (std::int32_t k = k0.k; k <= k1.k; ++k)
      for (std::int32_t j = k0.j; j <= k1.j; ++j)
        for (std::int32_t i = k0.i; i <= k1.i; ++i) {
          std::uint8_t& cell = g.cells_[g.index({i, j, k})];
          if (cell == static_cast<std::uint8_t>(VoxelState::kInfrastructure) || cell == value) continue;
          const Vec3 centre = Vec3((i + 0.5) * r, (j + 0.5) * r, (k + 0.5) * r) - Vec3::Constant(shift);
          if (triangleBoxOverlap(t.a_enu_m - centre, t.b_enu_m - centre, t.c_enu_m - centre, half)) cell = value;
        }
  }

  if (options.fill_enclosed) {
    // Flood the free space from the region's top layer; free cells it cannot reach are enclosed.
    // Not from the sides or the bottom: the layer under a ground plane is earth, not the outside.
    constexpr std::uint8_t kReached = 0x80;
    std::vector<std::size_t> queue;
    auto seed = [&](std::size_t idx) {
      if (g.cells_[idx] == 0) {
        g.cells_[idx] = kReached;
        queue.push_back(idx);
      }
    };
    for (std::size_t k = 0; k < g.nz_; ++k)
      for (std::size_t j = 0; j < g.ny_; ++j)
        for (std::size_t i = 0; i < g.nx_; ++i)
          if (k + 1 == g.nz_)
            seed((k * g.ny_ + j) * g.nx_ + i);
    while (!queue.empty()) {
      const std::size_t idx = queue.back();
      queue.pop_back();
      const std::size_t i = idx % g.nx_, j = (idx / g.nx_) % g.ny_, k = idx / (g.nx_ * g.ny_);
      if (i > 0) seed(idx - 1);
      if (i + 1 < g.nx_) seed(idx + 1);
      if (j > 0) seed(idx - g.nx_);
      if (j + 1 < g.ny_) seed(idx + g.nx_);
      if (k > 0) seed(idx - g.nx_ * g.ny_);
      if (k + 1 < g.nz_) seed(idx + g.nx_ * g.ny_);
    }
    for (std::uint8_t& c : g.cells_) {
      if (c == kReached) c = static_cast<std::uint8_t>(VoxelState::kFree);
      else if (c == 0) c = static_cast<std::uint8_t>(VoxelState::kEnclosed);
    }
  }

  for (std::int32_t k = g.lo_.k; k <= g.hi_.k; ++k)
    for (std::int32_t j = g.lo_.j; j <= g.hi_.j; ++j)
      for (std::int32_t i = g.lo_.i; i <= g.hi_.i; ++i) {
        const std::uint8_t c = g.cells_[g.index({i, j, k})];
        ++g.counts_[c];
        if (c == static_cast<std::uint8_t>(VoxelState::kInfrastructure)) g.infrastructure_.push_back({i, j, k});
      }
  std::sort(g.infrastructure_.begin(), g.infrastructure_.end());
  return Result<VoxelGrid>::success(std::move(g));
}

VoxelKey VoxelGrid::keyOf(const Vec3& p) const { return {floorKey(p.x(), r_), floorKey(p.y(), r_), floorKey(p.z(), r_)}; }

Vec3 VoxelGrid::centreOf(const VoxelKey& v) const { return Vec3((v.i + 0.5) * r_, (v.j + 0.5) * r_, (v.k + 0.5) * r_); }

Vec3 VoxelGrid::faceCentre(const VoxelFace& f) const { return centreOf(f.voxel) + 0.5 * r_ * faceNormal(f.dir); }

bool VoxelGrid::inRegion(const VoxelKey& v) const {
  return v.i >= lo_.i && v.i <= hi_.i && v.j >= lo_.j && v.j <= hi_.j && v.k >= lo_.k && v.k <= hi_.k;
}

VoxelState VoxelGrid::state(const VoxelKey& v) const {
  if (!inRegion(v)) return VoxelState::kFree;
  return static_cast<VoxelState>(cells_[index(v)]);
}

std::vector<VoxelKey> VoxelGrid::voxelsIn(VoxelState s) const {
  if (s == VoxelState::kInfrastructure) return infrastructure_;
  std::vector<VoxelKey> out;
  out.reserve(count(s));
  for (std::int32_t i = lo_.i; i <= hi_.i; ++i)
    for (std::int32_t j = lo_.j; j <= hi_.j; ++j)
      for (std::int32_t k = lo_.k; k <= hi_.k; ++k)
        if (cells_[index({i, j, k})] == static_cast<std::uint8_t>(s)) out.push_back({i, j, k});
  return out;
}

std::vector<VoxelFace> VoxelGrid::exposedFaces() const {
  std::vector<VoxelFace> faces;
  for (const VoxelKey& v : infrastructure_)
    for (std::size_t d = 0; d < kFaceDirCount; ++d) {
      const auto dir = static_cast<FaceDir>(d);
      if (!occupied(neighbour(v, dir))) faces.push_back({v, dir});
    }
  return faces;
}

bool VoxelGrid::segmentFree(const Vec3& a, const Vec3& b, const VoxelKey* skip) const {
  return !walkSegment(a, b, [&](const VoxelKey& v) { return occupied(v) && !(skip != nullptr && v == *skip); });
}

bool VoxelGrid::positionFree(const Vec3& p, double clearance_m) const {
  if (occupied(keyOf(p))) return false;
  if (clearance_m <= 0) return true;
  const VoxelKey lo = keyOf(p - Vec3::Constant(clearance_m));
  const VoxelKey hi = keyOf(p + Vec3::Constant(clearance_m));
  const double c2 = clearance_m * clearance_m;
  for (std::int32_t k = lo.k; k <= hi.k; ++k)
    for (std::int32_t j = lo.j; j <= hi.j; ++j)
      for (std::int32_t i = lo.i; i <= hi.i; ++i) {
        const VoxelKey v{i, j, k};
        if (!occupied(v)) continue;
        // Distance from p to the voxel's box.
        const Vec3 bmin(i * r_, j * r_, k * r_);
        const Vec3 q = p.cwiseMax(bmin).cwiseMin(bmin + Vec3::Constant(r_));
        if ((q - p).squaredNorm() < c2) return false;
      }
  return true;
}

static_assert(static_cast<int>(FaceDir::kNegZ) == static_cast<int>(map::Face::kNegZ) &&
              static_cast<int>(FaceDir::kPosY) == static_cast<int>(map::Face::kPosY));

bool faceInspectedBy(const VoxelGrid& grid, const VoxelFace& f, const Vec3& p, const Vec3& axis, const ViewParams& view,
                     double* distance_m, double* angle_rad) {
  // THE rule (core/inspect/view.hpp), against the ground-truth grid: the planner, the onboard book
  // and this outside checker share one implementation.
  const inspect::ViewModel model{view.cone_rad, view.min_m, view.max_m, view.half_fov_rad};
  const inspect::FaceRef face{{f.voxel.i, f.voxel.j, f.voxel.k}, static_cast<map::Face>(static_cast<std::uint8_t>(f.dir))};
  const auto occupied = [&grid](const map::VoxelIndex& v) { return grid.occupied(VoxelKey{v.i, v.j, v.k}); };
  const inspect::ViewCheck chk = inspect::checkFaceView(model, grid.resolution_m(), face, p, axis, occupied);
  if (distance_m != nullptr) *distance_m = chk.distance_m;
  if (angle_rad != nullptr) *angle_rad = chk.verdict == inspect::ViewVerdict::kBadInput ? std::numbers::pi : chk.cone_angle_rad;
  return chk.inspected();
}

std::vector<std::size_t> facesCoveredByPicture(const VoxelGrid& grid, std::span<const VoxelFace> faces,
                                               const Vec3& p, const Vec3& axis, const ViewParams& view) {
  std::vector<std::size_t> out;
  const double reach2 = (view.max_m + grid.resolution_m()) * (view.max_m + grid.resolution_m());
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if ((grid.centreOf(faces[i].voxel) - p).squaredNorm() > reach2) continue;
    if (faceInspectedBy(grid, faces[i], p, axis, view)) out.push_back(i);
  }
  return out;
}

std::vector<FaceInspectability> computeInspectable(const VoxelGrid& grid, std::span<const VoxelFace> faces,
                                                   const InspectableOptions& o) {
  // Candidate directions in the face's frame (normal along +w), computed once.
  struct Dir {
    double along_n, along_t1, along_t2;
  };
  std::vector<Dir> dirs{{1.0, 0.0, 0.0}};
  const int rings = std::max(0, o.cone_rings);
  for (int q = 1; q <= rings; ++q) {
    const double theta = o.view.cone_rad * 0.999 * q / rings;
    const int m = std::max(1, q * o.ring_azimuths);
    for (int s = 0; s < m; ++s) {
      const double phi = 2.0 * std::numbers::pi * s / m;
      dirs.push_back({std::cos(theta), std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi)});
    }
  }
  std::vector<double> distances;
  const double lo = o.view.min_m + 1e-3, hi = o.view.max_m - 1e-3;
  const double step = o.distance_step_m > 0 ? o.distance_step_m : (hi - lo);
  for (int s = 0;; ++s) {
    const double d = lo + s * step;
    if (d >= hi || step <= 0) {
      distances.push_back(hi);
      break;
    }
    distances.push_back(d);
  }
  std::vector<FaceInspectability> out(faces.size());
  for (std::size_t fi = 0; fi < faces.size(); ++fi) {
    const VoxelFace& f = faces[fi];
    const Vec3 n = faceNormal(f.dir);
    const int axis = static_cast<int>(f.dir) / 2;
    Vec3 t1 = Vec3::Zero(), t2 = Vec3::Zero();
    t1[(axis + 1) % 3] = 1.0;
    t2[(axis + 2) % 3] = 1.0;
    const Vec3 c = grid.faceCentre(f);
    for (double d : distances) {
      bool found = false;
      for (const Dir& dir : dirs) {
        const Vec3 u = dir.along_n * n + dir.along_t1 * t1 + dir.along_t2 * t2;
        const Vec3 p = c + d * u;
        if (!grid.positionFree(p, o.clearance_m)) continue;
        if (!faceInspectedBy(grid, f, p, -u, o.view)) continue;
        out[fi].inspectable = true;
        out[fi].witness_enu_m = p;
        found = true;
        break;
      }
      if (found) break;
    }
  }
  return out;
}

VoxelCounts countInspectable(const VoxelGrid& grid, std::span<const VoxelFace> faces,
                             std::span<const FaceInspectability> inspectable) {
  VoxelCounts c;
  c.infrastructure_voxels = grid.infrastructureVoxels().size();
  c.exposed_faces = faces.size();
  // Faces come sorted by voxel: count distinct voxels in one pass.
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const bool first_of_voxel = i == 0 || !(faces[i].voxel == faces[i - 1].voxel);
    if (first_of_voxel) ++c.surface_voxels;
  }
  std::size_t i = 0;
  while (i < faces.size()) {
    std::size_t j = i;
    bool any = false;
    while (j < faces.size() && faces[j].voxel == faces[i].voxel) {
      if (j < inspectable.size() && inspectable[j].inspectable) {
        any = true;
        ++c.inspectable_faces;
      }
      ++j;
    }
    if (any) ++c.inspectable_voxels;
    i = j;
  }
  return c;
}

}  // namespace gatsbi::sitl
