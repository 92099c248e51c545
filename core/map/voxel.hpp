#pragma once
// Voxel indexing shared by the map and its users (see CONTRACT.md, "The inspection rule"):
// voxel (i, j, k) spans [i·r, (i+1)·r) × [j·r, (j+1)·r) × [k·r, (k+1)·r) in the world frame (ENU, metres).
// OctoMap addresses the same voxels with unsigned 16-bit keys offset by 2^15 (key = index + 32768),
// so the map holds indices in [-32768, 32767] on each axis.
#include <cmath>
#include <cstdint>
#include <optional>

#include <Eigen/Core>
#include <octomap/OcTreeKey.h>

namespace gatsbi::map {

inline constexpr std::int32_t kKeyOffset = 32768;  // octomap tree_max_val for depth 16
inline constexpr std::int32_t kMinIndex = -kKeyOffset;
inline constexpr std::int32_t kMaxIndex = kKeyOffset - 1;
inline constexpr unsigned kTreeDepth = 16;

struct VoxelIndex {
  std::int32_t i = 0;
  std::int32_t j = 0;
  std::int32_t k = 0;
  friend bool operator==(const VoxelIndex&, const VoxelIndex&) = default;
};

// The paper's labels, plus kUnknown for space no ray has reached.
enum class Label : std::uint8_t {
  kUnknown = 0,
  kFree = 1,               // F
  kObstacle = 2,           // O: occupied, not infrastructure
  kInfraUninspected = 3,   // BN
  kInfraInspected = 4,     // BI
};
inline constexpr int kLabelCount = 5;

// Per-point label from the source (the SITL emulator provides one; a real VLP-16 does not).
// kNoReturn: a beam that returned nothing within the sensor's reach, placed by the caller at the
// range it trusts (lidar.no_return_free_m): it carves free space up to there and occupies nothing.
enum class PointClass : std::uint8_t { kUnknown = 0, kInfrastructure = 1, kObstacle = 2, kNoReturn = 3 };

// Faces in the order of faces.csv: +x -x +y -y +z -z; masks are 1 << face.
enum class Face : std::uint8_t { kPosX = 0, kNegX = 1, kPosY = 2, kNegY = 3, kPosZ = 4, kNegZ = 5 };
inline constexpr std::uint8_t kAllFaces = 0x3F;
inline constexpr std::uint8_t faceBit(Face f) { return static_cast<std::uint8_t>(1u << static_cast<unsigned>(f)); }
inline VoxelIndex neighbour(VoxelIndex v, int face) {
  static constexpr int kDi[6] = {1, -1, 0, 0, 0, 0}, kDj[6] = {0, 0, 1, -1, 0, 0}, kDk[6] = {0, 0, 0, 0, 1, -1};
  return {v.i + kDi[face], v.j + kDj[face], v.k + kDk[face]};
}

struct AabbEnu {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
  bool valid() const { return min_m.allFinite() && max_m.allFinite() && (min_m.array() <= max_m.array()).all(); }
  bool contains(const Eigen::Vector3d& p) const { return (p.array() >= min_m.array()).all() && (p.array() <= max_m.array()).all(); }
};

inline bool indexInMap(VoxelIndex v) {
  return v.i >= kMinIndex && v.i <= kMaxIndex && v.j >= kMinIndex && v.j <= kMaxIndex && v.k >= kMinIndex && v.k <= kMaxIndex;
}
// Caller guarantees indexInMap(v).
inline octomap::OcTreeKey keyOf(VoxelIndex v) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(v.i + kKeyOffset), static_cast<octomap::key_type>(v.j + kKeyOffset),
                            static_cast<octomap::key_type>(v.k + kKeyOffset));
}
inline VoxelIndex indexOf(const octomap::OcTreeKey& key) {
  return {static_cast<std::int32_t>(key[0]) - kKeyOffset, static_cast<std::int32_t>(key[1]) - kKeyOffset,
          static_cast<std::int32_t>(key[2]) - kKeyOffset};
}

// One axis of a coordinate to a voxel index, computed as OctoMap does (floor of coord times 1/r) so
// that both agree on boundaries. Returns false for non-finite or out-of-map coordinates.
inline bool axisIndex(double coord_m, double inv_resolution, std::int32_t& out) {
  const double s = std::floor(coord_m * inv_resolution);
  if (!(s >= static_cast<double>(kMinIndex) && s <= static_cast<double>(kMaxIndex))) return false;  // NaN fails too
  out = static_cast<std::int32_t>(s);
  return true;
}

inline std::optional<VoxelIndex> indexAt(const Eigen::Vector3d& p_enu_m, double resolution_m) {
  const double inv = 1.0 / resolution_m;
  VoxelIndex v;
  if (!axisIndex(p_enu_m.x(), inv, v.i) || !axisIndex(p_enu_m.y(), inv, v.j) || !axisIndex(p_enu_m.z(), inv, v.k)) return std::nullopt;
  return v;
}
inline Eigen::Vector3d centerOf(VoxelIndex v, double resolution_m) {
  return {(v.i + 0.5) * resolution_m, (v.j + 0.5) * resolution_m, (v.k + 0.5) * resolution_m};
}
inline Eigen::Vector3d minCornerOf(VoxelIndex v, double resolution_m) {
  return {v.i * resolution_m, v.j * resolution_m, v.k * resolution_m};
}

// Squared distance from p to voxel v's box (0 inside it).
inline double boxDistanceSq(const Eigen::Vector3d& p, VoxelIndex v, double resolution_m) {
  const std::int32_t idx[3] = {v.i, v.j, v.k};
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double l = idx[a] * resolution_m, h = (idx[a] + 1) * resolution_m;
    const double d = p[a] < l ? l - p[a] : (p[a] > h ? p[a] - h : 0.0);
    d2 += d * d;
  }
  return d2;
}

// Calls visit(v) for every voxel whose box meets the ball of radius r round p (k outermost, then j,
// then i); visit returns false to stop. Returns false when the ball leaves the map (nothing
// visited) or visit stopped, true when every such voxel was visited.
template <class Visit>
bool forEachVoxelInBall(const Eigen::Vector3d& p, double r, double resolution_m, Visit&& visit) {
  const auto lo = indexAt(p - Eigen::Vector3d::Constant(r), resolution_m);
  const auto hi = indexAt(p + Eigen::Vector3d::Constant(r), resolution_m);
  if (!lo || !hi) return false;
  const double r2 = r * r;
  for (std::int32_t k = lo->k; k <= hi->k; ++k)
    for (std::int32_t j = lo->j; j <= hi->j; ++j)
      for (std::int32_t i = lo->i; i <= hi->i; ++i) {
        const VoxelIndex v{i, j, k};
        if (boxDistanceSq(p, v, resolution_m) <= r2 && !visit(v)) return false;
      }
  return true;
}

}  // namespace gatsbi::map
