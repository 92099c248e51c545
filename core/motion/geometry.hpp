#pragma once
// Small value types of the motion module. Every position is in the local ENU frame, metres.
#include <cmath>

namespace gatsbi::motion {

struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(const Vec3& a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(double s, const Vec3& a) { return {a.x * s, a.y * s, a.z * s}; }
inline bool operator==(const Vec3& a, const Vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double squaredNorm(const Vec3& a) { return dot(a, a); }
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline double distance(const Vec3& a, const Vec3& b) { return norm(a - b); }
inline double squaredDistance(const Vec3& a, const Vec3& b) { return squaredNorm(a - b); }
inline bool isFinite(const Vec3& a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }
inline Vec3 lerp(const Vec3& a, const Vec3& b, double t) { return a + (b - a) * t; }

// Axis-aligned box, closed on both ends (a point on the max face is inside).
struct Aabb {
  Vec3 min_m;
  Vec3 max_m;

  bool valid() const {
    return isFinite(min_m) && isFinite(max_m) && min_m.x < max_m.x && min_m.y < max_m.y && min_m.z < max_m.z;
  }
  bool contains(const Vec3& p) const {
    return p.x >= min_m.x && p.x <= max_m.x && p.y >= min_m.y && p.y <= max_m.y && p.z >= min_m.z &&
           p.z <= max_m.z;
  }
  Vec3 extent() const { return max_m - min_m; }
  double volume() const {
    const Vec3 e = extent();
    return e.x * e.y * e.z;
  }
};

}  // namespace gatsbi::motion
