#pragma once
// The authority the fast checker is tested against: FCL (with libccd) on an OcTree.
//
// FCL and OctoMap treat unmapped space as free. This adapter does not hand FCL the map's own
// tree: build() makes a private octomap::OcTree in which every blocked voxel (occupied OR
// unknown) of the planning bounds, padded by the collision radius, is an occupied leaf, so FCL's
// "free" means known free. The vehicle is an fcl::Sphere (a point) or an fcl::Capsule (a segment:
// the swept sphere) of radius body + margin. FCL's shared_ptr geometry and the tree stay inside
// (pimpl): the adapter owns them and nothing FCL leaks through this header.
//
// libccd's default iteration limit is effectively unbounded; every query here runs with the
// explicit limits of FclSolverLimits (GJK/MPR iterations and tolerances on the solver object,
// the same tolerance in the request).
//
// Memory: build() allocates (OctoMap allocates a heap object per node); queries allocate inside
// FCL too. This is a verification and benchmarking tool, not the planner's hot path.
#include <cstdint>
#include <memory>

#include "core/motion/collision_checker.hpp"
#include "core/motion/geometry.hpp"
#include "core/motion/occupancy.hpp"

namespace gatsbi::motion {

struct FclSolverLimits {
  std::uint32_t max_collision_iterations = 100;
  double collision_tolerance = 1e-6;
  std::uint32_t max_distance_iterations = 100;
  double distance_tolerance = 1e-6;
};

class FclChecker {
 public:
  explicit FclChecker(const VehicleShape& vehicle, const FclSolverLimits& limits = {});
  ~FclChecker();
  FclChecker(const FclChecker&) = delete;
  FclChecker& operator=(const FclChecker&) = delete;

  CheckerStatus build(const OccupancyView& view, const Aabb& bounds_m);
  bool built() const;
  const Aabb& bounds() const { return bounds_; }

  // A sphere at p touches no blocked voxel (and p is inside the bounds).
  bool pointFree(const Vec3& p_m) const;
  // The capsule a-b touches no blocked voxel (and both ends are inside the bounds).
  bool segmentFree(const Vec3& a_m, const Vec3& b_m) const;
  // Spheres every step_m along a-b (ends included): the classic discretised motion check.
  bool segmentFreeSampled(const Vec3& a_m, const Vec3& b_m, double step_m) const;

  std::int64_t blockedVoxels() const { return blocked_voxels_; }
  std::uint64_t queries() const { return queries_; }

 private:
  CheckerStatus buildTree(const OccupancyView& view, const Aabb& bounds_m);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  VehicleShape vehicle_;
  FclSolverLimits limits_;
  Aabb bounds_;
  std::int64_t blocked_voxels_ = 0;
  mutable std::uint64_t queries_ = 0;
};

}  // namespace gatsbi::motion
