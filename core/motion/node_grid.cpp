#include "core/motion/node_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gatsbi::motion {

namespace {
constexpr std::int64_t kMinBuckets = 64;
constexpr std::int32_t kFirstRebuild = 128;
constexpr std::int64_t kBucketsPerPoint = 4;  // bucket capacity: dense regions get small buckets
}  // namespace

NodeGrid::NodeGrid(std::int32_t max_points)
    : pos_(static_cast<std::size_t>(std::max(max_points, 1))),
      next_(static_cast<std::size_t>(std::max(max_points, 1)), -1),
      head_(static_cast<std::size_t>(std::max<std::int64_t>(kMinBuckets, kBucketsPerPoint * static_cast<std::int64_t>(max_points) + 1)), -1),
      bucket_start_(head_.size() + 1, 0),
      packed_(static_cast<std::size_t>(std::max(max_points, 1))) {}

void NodeGrid::reset(const Aabb& bounds_m) {
  bounds_ = bounds_m;
  size_ = 0;
  rebuild_at_ = kFirstRebuild;
  recent_from_ = 0;
  rebuild();
}

void NodeGrid::rebuild() {
  const std::int64_t cap = static_cast<std::int64_t>(head_.size());
  const Vec3 e = bounds_.extent();
  const double ex = std::max(e.x, 1e-6), ey = std::max(e.y, 1e-6), ez = std::max(e.z, 1e-6);
  // Size the buckets for the density of the points added since the last rebuild (the current
  // sampling distribution: after a first solution, the informed ellipsoid, much denser than the
  // bounds on average): about one of them per bucket, as far as the bucket capacity allows.
  double s = std::cbrt(ex * ey * ez / static_cast<double>(kMinBuckets));
  const std::int32_t recent = size_ - recent_from_;
  if (recent >= static_cast<std::int32_t>(kMinBuckets)) {
    Vec3 lo = pos_[static_cast<std::size_t>(recent_from_)], hi = lo;
    for (std::int32_t id = recent_from_ + 1; id < size_; ++id) {
      const Vec3& p = pos_[static_cast<std::size_t>(id)];
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
    // Thin boxes (a flat corridor) are measured at least one bucket thick.
    const double guess = std::cbrt(ex * ey * ez / static_cast<double>(std::max(size_, 1)));
    const double vol = std::max(hi.x - lo.x, guess) * std::max(hi.y - lo.y, guess) * std::max(hi.z - lo.z, guess);
    s = std::min(std::cbrt(vol / recent), guess);
  }
  recent_from_ = size_;
  for (int guard = 0; guard < 200; ++guard) {
    const auto n = [&](double ext) { return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(ext / s))); };
    const std::int64_t total = n(ex) * n(ey) * n(ez);
    if (total <= cap) {
      nx_ = static_cast<std::int32_t>(n(ex)), ny_ = static_cast<std::int32_t>(n(ey)), nz_ = static_cast<std::int32_t>(n(ez));
      break;
    }
    s *= 1.1;
  }
  cell_m_ = s;
  inv_cell_ = 1.0 / s;
  const std::int64_t total = static_cast<std::int64_t>(nx_) * ny_ * nz_;
  std::fill(head_.begin(), head_.begin() + total, -1);
  // Counting sort of every point by bucket.
  std::fill(bucket_start_.begin(), bucket_start_.begin() + total + 1, 0);
  for (std::int32_t id = 0; id < size_; ++id) {
    std::int32_t i, j, k;
    cellOf(pos_[static_cast<std::size_t>(id)], i, j, k);
    const std::int64_t b = bucketOf(i, j, k);
    next_[static_cast<std::size_t>(id)] = static_cast<std::int32_t>(b);  // bucket, until placed
    ++bucket_start_[static_cast<std::size_t>(b + 1)];
  }
  for (std::int64_t b = 0; b < total; ++b) bucket_start_[static_cast<std::size_t>(b + 1)] += bucket_start_[static_cast<std::size_t>(b)];
  for (std::int32_t id = 0; id < size_; ++id) {
    const auto b = static_cast<std::size_t>(next_[static_cast<std::size_t>(id)]);
    // bucket_start_[b] is the next free slot of bucket b while placing; restored below.
    packed_[static_cast<std::size_t>(bucket_start_[b]++)] = {pos_[static_cast<std::size_t>(id)], id};
    next_[static_cast<std::size_t>(id)] = -1;
  }
  for (std::int64_t b = total; b > 0; --b) bucket_start_[static_cast<std::size_t>(b)] = bucket_start_[static_cast<std::size_t>(b - 1)];
  bucket_start_[0] = 0;
}

