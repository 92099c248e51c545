#pragma once
// One mapped wall scene per resolution, shared by the planning tests (mapping takes a moment).
#include <map>
#include <memory>

#include <gtest/gtest.h>

#include "core/inspect/viewpoints.hpp"
#include "test/unit/inspect/scene.hpp"

namespace gatsbi::inspect::test {

inline map::SemanticMap& sharedWallMap(double resolution_m) {
  static std::map<double, std::unique_ptr<map::SemanticMap>> maps;
  auto& m = maps[resolution_m];
  if (!m) m = mapWallScene(resolution_m);
  return *m;
}

inline CandidateConfig wallConfig(double resolution_m, std::int32_t cap) {
  CandidateConfig c;
  c.resolution_m = resolution_m;
  c.clearance_m = 1.1;
  c.max_per_face = cap;
  c.camera.mount = Mount::kGimbal;
  c.max_voxels = 1024;
  c.max_positions = 1 << 14;
  c.max_cover_pairs = 1 << 16;
  c.max_shots = 1 << 14;
  return c;
}

inline const Eigen::Vector3d kVehicle(2.0, 0.0, 3.0);

inline void runToDone(ViewpointGenerator& g, const map::SemanticMap& m, const ViewpointBlacklist* bl = nullptr) {
  ASSERT_EQ(g.begin(m, kVehicle, bl), BeginStatus::kOk);
  exec::Budget b = exec::Budget::work(1ull << 40);
  ASSERT_EQ(g.step(b), GeneratorPhase::kDone);
}

}  // namespace gatsbi::inspect::test
