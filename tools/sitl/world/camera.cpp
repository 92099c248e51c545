#include "tools/sitl/world/camera.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>

#include "tools/sitl/world/rng.hpp"

namespace gatsbi::sitl {
namespace {
constexpr double kCoplanarCos = 0.9995;
constexpr double kCoplanarDistance_m = 0.003;
constexpr double kAmbient = 0.35;
constexpr double kSkyTop = 0.88, kSkyHorizon = 0.78;

const Vec3& sunDirection() {
  static const Vec3 kSun = Vec3(0.35, -0.45, 0.82).normalized();
  return kSun;
}

// Trilinear value noise in [0, 1) over a lattice of the given cell size.
double valueNoise(const Vec3& p, double cell_m, std::uint32_t seed) {
  const Vec3 q = p / cell_m;
  const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy), iz = static_cast<std::int32_t>(fz);
  const double tx = q.x() - fx, ty = q.y() - fy, tz = q.z() - fz;
  auto smooth = [](double t) { return t * t * (3 - 2 * t); };
  const double sx = smooth(tx), sy = smooth(ty), sz = smooth(tz);
  auto h = [&](int dx, int dy, int dz) { return (hash3(ix + dx, iy + dy, iz + dz, seed) >> 8) * (1.0 / 16777216.0); };
  const double x00 = h(0, 0, 0) + sx * (h(1, 0, 0) - h(0, 0, 0));
  const double x10 = h(0, 1, 0) + sx * (h(1, 1, 0) - h(0, 1, 0));
  const double x01 = h(0, 0, 1) + sx * (h(1, 0, 1) - h(0, 0, 1));
  const double x11 = h(0, 1, 1) + sx * (h(1, 1, 1) - h(0, 1, 1));
  const double y0 = x00 + sy * (x10 - x00), y1 = x01 + sy * (x11 - x01);
  return y0 + sz * (y1 - y0);
}

double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}
}  // namespace

std::vector<Vec3> Crack::polylineEnu() const {
  std::vector<Vec3> out;
  for (const Eigen::Vector2d& q : polyline_m) out.push_back(origin_enu_m + q.x() * u + q.y() * v);
  return out;
}

CameraPose cameraPoseFromBody(const Vec3& position_enu_m, const Eigen::Quaterniond& enu_from_body,
                              double gimbal_pitch_down_rad) {
  // Body FLU: forward x, up z. Pitching the camera down rotates about the body's left (+y) axis.
  const Eigen::Matrix3d r = enu_from_body.toRotationMatrix() * Eigen::AngleAxisd(gimbal_pitch_down_rad, Vec3::UnitY()).toRotationMatrix();
  CameraPose p;
  p.position_enu_m = position_enu_m;
  p.axis_unit = r * Vec3::UnitX();
  p.up_unit = r * Vec3::UnitZ();
  return p;
}

CameraEmulator::CameraEmulator(const World& world, const CameraIntrinsics& intrinsics, const CrackOptions& cracks)
    : world_(world), intrinsics_(intrinsics) {
  if (intrinsics_.block_px < 1) intrinsics_.block_px = 1;
  texture_seed_ = static_cast<std::uint32_t>(cracks.seed * 2654435761u);
  plantCracks(cracks);
}

