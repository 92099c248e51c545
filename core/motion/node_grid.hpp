#pragma once
// Nearest-neighbour index for the RRT* tree: a uniform grid of buckets over the planning bounds.
// Queries visit shells of buckets outwards and stop once no closer point can exist. The bucket
// size follows the tree: whenever the node count has grown by half, the grid is rebuilt with
// buckets sized for the density of the points added since the previous rebuild (after a first
// solution they all fall in the informed ellipsoid), and every point is packed in bucket order (a counting sort: contiguous memory
// per bucket, so a query streams through it); points inserted after a rebuild go to an intrusive
// list per bucket until the next one. Insertion is amortised O(1), nothing is allocated, and a
// query touches a few dozen buckets whether the tree holds 50 or 50 000 nodes. Shells are clipped
// to the buckets of the points' bounding box (empty buckets beyond it are never visited), which
// keeps a query from a region the tree has not reached yet cheap.
//
// Memory: all in the constructor, for max_points (positions, packed copy, list links and
// 4 x max_points buckets: ~48 bytes per point). Deterministic: ties are broken by id.
#include <cstdint>
#include <span>
#include <vector>

#include "core/motion/geometry.hpp"

namespace gatsbi::motion {

class NodeGrid {
 public:
  explicit NodeGrid(std::int32_t max_points);

  void reset(const Aabb& bounds_m);
  // Ids are assigned in insertion order 0, 1, 2, ...; false when full.
  bool insert(const Vec3& p_m);
  std::int32_t size() const { return size_; }
  std::int32_t capacity() const { return static_cast<std::int32_t>(pos_.size()); }
  const Vec3& position(std::int32_t id) const { return pos_[static_cast<std::size_t>(id)]; }

  // Closest point (-1 when empty).
  std::int32_t nearest(const Vec3& q_m) const;
  // Up to k closest points, nearest first, into ids / dist_sq (each of size >= k); returns the count.
  std::int32_t nearestK(const Vec3& q_m, std::int32_t k, std::int32_t* ids, double* dist_sq) const;

  std::uint64_t bucketsVisited() const { return buckets_visited_; }

 private:
  void rebuild();
  std::int64_t bucketOf(std::int32_t i, std::int32_t j, std::int32_t k) const {
    return i + static_cast<std::int64_t>(nx_) * (j + static_cast<std::int64_t>(ny_) * k);
  }
  void cellOf(const Vec3& p, std::int32_t& i, std::int32_t& j, std::int32_t& k) const;
  // Visits the shell of buckets at Chebyshev distance `ring` around (ci, cj, ck), clipped to the
  // buckets [lo, hi] (per axis) that can hold a point.
  template <typename Skip, typename F>
  void forShell(std::int32_t ci, std::int32_t cj, std::int32_t ck, std::int32_t ring, const std::int32_t* lo,
                const std::int32_t* hi, Skip&& skip, F&& f) const;

  Aabb bounds_;
  struct Packed {
    Vec3 p;
    std::int32_t id;
  };
  std::vector<Vec3> pos_;
  std::vector<std::int32_t> next_;
  std::vector<std::int32_t> head_;          // list of points inserted since the last rebuild
  std::vector<std::int32_t> bucket_start_;  // packed_[bucket_start_[b] .. bucket_start_[b + 1])
  std::vector<Packed> packed_;
  std::int32_t size_ = 0;
  std::int32_t nx_ = 1, ny_ = 1, nz_ = 1;
  double cell_m_ = 1.0;
  double inv_cell_ = 1.0;
  std::int32_t rebuild_at_ = 0;
  std::int32_t recent_from_ = 0;  // first id inserted since the last rebuild
  // Bounding box of every point inserted since reset(): no bucket outside it holds a point, so a
  // query far from the tree (a sample in a region it has not reached) skips the empty shells.
  Vec3 points_lo_m_;
  Vec3 points_hi_m_;
  mutable std::uint64_t buckets_visited_ = 0;
};

}  // namespace gatsbi::motion
