#pragma once
// Detection → defect record on a voxel face. Pure geometry: a pinhole camera, the camera pose in
// the local ENU frame and a ray-cast callback into whatever map the caller has. The map module
// answers "where does this ray first hit an occupied voxel, and through which face".
//
// Camera frame: optical (x right, y down, z forward along the optical axis). Pixel (u, v) with
// u to the right and v down; pixel centres at integer + 0.5.
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>

#include "core/vision/detect.hpp"

namespace gatsbi::vision {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};

// Unit quaternion (w, x, y, z) rotating camera-frame vectors into ENU.
struct Quat {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;
};

struct PinholeCamera {
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
};

struct CameraPose {
  Vec3 position_enu_m;
  Quat enu_from_camera;
};

// The six faces, named as in CONTRACT.md's faces.csv.
enum class Face : std::uint8_t { kPosX = 0, kNegX, kPosY, kNegY, kPosZ, kNegZ };
std::string_view toString(Face f);

struct Hit {
  Vec3 position_enu_m;
  std::array<std::int32_t, 3> voxel{};  // i, j, k of the occupied voxel hit
  Face face = Face::kPosX;              // the face the ray entered through
};

// The map's ray cast, for code that cannot take a template callable (DetectorTask): where the ray
// from origin along the unit direction first enters an occupied voxel, and through which face.
class RayCaster {
 public:
  virtual ~RayCaster() = default;
  virtual std::optional<Hit> cast(const Vec3& origin_enu_m, const Vec3& dir_enu) const = 0;
};

struct DefectRecord {
  std::array<std::int32_t, 3> voxel{};
  Face face = Face::kPosX;
  Vec3 position_enu_m;
  float confidence = 0.0f;
  BoxPx crop_box_px;
  double range_m = 0.0;
};

// Unit ray direction in ENU through pixel (u_px, v_px). nullopt for a degenerate camera.
std::optional<Vec3> pixelRayEnu(const PinholeCamera& camera, const CameraPose& pose, double u_px, double v_px);

// The face of an axis-aligned voxel (size resolution_m) that a ray with direction dir enters
// through at point p (a helper for map ray casters): the face whose plane p lies closest to,
// among those facing the ray.
Face entryFace(const Vec3& p, const std::array<std::int32_t, 3>& voxel, double resolution_m, const Vec3& dir);

// Casts the ray through the detection's centroid; the record carries the hit voxel face, the hit
// point, the detection's confidence and its box (as the crop to keep). nullopt when the ray hits
// nothing or the camera is degenerate. cast: std::optional<Hit>(const Vec3& origin, const Vec3& dir).
template <typename RayCast>
std::optional<DefectRecord> georeference(const Detection& det, const PinholeCamera& camera, const CameraPose& pose,
                                         RayCast&& cast) {
  const std::optional<Vec3> dir = pixelRayEnu(camera, pose, det.centroid_x_px, det.centroid_y_px);
  if (!dir) return std::nullopt;
  const std::optional<Hit> hit = cast(pose.position_enu_m, *dir);
  if (!hit) return std::nullopt;
  DefectRecord r;
  r.voxel = hit->voxel;
  r.face = hit->face;
  r.position_enu_m = hit->position_enu_m;
  r.confidence = det.confidence;
  r.crop_box_px = det.box_px;
  const double dx = hit->position_enu_m.x - pose.position_enu_m.x;
  const double dy = hit->position_enu_m.y - pose.position_enu_m.y;
  const double dz = hit->position_enu_m.z - pose.position_enu_m.z;
  r.range_m = std::sqrt(dx * dx + dy * dy + dz * dz);
  return r;
}

}  // namespace gatsbi::vision
