// libFuzzer harness: arbitrary bytes as a scan (origin, points, labels; NaN, inf, huge values and
// all) into SemanticMap::integrateScan, then the planner's queries at fuzzed places. Layout:
// byte 0 resolution choice, bytes 1..12 origin (3 floats), then 13-byte records (3 floats, class).
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/map/semantic_map.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gatsbi::map;
  if (size < 13) return 0;
  static constexpr double kResolutions[] = {0.1, 0.25, 0.5, 1.0, 2.0, 0.05, 3.0, -1.0};
  MapConfig cfg;
  cfg.resolution_m = kResolutions[data[0] & 7];
  cfg.max_range_m = (data[0] & 8) ? 1000.0 : 30.0;
  cfg.memory_mib = 4;
  cfg.ray_bitset_mib = 0.0625;
  cfg.batch_updates = 4096;
  cfg.max_points_per_pass = 4096;
  if (data[0] & 16) cfg.mission_volume_enu_m = AabbEnu{{-20, -20, -5}, {20, 20, 20}};
  cfg.segmentation.ground_height_m = (data[0] & 32) ? 0.5 : -1e300;
  SemanticMap map(cfg);
  float o[3];
  std::memcpy(o, data + 1, sizeof(o));
  std::vector<Eigen::Vector3f> points;
  std::vector<PointClass> classes;
  for (std::size_t at = 13; at + 13 <= size && points.size() < 20000; at += 13) {
    float p[3];
    std::memcpy(p, data + at, sizeof(p));
    points.emplace_back(p[0], p[1], p[2]);
    classes.push_back(static_cast<PointClass>(data[at + 12] % 4));  // 3 is out of range on purpose
  }
  const Eigen::Vector3d origin(o[0], o[1], o[2]);
  map.integrateScan(ScanInput{origin, points, (data[0] & 64) ? std::span<const PointClass>() : std::span<const PointClass>(classes)});
  map.integrateScan(ScanInput{origin, points, {}});
  const Eigen::Vector3d q = points.empty() ? origin : points.front().cast<double>();
  (void)map.isKnownFree(q, 1.5);
  (void)map.lineOfSight(origin, q);
  (void)map.distanceToNearestOccupied(q, 5.0);
  std::vector<InfraVoxel> bn;
  InfraQuery iq;
  iq.max_voxels = 256;
  map.infrastructureVoxels(iq, bn);
  if (!bn.empty()) map.markFacesInspected(bn.front().index, bn.front().exposed_faces);
  std::vector<RegionBox> boxes;
  map.extractRegion(AabbEnu{origin - Eigen::Vector3d::Constant(3), origin + Eigen::Vector3d::Constant(3)}, 512, boxes);
  map.reduceMemory(map.memory().live_bytes / 2);
  if (map.recountLabels() != map.counts() || !map.tree().countsConsistent()) __builtin_trap();
  if (map.memory().tree_bytes > map.memory().tree_cap_bytes) __builtin_trap();
  return 0;
}
