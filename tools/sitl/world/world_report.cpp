// gatsbi-sitl-world: prints what the SITL world library builds and what it costs.
//   gatsbi-sitl-world [--scene NAME|FILE] [--up z|y] [--seed N] [--resolution R] [--stl OUT.stl]
// Without --scene it reports every built-in scene. Figures are CPU time of this thread (so that a
// busy machine inflates them less than wall time would), on one core.
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "tools/sitl/world/camera.hpp"
#include "tools/sitl/world/lidar.hpp"
#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace {
using namespace gatsbi::sitl;

double cpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

int report(const std::string& name, const SceneOptions& so, double resolution_m, const char* stl_out) {
  double t0 = cpuMs();
  Result<Scene> s = buildScene(name, so);
  if (!s) {
    std::fprintf(stderr, "gatsbi-sitl-world: %s\n", s.error().c_str());
    return 2;
  }
  const double build_ms = cpuMs() - t0;
  VoxeliseOptions vo;
  vo.resolution_m = resolution_m;
  t0 = cpuMs();
  Result<VoxelGrid> g = VoxelGrid::build(s->world, vo);
  if (!g) {
    std::fprintf(stderr, "gatsbi-sitl-world: %s\n", g.error().c_str());
    return 2;
  }
  const auto faces = g->exposedFaces();
  const auto insp = computeInspectable(*g, faces);
  const VoxelCounts c = countInspectable(*g, faces, insp);
  const double voxel_ms = cpuMs() - t0;

  // Lidar: 10 revolutions at 10 Hz from beside the structure, 2 m above its lowest point.
  const Aabb& b = s->world.infrastructureAabb();
  SensorPose pose;
  pose.position_enu_m = Vec3(b.centre_enu_m().x(), b.min_enu_m.y() - 6.0, b.min_enu_m.z() + 4.0);
  const FixedSensorPose traj(pose);
  Vlp16Emulator lidar(s->world);
  t0 = cpuMs();
  lidar.emitUntil(1'000'000, traj, [](const Vlp16Packet&) {});
  const double lidar_ms = (cpuMs() - t0) / 10.0;
  // Camera: one 544×384 frame looking at the structure's centre.
  const CameraEmulator cam(s->world);
  CameraPose cp;
  cp.position_enu_m = pose.position_enu_m;
  cp.axis_unit = (b.centre_enu_m() - cp.position_enu_m).normalized();
  t0 = cpuMs();
  const CameraFrame f = cam.render(cp);
  const double cam_ms = cpuMs() - t0;
  std::printf(
      "{\"scene\": \"%s\", \"source\": \"%s\", \"triangles\": %zu, \"bvh_nodes\": %zu, \"resolution_m\": %.3g, "
      "\"infrastructure_voxels\": %zu, \"surface_voxels\": %zu, \"exposed_faces\": %zu, \"inspectable_faces\": %zu, "
      "\"inspectable_voxels\": %zu, \"obstacle_voxels\": %zu, \"enclosed_voxels\": %zu, \"extent_m\": [%.1f, %.1f, %.1f], "
      "\"build_ms\": %.1f, \"voxels_and_inspectable_ms\": %.1f, \"revolution_ms\": %.2f, \"ns_per_ray\": %.0f, "
      "\"camera_frame_ms\": %.1f, \"cracks_visible\": %zu}\n",
      s->name.c_str(), s->source.c_str(), s->world.triangles().size(), s->world.bvhNodeCount(), resolution_m,
      c.infrastructure_voxels, c.surface_voxels, c.exposed_faces, c.inspectable_faces, c.inspectable_voxels,
      g->count(VoxelState::kObstacle), g->count(VoxelState::kEnclosed), b.size_m().x(), b.size_m().y(), b.size_m().z(),
      build_ms, voxel_ms, lidar_ms, lidar_ms * 1e6 / 28'800.0, cam_ms, f.cracks.size());
  if (stl_out != nullptr) {
    Result<bool> w = s->world.writeInfrastructureStl(stl_out);
    if (!w) {
      std::fprintf(stderr, "gatsbi-sitl-world: %s\n", w.error().c_str());
      return 2;
    }
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  SceneOptions so;
  double resolution_m = 1.0;
  std::string scene;
  const char* stl = nullptr;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--scene" && has) scene = argv[++i];
    else if (a == "--seed" && has) so.seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--resolution" && has) resolution_m = std::atof(argv[++i]);
    else if (a == "--stl" && has) stl = argv[++i];
    else if (a == "--up" && has) {
      Result<UpAxis> up = parseUpAxis(argv[++i]);
      if (!up) {
        std::fprintf(stderr, "gatsbi-sitl-world: %s\n", up.error().c_str());
        return 2;
      }
      so.up = *up;
    } else {
      std::fprintf(stderr, "usage: gatsbi-sitl-world [--scene NAME|FILE] [--up z|y] [--seed N] [--resolution R] [--stl OUT]\n");
      return 2;
    }
  }
  if (!scene.empty()) return report(scene, so, resolution_m, stl);
  for (const SceneInfo& info : builtInScenes()) {
    const int rc = report(std::string(info.name), so, resolution_m, nullptr);
    if (rc != 0) return rc;
  }
  return 0;
}