void NodeGrid::cellOf(const Vec3& p, std::int32_t& i, std::int32_t& j, std::int32_t& k) const {
  const auto c = [&](double v, double lo, std::int32_t n) {
    const double f = std::floor((v - lo) * inv_cell_);
    if (!(f >= 0.0)) return 0;
    return f >= n - 1 ? n - 1 : static_cast<std::int32_t>(f);
  };
  i = c(p.x, bounds_.min_m.x, nx_);
  j = c(p.y, bounds_.min_m.y, ny_);
  k = c(p.z, bounds_.min_m.z, nz_);
}

bool NodeGrid::insert(const Vec3& p_m) {
  if (size_ >= capacity()) return false;
  const std::int32_t id = size_++;
  pos_[static_cast<std::size_t>(id)] = p_m;
  if (id == 0) {
    points_lo_m_ = p_m;
    points_hi_m_ = p_m;
  } else {
    points_lo_m_ = {std::min(points_lo_m_.x, p_m.x), std::min(points_lo_m_.y, p_m.y), std::min(points_lo_m_.z, p_m.z)};
    points_hi_m_ = {std::max(points_hi_m_.x, p_m.x), std::max(points_hi_m_.y, p_m.y), std::max(points_hi_m_.z, p_m.z)};
  }
  if (size_ >= rebuild_at_) {
    rebuild();
    rebuild_at_ = rebuild_at_ > std::numeric_limits<std::int32_t>::max() / 3 * 2 ? std::numeric_limits<std::int32_t>::max()
                                                                                 : rebuild_at_ + rebuild_at_ / 2;
    return true;  // rebuild() placed it
  }
  std::int32_t i, j, k;
  cellOf(p_m, i, j, k);
  const std::int64_t b = bucketOf(i, j, k);
  next_[static_cast<std::size_t>(id)] = head_[static_cast<std::size_t>(b)];
  head_[static_cast<std::size_t>(b)] = id;
  return true;
}

template <typename Skip, typename F>
void NodeGrid::forShell(std::int32_t ci, std::int32_t cj, std::int32_t ck, std::int32_t ring, const std::int32_t* lo,
                        const std::int32_t* hi, Skip&& skip, F&& f) const {
  const auto visit = [&](std::int32_t i, std::int32_t j, std::int32_t k) {
    if (skip(i, j, k)) return;
    ++buckets_visited_;
    const auto b = static_cast<std::size_t>(bucketOf(i, j, k));
    const std::int32_t end = bucket_start_[b + 1];
    for (std::int32_t s = bucket_start_[b]; s < end; ++s) f(packed_[static_cast<std::size_t>(s)].id, packed_[static_cast<std::size_t>(s)].p);
    for (std::int32_t id = head_[b]; id >= 0; id = next_[static_cast<std::size_t>(id)]) f(id, pos_[static_cast<std::size_t>(id)]);
  };
  if (ring == 0) {
    if (ci >= lo[0] && ci <= hi[0] && cj >= lo[1] && cj <= hi[1] && ck >= lo[2] && ck <= hi[2]) visit(ci, cj, ck);
    return;
  }
  const std::int32_t i0 = std::max(ci - ring, lo[0]), i1 = std::min(ci + ring, hi[0]);
  const std::int32_t j0 = std::max(cj - ring, lo[1]), j1 = std::min(cj + ring, hi[1]);
  const std::int32_t k0 = std::max(ck - ring, lo[2]), k1 = std::min(ck + ring, hi[2]);
  for (std::int32_t k = k0; k <= k1; ++k) {
    const bool kface = k == ck - ring || k == ck + ring;
    for (std::int32_t j = j0; j <= j1; ++j) {
      const bool jface = j == cj - ring || j == cj + ring;
      if (kface || jface) {
        for (std::int32_t i = i0; i <= i1; ++i) visit(i, j, k);
      } else {
        if (ci - ring >= lo[0] && ci - ring <= hi[0]) visit(ci - ring, j, k);
        if (ci + ring <= hi[0] && ci + ring >= lo[0]) visit(ci + ring, j, k);
      }
    }
  }
}

