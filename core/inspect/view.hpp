#pragma once
// The inspection rule of CONTRACT.md, as ONE function used by the planner (against the mapped
// occupancy), the bookkeeping (against the map) and the SITL's outside checker (against ground
// truth):
//
//   a face with centre c and outward normal n is inspected by a picture at camera position p with
//   optical axis a when
//     1. min_m <= |p - c| <= max_m                        (bounds inclusive)
//     2. angle(n, p - c) <= cone                           (inclusive)
//     3. angle(a, c - p) <= half_fov                       (inclusive)
//     4. the segment p -> c passes through no occupied voxel other than the face's own.
//
// Segment semantics (condition 4), exact and independent of direction and of tie-breaking:
//  - A voxel is "passed through" when the closed segment meets its CLOSED box. Grazing therefore
//    blocks: a segment through a grid edge or corner is blocked by every occupied voxel sharing that
//    edge or corner, and a segment running inside a grid plane by the voxels on both sides.
//    Rationale: a zero-width gap is not a view; and the answer is the same for p -> c and c -> p and
//    for every walk order (plain Amanatides–Woo tie-breaking is not), so outside checkers agree.
//  - "On a grid plane" means within kGrazeTolVox (1e-9 voxel) of it, so that positions written in
//    metres (voxel centres, CSV round trips) land on the same side of a tie as exact arithmetic.
//  - The start voxel(s) of p are checked like any other: a camera inside an occupied voxel sees
//    nothing. The end point c is a face centre: it touches exactly the face's own voxel (skipped)
//    and the neighbour across the face, so an occupied neighbour (a face that is not exposed)
//    always blocks — non-exposed faces are never inspected.
//  - The walk is in voxel units (p / r; c exactly as integers and half-integers); it visits the
//    event points where the segment crosses grid planes (Amanatides–Woo order) plus both ends, and at
//    each checks the <= 8 voxels whose closed boxes contain the point. Bounded by kMaxSegmentEvents
//    plane crossings; longer segments count as blocked.
//
// The occupancy is any callable `bool occupied(map::VoxelIndex)`: MapOccupancy adapts the
// SemanticMap (unknown space blocks by default), a ground-truth grid passes its own predicate.
#include <cmath>
#include <cstdint>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include "core/map/semantic_map.hpp"
#include "core/map/voxel.hpp"

namespace gatsbi::inspect {

inline constexpr double kGrazeTolVox = 1e-9;
inline constexpr std::int64_t kMaxSegmentEvents = 1 << 16;

constexpr double degToRad(double deg) { return deg * std::numbers::pi / 180.0; }
constexpr double radToDeg(double rad) { return rad * 180.0 / std::numbers::pi; }

// The viewing model: cone around the face normal, distance band, camera half field of view.
struct ViewModel {
  double cone_rad = degToRad(20.0);
  double min_m = 2.0;
  double max_m = 5.0;
  double half_fov_rad = degToRad(30.0);

  static ViewModel fromDegrees(double cone_deg, double min_m, double max_m, double half_fov_deg) {
    return {degToRad(cone_deg), min_m, max_m, degToRad(half_fov_deg)};
  }
  bool valid() const {
    return std::isfinite(cone_rad) && cone_rad >= 0 && cone_rad < std::numbers::pi / 2 && std::isfinite(min_m) && min_m > 0 &&
           std::isfinite(max_m) && min_m <= max_m && std::isfinite(half_fov_rad) && half_fov_rad >= 0 &&
           half_fov_rad < std::numbers::pi / 2;
  }
  // The same model shrunk inwards (planning margin: a viewpoint still passes when flown a little off).
  ViewModel shrunk(double distance_m, double cone_margin_rad, double fov_margin_rad) const;
};

// One face of one voxel.
struct FaceRef {
  map::VoxelIndex voxel;
  map::Face face = map::Face::kPosX;
  friend bool operator==(const FaceRef&, const FaceRef&) = default;
};

inline int faceAxis(map::Face f) { return static_cast<int>(f) / 2; }
inline int faceSign(map::Face f) { return (static_cast<int>(f) % 2) == 0 ? 1 : -1; }
inline Eigen::Vector3d faceNormal(map::Face f) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[faceAxis(f)] = faceSign(f);
  return n;
}
// Face centre in voxel units (exact: integers and half-integers).
inline Eigen::Vector3d faceCentreVox(const FaceRef& f) {
  Eigen::Vector3d c(f.voxel.i + 0.5, f.voxel.j + 0.5, f.voxel.k + 0.5);
  c[faceAxis(f.face)] += 0.5 * faceSign(f.face);
  return c;
}
inline Eigen::Vector3d faceCentre(const FaceRef& f, double resolution_m) { return faceCentreVox(f) * resolution_m; }
// "+x" "-x" "+y" "-y" "+z" "-z" (faces.csv spelling).
const char* faceName(map::Face f);

