#pragma once
// Ground-truth voxelisation of a World and the CONTRACT's inspection rule.
//
// Voxels are OctoMap-aligned: voxel (i, j, k) spans [i·r, (i+1)·r) × [j·r, (j+1)·r) × [k·r, (k+1)·r)
// (world frame, ENU, metres). A voxel is occupied when a triangle meets it (exact triangle/box
// overlap on the half-open box, so a plane at z = k·r lands in layer k, as a point there would in
// OctoMap); infrastructure wins over obstacle. Free space sealed off from the outside of the region
// by closed surfaces (the inside of a closed box girder or a silo, the layer below the ground plane;
// the flood of outside air starts from the region's top layer) is marked kEnclosed: occupied for line of sight and clearance, never counted as an object voxel.
#include <array>
#include <cstdlib>
#include <limits>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tools/sitl/world/result.hpp"
#include "tools/sitl/world/world.hpp"

namespace gatsbi::sitl {

struct VoxelKey {
  std::int32_t i = 0, j = 0, k = 0;
  bool operator==(const VoxelKey&) const = default;
  auto operator<=>(const VoxelKey&) const = default;
};

enum class VoxelState : std::uint8_t { kFree = 0, kInfrastructure = 1, kObstacle = 2, kEnclosed = 3 };
const char* toString(VoxelState s);

// Face order and names as in faces.csv.
enum class FaceDir : std::uint8_t { kPosX = 0, kNegX, kPosY, kNegY, kPosZ, kNegZ };
inline constexpr std::size_t kFaceDirCount = 6;
const char* faceName(FaceDir d);  // "+x" "-x" "+y" "-y" "+z" "-z"
Vec3 faceNormal(FaceDir d);
VoxelKey neighbour(const VoxelKey& v, FaceDir d);

struct VoxelFace {
  VoxelKey voxel;
  FaceDir dir = FaceDir::kPosX;
  bool operator==(const VoxelFace&) const = default;
};

// The viewing model of the inspection rule (CONTRACT defaults).
struct ViewParams {
  double min_m = 2.0;
  double max_m = 5.0;
  double cone_rad = 20.0 * 3.14159265358979323846 / 180.0;      // n vs p − c
  double half_fov_rad = 30.0 * 3.14159265358979323846 / 180.0;  // a vs c − p
};

struct VoxeliseOptions {
  double resolution_m = 1.0;
  // The grid covers the infrastructure's box grown by this much (clipped to the world's box plus
  // one voxel); obstacles outside it are not voxelised and read as free. Keep it ≥ view max +
  // clearance so every candidate viewpoint lies inside.
  double margin_m = 8.0;
  bool fill_enclosed = true;
  std::size_t max_cells = 48u << 20;  // dense grid, one byte a cell
};

class VoxelGrid {
 public:
  static Result<VoxelGrid> build(const World& world, const VoxeliseOptions& options = {});

  double resolution_m() const { return r_; }
  VoxelKey keyOf(const Vec3& p_enu_m) const;
  Vec3 centreOf(const VoxelKey& v) const;
  Vec3 faceCentre(const VoxelFace& f) const;
  VoxelKey regionMin() const { return lo_; }
  VoxelKey regionMax() const { return hi_; }  // inclusive
  bool inRegion(const VoxelKey& v) const;
  VoxelState state(const VoxelKey& v) const;  // outside the region: kFree
  bool occupied(const VoxelKey& v) const { return state(v) != VoxelState::kFree; }

  // Occupied voxels from triangles, sorted by (i, j, k).
  const std::vector<VoxelKey>& infrastructureVoxels() const { return infrastructure_; }
  std::size_t count(VoxelState s) const { return counts_[static_cast<std::size_t>(s)]; }
  // Every voxel of the region in state s, sorted by (i, j, k).
  std::vector<VoxelKey> voxelsIn(VoxelState s) const;
  // Every face of an infrastructure voxel whose neighbour is not occupied, sorted by voxel, then face.
  std::vector<VoxelFace> exposedFaces() const;

  // True when the segment a → b passes through no occupied voxel except `skip` (voxel walk).
  bool segmentFree(const Vec3& a_enu_m, const Vec3& b_enu_m, const VoxelKey* skip = nullptr) const;
  // Visits every voxel the segment a -> b passes through, in order (Amanatides–Woo walk), until
  // stop(voxel) returns true; returns whether it did.
  template <class Stop>
  bool walkSegment(const Vec3& a_enu_m, const Vec3& b_enu_m, Stop&& stop) const;
  // True when no occupied voxel comes within clearance_m of p (and p's own voxel is free).
  bool positionFree(const Vec3& p_enu_m, double clearance_m) const;


