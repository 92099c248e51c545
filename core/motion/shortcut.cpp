#include "core/motion/shortcut.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::motion {

namespace {
constexpr double kGainM = 1e-6;
}

PathShortener::PathShortener(const ShortcutConfig& config, const CollisionChecker& checker)
    : config_(config),
      checker_(checker),
      rng_(config.seed),
      scratch_(std::max(config.max_points, 2)),
      cumulative_(static_cast<std::size_t>(std::max(config.max_points, 2))),
      dirty_(static_cast<std::size_t>(std::max(config.max_points, 2))) {}

bool PathShortener::stop() const {
  // Latched: once the budget or the cap is spent it stays spent, so neither is polled (nor the
  // budget's clock read) again in this call.
  if (!stopped_ && ((config_.max_work != 0 && checks_ >= config_.max_work) || budget_->exhausted())) stopped_ = true;
  return stopped_;
}

bool PathShortener::check(const Vec3& a, const Vec3& b) {
  ++checks_;
  budget_->charge(1);
  return checker_.segmentFree(a, b);
}

void PathShortener::reduceVertices(Waypoints& path) {
  const std::int32_t n = path.size();
  if (n < 3) return;
  scratch_.clear();
  scratch_.push(path[0]);
  std::int32_t i = 0;
  while (i < n - 1) {
    std::int32_t next = i + 1;  // the existing edge is known to be free
    for (std::int32_t j = n - 1; j > i + 1; --j) {
      if (stop()) {
        stopped_ = true;
        break;
      }
      if (check(path[i], path[j])) {
        next = j;
        break;
      }
    }
    if (stopped_) {
      // Keep the rest as it is.
      for (std::int32_t r = i + 1; r < n; ++r) scratch_.push(path[r]);
      break;
    }
    scratch_.push(path[next]);
    i = next;
  }
  path.assign(scratch_.points());
}

bool PathShortener::randomShortcut(Waypoints& path) {
  const std::int32_t n = path.size();
  if (n < 3) return false;
  cumulative_[0] = 0.0;
  for (std::int32_t i = 1; i < n; ++i) cumulative_[static_cast<std::size_t>(i)] = cumulative_[static_cast<std::size_t>(i - 1)] + distance(path[i - 1], path[i]);
  const double total = cumulative_[static_cast<std::size_t>(n - 1)];
  if (total <= 0.0) return false;
  double s1 = rng_.unit() * total, s2 = rng_.unit() * total;
  if (s1 > s2) std::swap(s1, s2);
  const auto segmentAt = [&](double s) {
    const auto it = std::upper_bound(cumulative_.begin(), cumulative_.begin() + n, s);
    return std::clamp(static_cast<std::int32_t>(it - cumulative_.begin()) - 1, 0, n - 2);
  };
  const std::int32_t i1 = segmentAt(s1), i2 = segmentAt(s2);
  if (i1 == i2) return false;
  const auto pointAt = [&](std::int32_t seg, double s) {
    const double l = cumulative_[static_cast<std::size_t>(seg + 1)] - cumulative_[static_cast<std::size_t>(seg)];
    const double t = l > 0.0 ? std::clamp((s - cumulative_[static_cast<std::size_t>(seg)]) / l, 0.0, 1.0) : 0.0;
    return lerp(path[seg], path[seg + 1], t);
  };
  const Vec3 q1 = pointAt(i1, s1), q2 = pointAt(i2, s2);
  if (distance(q1, q2) >= (s2 - s1) - kGainM) return false;
  const bool keep_q1 = distance(q1, path[i1]) > kGainM;
  const bool keep_q2 = distance(q2, path[i2 + 1]) > kGainM;
  const std::int32_t new_n = (i1 + 1) + (keep_q1 ? 1 : 0) + (keep_q2 ? 1 : 0) + (n - i2 - 1);
  if (new_n > std::min(scratch_.capacity(), path.capacity())) return false;
  if (!check(q1, q2)) return false;
  scratch_.clear();
  for (std::int32_t i = 0; i <= i1; ++i) scratch_.push(path[i]);
  if (keep_q1) scratch_.push(q1);
  if (keep_q2) scratch_.push(q2);
  for (std::int32_t i = i2 + 1; i < n; ++i) scratch_.push(path[i]);
  path.assign(scratch_.points());
  return true;
}

