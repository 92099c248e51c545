#pragma once
// A polyline of fixed capacity (ENU metres): allocated once, never grows.
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "core/motion/geometry.hpp"

namespace gatsbi::motion {

class Waypoints {
 public:
  explicit Waypoints(std::int32_t capacity) : points_(static_cast<std::size_t>(capacity > 0 ? capacity : 1)) {}

  void clear() { size_ = 0; }
  // False (and unchanged) when full.
  bool push(const Vec3& p) {
    if (size_ >= capacity()) return false;
    points_[static_cast<std::size_t>(size_++)] = p;
    return true;
  }
  bool assign(std::span<const Vec3> pts) {
    if (static_cast<std::int64_t>(pts.size()) > capacity()) return false;
    size_ = 0;
    for (const Vec3& p : pts) points_[static_cast<std::size_t>(size_++)] = p;
    return true;
  }
  void resize(std::int32_t n) { size_ = n < 0 ? 0 : (n > capacity() ? capacity() : n); }
  // Last point first.
  void reverse() {
    for (std::int32_t i = 0, j = size_ - 1; i < j; ++i, --j) std::swap(points_[static_cast<std::size_t>(i)], points_[static_cast<std::size_t>(j)]);
  }

  std::int32_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::int32_t capacity() const { return static_cast<std::int32_t>(points_.size()); }
  Vec3& operator[](std::int32_t i) { return points_[static_cast<std::size_t>(i)]; }
  const Vec3& operator[](std::int32_t i) const { return points_[static_cast<std::size_t>(i)]; }
  std::span<const Vec3> points() const { return {points_.data(), static_cast<std::size_t>(size_)}; }

  double lengthM() const {
    double l = 0.0;
    for (std::int32_t i = 1; i < size_; ++i) l += distance(points_[static_cast<std::size_t>(i - 1)], points_[static_cast<std::size_t>(i)]);
    return l;
  }

 private:
  std::vector<Vec3> points_;
  std::int32_t size_ = 0;
};

inline double polylineLengthM(std::span<const Vec3> pts) {
  double l = 0.0;
  for (std::size_t i = 1; i < pts.size(); ++i) l += distance(pts[i - 1], pts[i]);
  return l;
}

}  // namespace gatsbi::motion
