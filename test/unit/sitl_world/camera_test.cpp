#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>

#include "tools/sitl/world/camera.hpp"
#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace gatsbi::sitl {
namespace {

// A 10 × 1 × 6 m wall (x from 0 to 10, y from 0.2 to 0.8) standing on the ground.
World wall() {
  MeshBuilder m;
  m.box(Vec3(5.0, 0.5, 3.0), Vec3(5.0, 0.3, 3.0));
  World w;
  w.addTriangles(m.triangles());
  w.addGroundPlane(0.0, 20.0);
  w.build();
  return w;
}

TEST(Camera, RendersWallWithCracksAndMask) {
  const World w = wall();
  CrackOptions co;
  co.count = 40;
  co.min_width_m = co.max_width_m = 0.02;
  const CameraEmulator cam(w, {}, co);
  ASSERT_EQ(cam.cracks().size(), 40u);
  // Find a crack on the −y face (the one the camera looks at), then look at it from 3 m.
  const Crack* target = nullptr;
  for (const Crack& k : cam.cracks())
    if (k.normal.y() < -0.99 && k.centre_enu_m.z() > 1.5 && k.centre_enu_m.x() > 2 && k.centre_enu_m.x() < 8) target = &k;
  ASSERT_NE(target, nullptr);
  CameraPose pose;
  pose.position_enu_m = target->centre_enu_m + Vec3(0, -3.0, 0);
  pose.axis_unit = Vec3::UnitY();
  pose.up_unit = Vec3::UnitZ();
  const CameraFrame f = cam.render(pose);
  ASSERT_EQ(f.grey.size(), 544u * 384u);
  EXPECT_EQ(f.rays, 544u * 384u);
  bool saw_target = false;
  std::uint64_t mask_pixels = 0;
  for (const VisibleCrack& v : f.cracks) {
    if (v.id == target->id) saw_target = true;
    mask_pixels += v.pixels;
    // Every visible crack lies on the wall's −y face and inside the view.
    const Crack& k = cam.cracks()[v.id];
    EXPECT_LT(k.normal.y(), -0.99);
  }
  EXPECT_TRUE(saw_target);
  std::uint64_t counted = 0;
  double crack_sum = 0, other_sum = 0;
  std::uint64_t other = 0;
  for (std::size_t i = 0; i < f.mask.size(); ++i) {
    if (f.mask[i]) {
      ++counted;
      crack_sum += f.grey[i];
    } else if (f.grey[i] < 200) {
      ++other;
      other_sum += f.grey[i];
    }
  }
  EXPECT_EQ(counted, mask_pixels);
  EXPECT_GT(counted, 100u);  // a 2 cm crack at 3 m is ~4 px wide
  EXPECT_LT(crack_sum / counted, 0.4 * other_sum / other);  // cracks are dark
  // The texture is not flat.
  double mean = other_sum / other, var = 0;
  for (std::size_t i = 0; i < f.grey.size(); ++i)
    if (!f.mask[i] && f.grey[i] < 200) var += (f.grey[i] - mean) * (f.grey[i] - mean);
  EXPECT_GT(std::sqrt(var / other), 3.0);
  // Deterministic.
  EXPECT_EQ(cam.render(pose).grey, f.grey);
}

TEST(Camera, LookingAwayShowsNoCrackAndSky) {
  const World w = wall();
  const CameraEmulator cam(w, {}, CrackOptions{.count = 20});
  CameraPose pose;
  pose.position_enu_m = Vec3(5, -3, 3);
  pose.axis_unit = -Vec3::UnitY();
  pose.up_unit = Vec3::UnitZ();
  const CameraFrame f = cam.render(pose);
  EXPECT_TRUE(f.cracks.empty());
  EXPECT_GT(f.grey[0], 150);  // sky in the top-left corner
}

TEST(Camera, FacesCoveredFollowTheInspectionRule) {
  const World w = wall();
  auto g = VoxelGrid::build(w, {});
  ASSERT_TRUE(g) << g.error();
  const auto faces = g->exposedFaces();
  const CameraEmulator cam(w, CameraIntrinsics{.block_px = 2});
  CameraPose pose;
  pose.position_enu_m = Vec3(5.0, -3.5, 3.0);
  pose.axis_unit = Vec3::UnitY();
  pose.up_unit = Vec3::UnitZ();
  const ViewParams view;
  const CameraFrame f = cam.render(pose, *g, faces, view);
  EXPECT_EQ(f.rays, 272u * 192u);
  ASSERT_FALSE(f.faces_covered.empty());
  for (std::size_t i : f.faces_covered) {
    EXPECT_EQ(faces[i].dir, FaceDir::kNegY);
    EXPECT_TRUE(faceInspectedBy(*g, faces[i], pose.position_enu_m, pose.axis_unit, view));
  }
  // With the 20° cone at ~3.7 m, about a 2.5 m disc of faces: several, not the whole wall.
  EXPECT_GE(f.faces_covered.size(), 4u);
  EXPECT_LE(f.faces_covered.size(), 30u);
}

TEST(Camera, PoseFromBodyPointsForwardAndTiltsDown) {
  const Eigen::Quaterniond yaw90(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ()));
  const CameraPose p = cameraPoseFromBody(Vec3(1, 2, 3), yaw90, 0.0);
  EXPECT_NEAR(p.axis_unit.y(), 1.0, 1e-12);
  const CameraPose down = cameraPoseFromBody(Vec3(1, 2, 3), Eigen::Quaterniond::Identity(), std::numbers::pi / 6);
  EXPECT_NEAR(down.axis_unit.z(), -0.5, 1e-12);
  EXPECT_GT(down.axis_unit.x(), 0.8);
}

TEST(Camera, ReportFrameCost) {
  auto s = buildScene("arch_bridge");
  ASSERT_TRUE(s);
  const CameraEmulator cam(s->world);
  CameraPose pose;
  pose.position_enu_m = Vec3(0, -7, 5);
  pose.axis_unit = Vec3::UnitY();
  const auto t0 = std::chrono::steady_clock::now();
  const CameraFrame f = cam.render(pose);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ camera ] arch_bridge 544x384 per-pixel: %.1f ms per frame (%llu rays), %zu cracks planted\n", ms,
              static_cast<unsigned long long>(f.rays), cam.cracks().size());
}

}  // namespace
}  // namespace gatsbi::sitl