PathShortener::Pull PathShortener::pullTowardsChord(const Vec3& a, const Vec3& v, const Vec3& b, int bisections) {
  Pull r;
  r.point = v;
  const Vec3 ab = b - a;
  const double l2 = squaredNorm(ab);
  const double t = l2 > 0.0 ? std::clamp(dot(v - a, ab) / l2, 0.0, 1.0) : 0.0;
  const Vec3 m = a + ab * t;
  if (distance(v, m) < kGainM) return r;
  r.tried = true;
  // The largest step towards the chord that keeps both edges free: the full step first, then
  // bisection (the vertex ends up against the inflated obstacle that holds the corner).
  if (check(a, m) && check(m, b)) {
    r.point = m;
    r.full = true;
    return r;
  }
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < bisections && !stop(); ++it) {
    const double mid = 0.5 * (lo + hi);
    const Vec3 c = lerp(v, m, mid);
    if (check(a, c) && check(c, b)) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  if (lo > 0.0) r.point = lerp(v, m, lo);
  return r;
}

bool PathShortener::pullVertices(Waypoints& path) {
  constexpr int kBisections = 5;
  bool gained = false;
  for (std::int32_t i = 1; i + 1 < path.size(); ++i) {
    if (stop()) return gained;
    const Vec3 a = path[i - 1], v = path[i], b = path[i + 1];
    const Pull p = pullTowardsChord(a, v, b, kBisections);
    if (!p.tried) continue;
    // The full step always goes; a partial one only when it gains.
    if (p.full || distance(a, p.point) + distance(p.point, b) < distance(a, v) + distance(v, b) - kGainM) {
      path[i] = p.point;
      gained = true;
    }
  }
  return gained;
}

void PathShortener::refineCorners(Waypoints& path) {
  // Two more vertices on the edges next to every corner (on the edges: still free, same
  // length); pulling them afterwards turns a sharp corner into a tighter, rounder one.
  const std::int32_t n = path.size();
  if (n < 3 || 3 * n - 4 > std::min(scratch_.capacity(), path.capacity())) return;
  scratch_.clear();
  scratch_.push(path[0]);
  for (std::int32_t i = 1; i + 1 < n; ++i) {
    const Vec3 a = path[i - 1], v = path[i], b = path[i + 1];
    const double da = distance(a, v), db = distance(v, b);
    if (da > 4 * kGainM) scratch_.push(lerp(v, a, std::min(0.3, 1.0 / da)));
    scratch_.push(v);
    if (db > 4 * kGainM) scratch_.push(lerp(v, b, std::min(0.3, 1.0 / db)));
  }
  scratch_.push(path[n - 1]);
  path.assign(scratch_.points());
}

void PathShortener::pullUntilStill(Waypoints& path) {
  for (std::int32_t p = 0; p < config_.pull_passes && !stop(); ++p) {
    if (!pullVertices(path)) break;
  }
}

bool PathShortener::subdivide(Waypoints& path, double spacing_m) {
  // Points on the edges: every edge stays free and the length stays the same. When the capacity
  // would overflow, the spacing grows until it fits.
  const std::int32_t n = path.size();
  const std::int32_t cap = std::min(scratch_.capacity(), path.capacity());
  if (n < 2 || !(spacing_m > 0.0)) return false;
  const auto countAt = [&](double s) {
    std::int64_t total = 1;
    for (std::int32_t i = 0; i + 1 < n; ++i) total += std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(distance(path[i], path[i + 1]) / s)));
    return total;
  };
  constexpr int kGrowSteps = 64;
  for (int g = 0; g < kGrowSteps && countAt(spacing_m) > cap; ++g) spacing_m *= 1.25;
  if (countAt(spacing_m) > cap) return false;
  scratch_.clear();
  scratch_.push(path[0]);
  for (std::int32_t i = 0; i + 1 < n; ++i) {
    const std::int32_t pieces = std::max<std::int32_t>(1, static_cast<std::int32_t>(std::ceil(distance(path[i], path[i + 1]) / spacing_m)));
    for (std::int32_t k = 1; k < pieces; ++k) scratch_.push(lerp(path[i], path[i + 1], static_cast<double>(k) / pieces));
    scratch_.push(path[i + 1]);
  }
  path.assign(scratch_.points());
  return true;
}

