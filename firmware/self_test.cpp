#include "firmware/self_test.hpp"

#include <fcl/geometry/octree/octree.h>
#include <fcl/narrowphase/collision.h>
#include <octomap/OcTree.h>

#include <memory>

namespace gatsbi::firmware {

SelfTestResult runGeometrySelfTest() {
  SelfTestResult r;
  auto tree = std::make_shared<octomap::OcTree>(0.5);
  // One occupied voxel at (2, 0, 0): a 0.4 m box at the origin must be clear of it, and at
  // (2, 0, 0) must hit it.
  tree->updateNode(octomap::point3d(2.0F, 0.0F, 0.0F), true);
  tree->updateInnerOccupancy();
  const auto* node = tree->search(2.0, 0.0, 0.0);
  if (node == nullptr || !tree->isNodeOccupied(node)) {
    r.detail = "octomap: occupied voxel not found after update";
    return r;
  }
  fcl::OcTreed fcl_tree(tree);
  auto box = std::make_shared<fcl::Boxd>(0.4, 0.4, 0.4);
  fcl::CollisionObjectd map_obj(std::shared_ptr<fcl::CollisionGeometryd>(&fcl_tree, [](fcl::CollisionGeometryd*) {}));
  auto query = [&](double x) {
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = fcl::Vector3d(x, 0.0, 0.0);
    fcl::CollisionObjectd box_obj(box, tf);
    fcl::CollisionRequestd req;
    req.gjk_solver_type = fcl::GST_LIBCCD;
    fcl::CollisionResultd res;
    fcl::collide(&box_obj, &map_obj, req, res);
    return res.isCollision();
  };
  const bool clear = !query(0.0);
  const bool hit = query(2.1);
  r.ok = clear && hit;
  r.detail = r.ok ? "octomap + fcl + libccd: ok" : (clear ? "fcl: missed an occupied voxel" : "fcl: collision in free space");
  return r;
}

}  // namespace gatsbi::firmware