void CameraEmulator::plantCracks(const CrackOptions& o) {
  const auto tris = world_.triangles();
  cracks_by_triangle_.assign(tris.size(), {});
  std::vector<std::uint32_t> hosts;
  std::vector<double> cumulative;
  double total = 0;
  for (std::uint32_t i = 0; i < tris.size(); ++i) {
    if (tris[i].tag != SurfaceTag::kInfrastructure || tris[i].area_m2() < o.min_host_area_m2) continue;
    hosts.push_back(i);
    total += tris[i].area_m2();
    cumulative.push_back(total);
  }
  if (hosts.empty() || o.count <= 0) return;
  SplitMix64 rng(o.seed ^ 0xC2ACC0FFEEULL);
  for (int c = 0; c < o.count; ++c) {
    const double pick = rng.uniform() * total;
    const std::size_t h = static_cast<std::size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    const Triangle& t = tris[hosts[std::min(h, hosts.size() - 1)]];
    Crack k;
    k.id = static_cast<std::uint32_t>(c);
    k.triangle = hosts[std::min(h, hosts.size() - 1)];
    // Start near the triangle's middle so most of the crack stays on the surface.
    double a = rng.uniform(0.2, 0.6), b = rng.uniform(0.2, 0.6);
    if (a + b > 0.8) {
      a *= 0.5;
      b *= 0.5;
    }
    k.origin_enu_m = t.a_enu_m + a * (t.b_enu_m - t.a_enu_m) + b * (t.c_enu_m - t.a_enu_m);
    k.normal = t.normal();
    k.u = (t.b_enu_m - t.a_enu_m).normalized();
    k.v = k.normal.cross(k.u).normalized();
    k.width_m = rng.uniform(o.min_width_m, o.max_width_m);
    const double length = rng.uniform(o.min_length_m, o.max_length_m);
    const int n = std::max(2, o.segments);
    double heading = rng.uniform(0, 2 * std::numbers::pi);
    Eigen::Vector2d p(0, 0);
    k.polyline_m.push_back(p);
    for (int s = 0; s < n; ++s) {
      heading += rng.uniform(-0.7, 0.7);
      p += (length / n) * Eigen::Vector2d(std::cos(heading), std::sin(heading));
      k.polyline_m.push_back(p);
    }
    k.length_m = length;
    Eigen::Vector2d mid(0, 0);
    for (const auto& q : k.polyline_m) mid += q;
    mid /= static_cast<double>(k.polyline_m.size());
    k.centre_enu_m = k.origin_enu_m + mid.x() * k.u + mid.y() * k.v;
    cracks_.push_back(k);
  }
  // Index: every infrastructure triangle coplanar with a crack and near it may show it.
  for (std::uint32_t ci = 0; ci < cracks_.size(); ++ci) {
    const Crack& k = cracks_[ci];
    double radius = 0;
    for (const auto& q : k.polyline_m) radius = std::max(radius, q.norm());
    radius += k.width_m;
    crack_radius_m_max_ = std::max(crack_radius_m_max_, radius);
    for (std::uint32_t i = 0; i < tris.size(); ++i) {
      const Triangle& t = tris[i];
      if (t.tag != SurfaceTag::kInfrastructure) continue;
      const Vec3 n = t.normal();
      if (n.dot(k.normal) < kCoplanarCos) continue;
      if (std::abs(k.normal.dot(t.a_enu_m - k.origin_enu_m)) > kCoplanarDistance_m) continue;
      Aabb box;
      box.extend(t.a_enu_m);
      box.extend(t.b_enu_m);
      box.extend(t.c_enu_m);
      const Vec3 q = k.origin_enu_m.cwiseMax(box.min_enu_m).cwiseMin(box.max_enu_m);
      if ((q - k.origin_enu_m).norm() > radius) continue;
      cracks_by_triangle_[i].push_back(ci);
    }
  }
}

int CameraEmulator::crackAt(std::uint32_t triangle, const Vec3& p) const {
  if (triangle >= cracks_by_triangle_.size()) return -1;
  for (std::uint32_t ci : cracks_by_triangle_[triangle]) {
    const Crack& k = cracks_[ci];
    const Vec3 d = p - k.origin_enu_m;
    const Eigen::Vector2d q(d.dot(k.u), d.dot(k.v));
    // Width varies along the crack: thinner at the tips.
    for (std::size_t s = 0; s + 1 < k.polyline_m.size(); ++s) {
      const double taper = 0.5 + 0.5 * std::sin(std::numbers::pi * (s + 0.5) / (k.polyline_m.size() - 1));
      if (segmentDistance(q, k.polyline_m[s], k.polyline_m[s + 1]) <= 0.5 * k.width_m * taper) return static_cast<int>(ci);
    }
  }
  return -1;
}

double CameraEmulator::albedo(const RayHit& hit) const {
  const Vec3& p = hit.point_enu_m;
  if (hit.tag == SurfaceTag::kInfrastructure) {
    // Concrete: large blotches, medium mottling, fine grain.
    const double n = 0.5 * valueNoise(p, 0.6, texture_seed_) + 0.3 * valueNoise(p, 0.12, texture_seed_ + 1) +
                     0.2 * valueNoise(p, 0.02, texture_seed_ + 2);
    return 0.42 + 0.36 * n;
  }
  const double n = 0.6 * valueNoise(p, 0.3, texture_seed_ + 7) + 0.4 * valueNoise(p, 0.05, texture_seed_ + 8);
  return 0.18 + 0.25 * n;
}

