#include "core/vision/georef.hpp"

#include <limits>

namespace gatsbi::vision {

std::string_view toString(Face f) {
  switch (f) {
    case Face::kPosX: return "+x";
    case Face::kNegX: return "-x";
    case Face::kPosY: return "+y";
    case Face::kNegY: return "-y";
    case Face::kPosZ: return "+z";
    case Face::kNegZ: return "-z";
  }
  return "?";
}

namespace {
Vec3 rotate(const Quat& q, const Vec3& v) {
  // v' = v + 2 w (u × v) + 2 u × (u × v), u = (x, y, z)
  const double tx = 2.0 * (q.y * v.z - q.z * v.y);
  const double ty = 2.0 * (q.z * v.x - q.x * v.z);
  const double tz = 2.0 * (q.x * v.y - q.y * v.x);
  return Vec3{v.x + q.w * tx + (q.y * tz - q.z * ty), v.y + q.w * ty + (q.z * tx - q.x * tz),
              v.z + q.w * tz + (q.x * ty - q.y * tx)};
}
}  // namespace

std::optional<Vec3> pixelRayEnu(const PinholeCamera& camera, const CameraPose& pose, double u_px, double v_px) {
  const Quat& q = pose.enu_from_camera;
  const double qn = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z;
  if (!(camera.fx_px > 0.0) || !(camera.fy_px > 0.0) || !std::isfinite(u_px) || !std::isfinite(v_px) ||
      !(std::fabs(qn - 1.0) < 1e-6)) {
    return std::nullopt;
  }
  const Vec3 c{(u_px - camera.cx_px) / camera.fx_px, (v_px - camera.cy_px) / camera.fy_px, 1.0};
  const Vec3 d = rotate(q, c);
  const double n = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  return Vec3{d.x / n, d.y / n, d.z / n};
}

Face entryFace(const Vec3& p, const std::array<std::int32_t, 3>& voxel, double r, const Vec3& dir) {
  // The ray enters through a face it travels into: moving +x it enters the −x face, etc.
  const double lo[3] = {voxel[0] * r, voxel[1] * r, voxel[2] * r};
  const double pc[3] = {p.x, p.y, p.z};
  const double dc[3] = {dir.x, dir.y, dir.z};
  double best = std::numeric_limits<double>::infinity();
  Face face = Face::kPosX;
  for (int a = 0; a < 3; ++a) {
    if (dc[a] == 0.0) continue;
    const bool entering_neg = dc[a] > 0.0;  // travelling +a enters the −a face
    const double plane = entering_neg ? lo[a] : lo[a] + r;
    const double dist = std::fabs(pc[a] - plane);
    if (dist < best) {
      best = dist;
      face = static_cast<Face>(2 * a + (entering_neg ? 1 : 0));
    }
  }
  return face;
}

}  // namespace gatsbi::vision