enum class ViewVerdict : std::uint8_t {
  kInspected = 0,
  kTooClose,     // |p - c| < min_m
  kTooFar,       // |p - c| > max_m
  kOutsideCone,  // angle(n, p - c) > cone
  kOutsideFov,   // angle(a, c - p) > half FOV
  kOccluded,     // the segment p -> c meets an occupied voxel other than the face's own
  kBadInput,     // non-finite position or axis, zero axis, bad resolution or view model
};
const char* toString(ViewVerdict v);

struct ViewCheck {
  ViewVerdict verdict = ViewVerdict::kBadInput;
  double distance_m = 0.0;       // |p - c|
  double cone_angle_rad = 0.0;   // angle(n, p - c): faces.csv's angle
  double axis_angle_rad = 0.0;   // angle(a, c - p)
  bool inspected() const { return verdict == ViewVerdict::kInspected; }
};

// Conditions 1-3 (no occupancy). Distance and angles are filled whenever the input is finite.
ViewCheck checkViewGeometry(const ViewModel& view, double resolution_m, const FaceRef& face, const Eigen::Vector3d& camera_enu_m,
                            const Eigen::Vector3d& axis_enu);
// Conditions 1 and 2 alone (distance band and cone), computed as checkViewGeometry computes them:
// false only where it says too close, too far or outside the cone. A cheap test before aiming a
// camera at the face (most cells of a cone's bounding box fail it).
bool withinBandAndCone(const ViewModel& view, double resolution_m, const FaceRef& face, const Eigen::Vector3d& camera_enu_m);

namespace detail {
// Voxel indices whose closed extent on one axis contains x (voxel units): one, or two on a plane.
inline int axisCells(double x, std::int32_t out[2]) {
  const double n = std::nearbyint(x);
  if (std::fabs(x - n) <= kGrazeTolVox) {
    out[0] = static_cast<std::int32_t>(n) - 1;
    out[1] = static_cast<std::int32_t>(n);
    return 2;
  }
  out[0] = static_cast<std::int32_t>(std::floor(x));
  return 1;
}
inline bool inIndexRange(const Eigen::Vector3d& u) {
  const double lo = static_cast<double>(map::kMinIndex) + 1.0, hi = static_cast<double>(map::kMaxIndex) - 1.0;
  return u.allFinite() && (u.array() >= lo).all() && (u.array() <= hi).all();
}
}  // namespace detail

struct SegmentStats {
  std::uint64_t lookups = 0;  // occupancy calls made (work units for budgets)
  bool truncated = false;     // longer than kMaxSegmentEvents plane crossings: reported blocked
};

// Condition 4 on a segment given in voxel units (u = p / r). `skip` (may be null) is never blocking.
template <class Occupied>
bool segmentClearVox(const Eigen::Vector3d& u0, const Eigen::Vector3d& u1, const map::VoxelIndex* skip, Occupied&& occupied,
                     SegmentStats* stats = nullptr) {
  if (!detail::inIndexRange(u0) || !detail::inIndexRange(u1)) return false;
  const Eigen::Vector3d d = u1 - u0;
  // Plane crossings per axis: integers strictly between the two ends.
  std::int64_t next[3], last[3], step[3];
  std::int64_t events = 0;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0) {
      next[a] = static_cast<std::int64_t>(std::floor(u0[a])) + 1;
      last[a] = static_cast<std::int64_t>(std::ceil(u1[a])) - 1;
      step[a] = 1;
    } else if (d[a] < 0) {
      next[a] = static_cast<std::int64_t>(std::ceil(u0[a])) - 1;
      last[a] = static_cast<std::int64_t>(std::floor(u1[a])) + 1;
      step[a] = -1;
    } else {
      next[a] = 0;
      last[a] = 0;
      step[a] = 0;
    }
    if (step[a] != 0) {
      const std::int64_t count = (last[a] - next[a]) * step[a] + 1;
      if (count <= 0) step[a] = 0;
      else events += count;
    }
  }
  if (events > kMaxSegmentEvents) {
    if (stats != nullptr) stats->truncated = true;
    return false;
  }
  // A few recently checked voxels, so that consecutive event points do not look the same ones up.
  constexpr int kRecent = 8;
  map::VoxelIndex recent[kRecent];
  int recent_n = 0, recent_at = 0;
  std::uint64_t lookups = 0;
  auto pointBlocked = [&](const Eigen::Vector3d& u) {
    std::int32_t cx[2], cy[2], cz[2];
    const int nx = detail::axisCells(u.x(), cx), ny = detail::axisCells(u.y(), cy), nz = detail::axisCells(u.z(), cz);
    for (int a = 0; a < nx; ++a) {
      for (int b = 0; b < ny; ++b) {
        for (int c = 0; c < nz; ++c) {
          const map::VoxelIndex v{cx[a], cy[b], cz[c]};
          if (skip != nullptr && v == *skip) continue;
          bool seen = false;
          for (int r = 0; r < recent_n && !seen; ++r) seen = recent[r] == v;
          if (seen) continue;
          recent[recent_at] = v;
          recent_at = (recent_at + 1) % kRecent;
          if (recent_n < kRecent) ++recent_n;
          ++lookups;
          if (occupied(v)) return true;
        }
      }
    }
    return false;
  };
  bool blocked = pointBlocked(u0);
  while (!blocked) {
    int ax = -1;
    double t_min = 0.0;
    for (int a = 0; a < 3; ++a) {
      if (step[a] == 0) continue;
      const double t = (static_cast<double>(next[a]) - u0[a]) / d[a];
      if (ax < 0 || t < t_min) {
        ax = a;
        t_min = t;
      }
    }
    if (ax < 0) break;
    Eigen::Vector3d u = u0 + t_min * d;
    u[ax] = static_cast<double>(next[ax]);  // exactly on the plane it crosses
    blocked = pointBlocked(u);
    if (next[ax] == last[ax]) step[ax] = 0;
    else next[ax] += step[ax];
  }
  if (!blocked) blocked = pointBlocked(u1);
  if (stats != nullptr) stats->lookups += lookups;
  return !blocked;
}