 private:
  std::size_t index(const VoxelKey& v) const {
    return (static_cast<std::size_t>(v.k - lo_.k) * ny_ + static_cast<std::size_t>(v.j - lo_.j)) * nx_ +
           static_cast<std::size_t>(v.i - lo_.i);
  }
  double r_ = 1.0;
  VoxelKey lo_, hi_;
  std::size_t nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint8_t> cells_;  // VoxelState
  std::vector<VoxelKey> infrastructure_;
  std::array<std::size_t, 4> counts_{};
};

template <class Stop>
bool VoxelGrid::walkSegment(const Vec3& a, const Vec3& b, Stop&& stop) const {
  VoxelKey v = keyOf(a);
  const VoxelKey end = keyOf(b);
  const Vec3 d = b - a;
  int step[3];
  double t_max[3], t_delta[3];
  std::int32_t* coord[3] = {&v.i, &v.j, &v.k};
  for (int ax = 0; ax < 3; ++ax) {
    if (d[ax] > 0) {
      step[ax] = 1;
      t_max[ax] = ((*coord[ax] + 1) * r_ - a[ax]) / d[ax];
      t_delta[ax] = r_ / d[ax];
    } else if (d[ax] < 0) {
      step[ax] = -1;
      t_max[ax] = (*coord[ax] * r_ - a[ax]) / d[ax];
      t_delta[ax] = -r_ / d[ax];
    } else {
      step[ax] = 0;
      t_max[ax] = std::numeric_limits<double>::infinity();
      t_delta[ax] = std::numeric_limits<double>::infinity();
    }
  }
  const std::size_t max_steps =
      static_cast<std::size_t>(std::abs(end.i - v.i) + std::abs(end.j - v.j) + std::abs(end.k - v.k)) + 3;
  for (std::size_t n = 0; n < max_steps; ++n) {
    if (stop(v)) return true;
    if (v == end) return false;
    int ax = 0;
    if (t_max[1] < t_max[ax]) ax = 1;
    if (t_max[2] < t_max[ax]) ax = 2;
    if (t_max[ax] > 1.0) return false;  // b reached
    *coord[ax] += step[ax];
    t_max[ax] += t_delta[ax];
  }
  return false;
}

// The CONTRACT's rule: does a picture at camera position p with optical axis a inspect face f?
// distance_m and angle_rad (between n and p − c) are written when given, whatever the outcome.
bool faceInspectedBy(const VoxelGrid& grid, const VoxelFace& f, const Vec3& camera_enu_m, const Vec3& axis_unit,
                     const ViewParams& view, double* distance_m = nullptr, double* angle_rad = nullptr);

// Indices into `faces` of every face the picture inspects.
std::vector<std::size_t> facesCoveredByPicture(const VoxelGrid& grid, std::span<const VoxelFace> faces,
                                               const Vec3& camera_enu_m, const Vec3& axis_unit, const ViewParams& view);

// Inspectability: a face is inspectable when some sampled collision-free camera position sees it
// under the rule (the camera then looks straight at the face centre, so the FOV test always holds).
// Candidates, deterministic and in this order: distances min_m … max_m in steps of distance_step_m
// (both ends included, pulled in by 1 mm), and for each distance the directions of the cone: the
// normal, then `cone_rings` rings at q/cone_rings of the cone angle (× 0.999), ring q holding
// q·ring_azimuths directions evenly spaced from the face's first tangent axis.
struct InspectableOptions {
  ViewParams view;
  double clearance_m = 0.5;
  double distance_step_m = 0.5;
  int cone_rings = 2;
  int ring_azimuths = 6;
};
struct FaceInspectability {
  bool inspectable = false;
  Vec3 witness_enu_m = Vec3::Zero();  // a camera position that inspects it, when inspectable
};
std::vector<FaceInspectability> computeInspectable(const VoxelGrid& grid, std::span<const VoxelFace> faces,
                                                   const InspectableOptions& options = {});

// Per-voxel summary: a voxel is inspectable when one of its exposed faces is.
struct VoxelCounts {
  std::size_t infrastructure_voxels = 0;   // object voxels (from triangles)
  std::size_t surface_voxels = 0;          // infrastructure voxels with ≥ 1 exposed face
  std::size_t exposed_faces = 0;
  std::size_t inspectable_faces = 0;
  std::size_t inspectable_voxels = 0;
};
VoxelCounts countInspectable(const VoxelGrid& grid, std::span<const VoxelFace> faces,
                             std::span<const FaceInspectability> inspectable);

}  // namespace gatsbi::sitl