double PathShortener::tightenPass(Waypoints& path) {
  // Like pullVertices, but only for vertices whose neighbourhood changed since they were last
  // tried: near convergence most vertices rest against an obstacle and cost nothing.
  constexpr int kBisections = 6;
  double gain = 0.0;
  for (std::int32_t i = 1; i + 1 < path.size(); ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (dirty_[u] == 0) continue;
    if (stop()) return gain;
    dirty_[u] = 0;
    const Vec3 a = path[i - 1], v = path[i], b = path[i + 1];
    const Pull p = pullTowardsChord(a, v, b, kBisections);
    if (!p.tried) continue;
    const double old_len = distance(a, v) + distance(v, b);
    const double new_len = distance(a, p.point) + distance(p.point, b);
    if (new_len < old_len - kGainM) {
      path[i] = p.point;
      gain += old_len - new_len;
      dirty_[u - 1] = 1;
      dirty_[u + 1] = 1;
    }
  }
  return gain;
}

void PathShortener::dropRedundant(Waypoints& path) {
  // One check per interior vertex: drop it when the last kept vertex sees the next one (shorter
  // or equal by the triangle inequality).
  const std::int32_t n = path.size();
  if (n < 3) return;
  scratch_.clear();
  scratch_.push(path[0]);
  for (std::int32_t i = 1; i + 1 < n; ++i) {
    const Vec3& last = scratch_[scratch_.size() - 1];
    if (!stop() && check(last, path[i + 1])) continue;
    scratch_.push(path[i]);
  }
  scratch_.push(path[n - 1]);
  path.assign(scratch_.points());
}

void PathShortener::tighten(Waypoints& path, ShortcutResult& r) {
  double spacing_m = 2.0 * checker_.resolutionM();
  for (std::int32_t level = 0; level < config_.tighten_levels && !stop(); ++level, spacing_m *= 0.5) {
    if (!subdivide(path, spacing_m)) break;
    for (std::int32_t i = 0; i < path.size(); ++i) dirty_[static_cast<std::size_t>(i)] = 1;
    // Each pass gains at least the tolerance or ends the level; the cap is only a backstop.
    constexpr std::int32_t kMaxPassesPerLevel = 1000;
    for (std::int32_t pass = 0; pass < kMaxPassesPerLevel && !stop(); ++pass) {
      const double gain = tightenPass(path);
      ++r.tighten_passes;
      if (gain < config_.tighten_tolerance_m) break;
    }
    if (!stop()) dropRedundant(path);
    for (std::int32_t a = 0; a < config_.random_attempts && !stop(); ++a) randomShortcut(path);
  }
}

ShortcutResult PathShortener::shorten(Waypoints& path, exec::Budget& budget) {
  budget_ = &budget;
  checks_ = 0;
  stopped_ = false;
  rng_.reseed(config_.seed);
  ShortcutResult r;
  r.before_m = path.lengthM();
  r.points_before = path.size();
  reduceVertices(path);
  for (std::int32_t round = 0; round < config_.rounds && !stop(); ++round) {
    const double before = path.lengthM();
    for (std::int32_t a = 0; a < config_.random_attempts && !stop(); ++a) randomShortcut(path);
    pullUntilStill(path);
    if (!stop()) reduceVertices(path);
    if (!stop() && round < 2) refineCorners(path);  // twice is enough: more only adds points
    pullUntilStill(path);
    if (!stop()) reduceVertices(path);
    if (path.lengthM() >= before - kGainM) break;
  }
  r.before_tighten_m = path.lengthM();
  if (config_.tighten && !stop()) tighten(path, r);
  r.after_m = path.lengthM();
  r.points_after = path.size();
  r.checks = checks_;
  r.stopped_by_budget = stop();
  return r;
}

}  // namespace gatsbi::motion