std::int32_t NodeGrid::nearest(const Vec3& q_m) const {
  std::int32_t best = -1;
  nearestK(q_m, 1, &best, nullptr);
  return best;
}

std::int32_t NodeGrid::nearestK(const Vec3& q_m, std::int32_t k, std::int32_t* ids, double* dist_sq) const {
  if (size_ == 0 || k <= 0) return 0;
  double local_d2 = 0.0;
  double* d2 = dist_sq != nullptr ? dist_sq : &local_d2;
  if (dist_sq == nullptr) k = 1;
  std::int32_t ci, cj, ck;
  cellOf(q_m, ci, cj, ck);
  // Distance from q to the faces of its own bucket; a point in shell `ring` is at least
  // (ring - 1) * cell + face away. Points outside the grid are handled by the clamp correction.
  const Vec3 qc{std::clamp(q_m.x, bounds_.min_m.x, bounds_.max_m.x), std::clamp(q_m.y, bounds_.min_m.y, bounds_.max_m.y),
                std::clamp(q_m.z, bounds_.min_m.z, bounds_.max_m.z)};
  const double outside = distance(q_m, qc);
  const auto faceGap = [&](double v, double lo, std::int32_t c) {
    const double a = v - (lo + c * cell_m_);
    return std::max(0.0, std::min(a, cell_m_ - a));
  };
  const double face = std::min({faceGap(qc.x, bounds_.min_m.x, ci), faceGap(qc.y, bounds_.min_m.y, cj), faceGap(qc.z, bounds_.min_m.z, ck)});
  std::int32_t count = 0;
  // Only the buckets of the points' bounding box can hold a point: rings that do not reach it are
  // empty, and rings beyond its far corner hold nothing more.
  std::int32_t lo[3], hi[3];
  cellOf(points_lo_m_, lo[0], lo[1], lo[2]);
  cellOf(points_hi_m_, hi[0], hi[1], hi[2]);
  const std::int32_t c[3] = {ci, cj, ck};
  std::int32_t first_ring = 0, max_ring = 0;
  for (int a = 0; a < 3; ++a) {
    first_ring = std::max({first_ring, lo[a] - c[a], c[a] - hi[a]});
    max_ring = std::max({max_ring, hi[a] - c[a], c[a] - lo[a]});
  }
  for (std::int32_t ring = first_ring; ring <= max_ring; ++ring) {
    if (ring > 0 && count == k) {
      const double lb = (ring - 1) * cell_m_ + face - outside;
      if (lb > 0.0 && lb * lb > d2[count - 1]) break;
    }
    // Within a shell, buckets whose box is farther than the k-th best so far are skipped.
    const auto skip = [&](std::int32_t i, std::int32_t j, std::int32_t kk) {
      if (count < k) return false;
      const auto gap = [&](double v, double lo, std::int32_t c) {
        const double b0 = lo + c * cell_m_;
        return std::max({0.0, b0 - v, v - (b0 + cell_m_)});
      };
      const double gx = gap(q_m.x, bounds_.min_m.x, i), gy = gap(q_m.y, bounds_.min_m.y, j), gz = gap(q_m.z, bounds_.min_m.z, kk);
      return gx * gx + gy * gy + gz * gz > d2[count - 1];
    };
    forShell(ci, cj, ck, ring, lo, hi, skip, [&](std::int32_t id, const Vec3& pt) {
      const double d = squaredDistance(q_m, pt);
      if (count == k && (d > d2[count - 1] || (d == d2[count - 1] && id > ids[count - 1]))) return;
      std::int32_t p = count < k ? count++ : count - 1;
      while (p > 0 && (d2[p - 1] > d || (d2[p - 1] == d && ids[p - 1] > id))) {
        d2[p] = d2[p - 1];
        ids[p] = ids[p - 1];
        --p;
      }
      d2[p] = d;
      ids[p] = id;
    });
  }
  return count;
}

}  // namespace gatsbi::motion
