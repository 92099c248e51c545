#pragma once
// Inspection camera emulator: a pinhole camera that renders a grey-level picture of the World by
// ray casting (one ray per pixel, or per block of pixels), Lambert-shaded with a procedural
// concrete texture, with cracks planted at known places on infrastructure surfaces. Each picture
// comes with its ground-truth crack mask, the ids of the cracks it shows, and (given the voxel
// grid) the exposed infrastructure faces it inspects under the CONTRACT's rule.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tools/sitl/world/result.hpp"
#include "tools/sitl/world/voxels.hpp"
#include "tools/sitl/world/world.hpp"

namespace gatsbi::sitl {

struct CameraIntrinsics {
  int width_px = 544;
  int height_px = 384;
  double half_fov_rad = 30.0 * 3.14159265358979323846 / 180.0;  // horizontal; square pixels
  int block_px = 1;          // 2: one ray per 2×2 block (4× cheaper, coarser mask)
  double max_range_m = 80.0; // beyond: sky
};

struct CameraPose {
  Vec3 position_enu_m = Vec3::Zero();
  Vec3 axis_unit = Vec3::UnitX();  // optical axis
  Vec3 up_unit = Vec3::UnitZ();    // image up (need not be exactly orthogonal to the axis)
};
// A camera fixed to the body (FLU) looking forward, tilted down by gimbal_pitch_rad.
CameraPose cameraPoseFromBody(const Vec3& position_enu_m, const Eigen::Quaterniond& enu_from_body,
                              double gimbal_pitch_down_rad = 0.0);

// A crack: a polyline in the plane of an infrastructure surface. Plane coordinates (s, t) are
// metres along the plane axes u and v from the origin.
struct Crack {
  std::uint32_t id = 0;
  std::uint32_t triangle = 0;  // host triangle (World::triangles() index)
  Vec3 origin_enu_m = Vec3::Zero();
  Vec3 u = Vec3::UnitX(), v = Vec3::UnitY(), normal = Vec3::UnitZ();
  std::vector<Eigen::Vector2d> polyline_m;  // plane coordinates
  double width_m = 0.012;
  double length_m = 0;
  Vec3 centre_enu_m = Vec3::Zero();
  std::vector<Vec3> polylineEnu() const;
};

struct CrackOptions {
  std::uint64_t seed = 1;
  int count = 16;
  double min_length_m = 0.4, max_length_m = 1.2;
  double min_width_m = 0.008, max_width_m = 0.02;
  int segments = 8;
  double min_host_area_m2 = 1.0;  // only surfaces big enough to carry a crack
};

struct VisibleCrack {
  std::uint32_t id = 0;
  std::uint32_t pixels = 0;  // mask pixels of this crack
};

struct CameraFrame {
  int width_px = 0, height_px = 0;
  std::vector<std::uint8_t> grey;  // row-major, top row first
  std::vector<std::uint8_t> mask;  // 255 on crack pixels, 0 elsewhere
  std::vector<VisibleCrack> cracks;
  std::vector<std::size_t> faces_covered;  // indices into the faces passed to render()
  CameraPose pose;
  std::uint64_t rays = 0;
};

class CameraEmulator {
 public:
  CameraEmulator(const World& world, const CameraIntrinsics& intrinsics = {}, const CrackOptions& cracks = {});

  const std::vector<Crack>& cracks() const { return cracks_; }
  const CameraIntrinsics& intrinsics() const { return intrinsics_; }

  CameraFrame render(const CameraPose& pose) const;
  // Also fills faces_covered (the CONTRACT's rule with the camera's half FOV in `view`).
  CameraFrame render(const CameraPose& pose, const VoxelGrid& grid, std::span<const VoxelFace> faces,
                     const ViewParams& view) const;

 private:
  void plantCracks(const CrackOptions& o);
  // Crack id under a hit on `triangle` at point p, or −1.
  int crackAt(std::uint32_t triangle, const Vec3& p) const;
  double albedo(const RayHit& hit) const;

  const World& world_;
  CameraIntrinsics intrinsics_;
  std::vector<Crack> cracks_;
  std::vector<std::vector<std::uint32_t>> cracks_by_triangle_;  // triangle → crack indices
  double crack_radius_m_max_ = 0;
  std::uint32_t texture_seed_ = 0;
};

// Portable greymap (P5) for quick looks and the run folder's images/.
Result<bool> writePgm(const std::string& path, int width_px, int height_px, std::span<const std::uint8_t> pixels);

}  // namespace gatsbi::sitl