// Condition 4 between two points in metres, `skip` never blocking.
template <class Occupied>
bool segmentClear(double resolution_m, const Eigen::Vector3d& a_enu_m, const Eigen::Vector3d& b_enu_m, const map::VoxelIndex* skip,
                  Occupied&& occupied, SegmentStats* stats = nullptr) {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) return false;
  const double inv = 1.0 / resolution_m;
  return segmentClearVox(a_enu_m * inv, b_enu_m * inv, skip, occupied, stats);
}

// Condition 4 for a face: from the camera to the exact face centre, the face's own voxel skipped.
template <class Occupied>
bool faceSegmentClear(double resolution_m, const FaceRef& face, const Eigen::Vector3d& camera_enu_m, Occupied&& occupied,
                      SegmentStats* stats = nullptr) {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) return false;
  return segmentClearVox(camera_enu_m * (1.0 / resolution_m), faceCentreVox(face), &face.voxel, occupied, stats);
}

// THE inspection rule (all four conditions, cheapest first).
template <class Occupied>
ViewCheck checkFaceView(const ViewModel& view, double resolution_m, const FaceRef& face, const Eigen::Vector3d& camera_enu_m,
                        const Eigen::Vector3d& axis_enu, Occupied&& occupied, SegmentStats* stats = nullptr) {
  ViewCheck r = checkViewGeometry(view, resolution_m, face, camera_enu_m, axis_enu);
  if (r.verdict != ViewVerdict::kInspected) return r;
  if (!faceSegmentClear(resolution_m, face, camera_enu_m, occupied, stats)) r.verdict = ViewVerdict::kOccluded;
  return r;
}
template <class Occupied>
bool faceInspected(const ViewModel& view, double resolution_m, const FaceRef& face, const Eigen::Vector3d& camera_enu_m,
                   const Eigen::Vector3d& axis_enu, Occupied&& occupied) {
  return checkFaceView(view, resolution_m, face, camera_enu_m, axis_enu, occupied).inspected();
}

// CONTRACT's exposed faces of a voxel: the neighbour across the face is not occupied (bit per Face).
template <class Occupied>
std::uint8_t exposedFaces(map::VoxelIndex v, Occupied&& occupied) {
  std::uint8_t mask = 0;
  for (int f = 0; f < 6; ++f) {
    if (!occupied(map::neighbour(v, f))) mask |= static_cast<std::uint8_t>(1u << f);
  }
  return mask;
}

// How the mapped occupancy treats space no ray has reached.
enum class UnknownSpace : std::uint8_t {
  kBlocks = 0,  // unknown counts as occupied: never claims a view the map cannot confirm (default)
  kClear = 1,   // only mapped occupied voxels (O, BN, BI) block: "occupancy as mapped", literally
};

// The SemanticMap as an occupancy predicate (voxels outside the map count as unknown).
class MapOccupancy {
 public:
  explicit MapOccupancy(const map::SemanticMap& map, UnknownSpace unknown = UnknownSpace::kBlocks) : map_(&map), unknown_(unknown) {}
  bool operator()(map::VoxelIndex v) const {
    switch (map_->label(v)) {
      case map::Label::kFree: return false;
      case map::Label::kUnknown: return unknown_ == UnknownSpace::kBlocks;
      default: return true;
    }
  }

 private:
  const map::SemanticMap* map_;
  UnknownSpace unknown_;
};

}  // namespace gatsbi::inspect