CameraFrame CameraEmulator::render(const CameraPose& pose) const {
  const CameraIntrinsics& in = intrinsics_;
  CameraFrame f;
  f.width_px = in.width_px;
  f.height_px = in.height_px;
  f.pose = pose;
  f.grey.assign(static_cast<std::size_t>(in.width_px) * in.height_px, 0);
  f.mask.assign(f.grey.size(), 0);
  const Vec3 a = pose.axis_unit.normalized();
  Vec3 up = pose.up_unit - pose.up_unit.dot(a) * a;
  if (up.norm() < 1e-9) up = (std::abs(a.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitY()) - a * (std::abs(a.z()) < 0.9 ? a.z() : a.y());
  up.normalize();
  const Vec3 right = a.cross(up);
  const double tan_h = std::tan(in.half_fov_rad);
  const double half_w = 0.5 * in.width_px;
  std::map<std::uint32_t, std::uint32_t> crack_pixels;
  const int bs = in.block_px;
  for (int by = 0; by < in.height_px; by += bs) {
    for (int bx = 0; bx < in.width_px; bx += bs) {
      const double cx = bx + 0.5 * std::min(bs, in.width_px - bx), cy = by + 0.5 * std::min(bs, in.height_px - by);
      const double px = (cx - half_w) / half_w * tan_h;
      const double py = (0.5 * in.height_px - cy) / half_w * tan_h;
      const Vec3 dir = (a + px * right + py * up).normalized();
      const RayHit hit = world_.raycast(pose.position_enu_m, dir, in.max_range_m);
      ++f.rays;
      double intensity;
      int crack = -1;
      if (!hit.hit) {
        intensity = kSkyHorizon + (kSkyTop - kSkyHorizon) * std::max(0.0, dir.z());
      } else {
        const double lambert = std::max(0.0, hit.normal_enu.dot(sunDirection()));
        const double headlight = 0.2 * std::abs(hit.normal_enu.dot(dir));
        double alb = albedo(hit);
        if (hit.tag == SurfaceTag::kInfrastructure) crack = crackAt(hit.triangle, hit.point_enu_m);
        if (crack >= 0) alb *= 0.18;
        intensity = alb * (kAmbient + 0.65 * lambert + headlight);
      }
      const auto g = static_cast<std::uint8_t>(std::clamp(std::lround(intensity * 255.0), 0L, 255L));
      for (int y = by; y < std::min(by + bs, in.height_px); ++y)
        for (int x = bx; x < std::min(bx + bs, in.width_px); ++x) {
          const std::size_t idx = static_cast<std::size_t>(y) * in.width_px + x;
          f.grey[idx] = g;
          if (crack >= 0) {
            f.mask[idx] = 255;
            ++crack_pixels[static_cast<std::uint32_t>(crack)];
          }
        }
    }
  }
  for (const auto& [id, n] : crack_pixels) f.cracks.push_back({cracks_[id].id, n});
  return f;
}

CameraFrame CameraEmulator::render(const CameraPose& pose, const VoxelGrid& grid, std::span<const VoxelFace> faces,
                                   const ViewParams& view) const {
  CameraFrame f = render(pose);
  f.faces_covered = facesCoveredByPicture(grid, faces, pose.position_enu_m, pose.axis_unit.normalized(), view);
  return f;
}

Result<bool> writePgm(const std::string& path, int width_px, int height_px, std::span<const std::uint8_t> pixels) {
  if (width_px <= 0 || height_px <= 0 || pixels.size() != static_cast<std::size_t>(width_px) * height_px)
    return Result<bool>::failure("image size does not match its pixels");
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Result<bool>::failure("cannot open " + path);
  out << "P5\n" << width_px << " " << height_px << "\n255\n";
  out.write(reinterpret_cast<const char*>(pixels.data()), static_cast<std::streamsize>(pixels.size()));
  if (!out) return Result<bool>::failure("write failed: " + path);
  return Result<bool>::success(true);
}

}  // namespace gatsbi::sitl
