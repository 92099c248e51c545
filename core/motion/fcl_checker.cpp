#include "core/motion/fcl_checker.hpp"

#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/detail/gjk_solver_libccd.h>
#include <octomap/OcTree.h>

#include <cmath>

namespace gatsbi::motion {

struct FclChecker::Impl {
  std::shared_ptr<octomap::OcTree> tree;
  std::unique_ptr<fcl::OcTreed> fcl_tree;
  fcl::detail::GJKSolver_libccdd solver;
  fcl::CollisionRequestd request;

  // An exception inside FCL counts as a collision (the conservative answer).
  bool collides(const fcl::CollisionGeometryd& shape, const fcl::Transform3d& tf) const {
    try {
      fcl::CollisionResultd result;
      fcl::collide(fcl_tree.get(), fcl::Transform3d::Identity(), &shape, tf, &solver, request, result);
      return result.isCollision();
    } catch (...) {
      return true;
    }
  }
};

FclChecker::FclChecker(const VehicleShape& vehicle, const FclSolverLimits& limits)
    : impl_(std::make_unique<Impl>()), vehicle_(vehicle), limits_(limits) {
  impl_->solver.max_collision_iterations = limits.max_collision_iterations;
  impl_->solver.collision_tolerance = limits.collision_tolerance;
  impl_->solver.max_distance_iterations = limits.max_distance_iterations;
  impl_->solver.distance_tolerance = limits.distance_tolerance;
  impl_->request.num_max_contacts = 1;
  impl_->request.enable_contact = false;
  impl_->request.gjk_solver_type = fcl::GST_LIBCCD;
  impl_->request.gjk_tolerance = limits.collision_tolerance;
}

FclChecker::~FclChecker() = default;

bool FclChecker::built() const { return impl_->fcl_tree != nullptr; }

CheckerStatus FclChecker::build(const OccupancyView& view, const Aabb& bounds_m) {
  // OctoMap and FCL allocate and may throw; nothing escapes this adapter.
  try {
    return buildTree(view, bounds_m);
  } catch (...) {
    impl_->fcl_tree.reset();
    impl_->tree.reset();
    return CheckerStatus::kAllocationFailed;
  }
}

CheckerStatus FclChecker::buildTree(const OccupancyView& view, const Aabb& bounds_m) {
  impl_->fcl_tree.reset();
  impl_->tree.reset();
  blocked_voxels_ = 0;
  if (!bounds_m.valid()) return CheckerStatus::kInvalidBounds;
  const double r = view.resolutionM();
  if (!std::isfinite(r) || r <= 0.0) return CheckerStatus::kInvalidResolution;
  const double radius = vehicle_.collisionRadiusM();
  if (!std::isfinite(radius) || vehicle_.radius_m < 0.0 || vehicle_.margin_m < 0.0) return CheckerStatus::kInvalidVehicle;
  const std::int32_t pad = static_cast<std::int32_t>(std::ceil(radius / r)) + 1;
  const VoxelKey lo = voxelKeyOf(bounds_m.min_m, r);
  const VoxelKey hi = voxelKeyOf(bounds_m.max_m, r);
  auto tree = std::make_shared<octomap::OcTree>(r);
  const std::int32_t max_val = std::int32_t{1} << (tree->getTreeDepth() - 1);
  const float occupied_log_odds = tree->getClampingThresMaxLog();
  for (std::int32_t k = lo.k - pad; k <= hi.k + pad; ++k)
    for (std::int32_t j = lo.j - pad; j <= hi.j + pad; ++j)
      for (std::int32_t i = lo.i - pad; i <= hi.i + pad; ++i) {
        if (view.at({i, j, k}) == Occupancy::kFree) continue;
        if (std::abs(i) >= max_val || std::abs(j) >= max_val || std::abs(k) >= max_val) return CheckerStatus::kRegionTooLarge;
        const octomap::OcTreeKey key(static_cast<octomap::key_type>(i + max_val), static_cast<octomap::key_type>(j + max_val),
                                     static_cast<octomap::key_type>(k + max_val));
        tree->setNodeValue(key, occupied_log_odds, /*lazy_eval=*/true);
        ++blocked_voxels_;
      }
  tree->updateInnerOccupancy();
  tree->prune();
  impl_->tree = tree;
  impl_->fcl_tree = std::make_unique<fcl::OcTreed>(impl_->tree);
  impl_->fcl_tree->computeLocalAABB();
  bounds_ = bounds_m;
  return CheckerStatus::kOk;
}

bool FclChecker::pointFree(const Vec3& p_m) const {
  ++queries_;
  if (!built() || !isFinite(p_m) || !bounds_.contains(p_m)) return false;
  if (blocked_voxels_ == 0) return true;
  fcl::Sphered sphere(vehicle_.collisionRadiusM());
  sphere.computeLocalAABB();
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = fcl::Vector3d(p_m.x, p_m.y, p_m.z);
  return !impl_->collides(sphere, tf);
}

bool FclChecker::segmentFree(const Vec3& a_m, const Vec3& b_m) const {
  const Vec3 d = b_m - a_m;
  const double len = norm(d);
  if (len < 1e-9) return pointFree(a_m);
  ++queries_;
  if (!built() || !isFinite(a_m) || !isFinite(b_m) || !bounds_.contains(a_m) || !bounds_.contains(b_m)) return false;
  if (blocked_voxels_ == 0) return true;
  // fcl::Capsule lies along its local z axis, centred at the origin.
  fcl::Capsuled capsule(vehicle_.collisionRadiusM(), len);
  capsule.computeLocalAABB();
  const fcl::Vector3d z = fcl::Vector3d(d.x, d.y, d.z) / len;
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() = Eigen::Quaterniond::FromTwoVectors(fcl::Vector3d::UnitZ(), z).toRotationMatrix();
  const Vec3 mid = lerp(a_m, b_m, 0.5);
  tf.translation() = fcl::Vector3d(mid.x, mid.y, mid.z);
  return !impl_->collides(capsule, tf);
}

bool FclChecker::segmentFreeSampled(const Vec3& a_m, const Vec3& b_m, double step_m) const {
  const double len = distance(a_m, b_m);
  if (!(step_m > 0.0)) return false;
  const auto n = static_cast<std::int64_t>(std::ceil(len / step_m));
  for (std::int64_t s = 0; s <= n; ++s) {
    if (!pointFree(n == 0 ? a_m : lerp(a_m, b_m, static_cast<double>(s) / static_cast<double>(n)))) return false;
  }
  return true;
}

}  // namespace gatsbi::motion
