#pragma once
// Which scan points are infrastructure. Three inputs, combined per point:
//  - ground removal: a point below ground_height_m is ground. Ground is never infrastructure; it is
//    an obstacle (kObstacle mode, the default: the planner must not fly into it) or is not inserted
//    as occupied at all (kDrop mode; its ray still carves free space).
//  - the source's label (SITL gives infrastructure / obstacle / unknown): infrastructure and
//    obstacle are taken as given;
//  - geofence prisms (a polygon in xy, a z range) mark infrastructure, as in the paper's field
//    tests; they upgrade points the source calls unknown, never points it calls obstacle.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "core/map/voxel.hpp"

namespace gatsbi::map {

struct GeofencePrism {
  std::vector<Eigen::Vector2d> polygon_xy_m;  // simple polygon, either winding, >= 3 vertices
  double z_min_m = 0.0;
  double z_max_m = 0.0;
};

enum class GroundMode : std::uint8_t { kObstacle = 0, kDrop = 1 };

struct SegmentationConfig {
  bool use_point_classes = true;
  std::vector<GeofencePrism> infrastructure_prisms;
  double ground_height_m = -std::numeric_limits<double>::infinity();  // -inf disables ground removal
  GroundMode ground_mode = GroundMode::kObstacle;
};

enum class PointRole : std::uint8_t { kObstacle = 0, kInfrastructure = 1, kGroundDropped = 2 };

class Segmenter {
 public:
  static constexpr std::size_t kMaxPrisms = 32;
  static constexpr std::size_t kMaxPolygonVertices = 64;

  // Prisms beyond the capacities, with fewer than 3 vertices, non-finite or empty z ranges are
  // skipped and counted in rejectedPrisms().
  explicit Segmenter(const SegmentationConfig& config);

  PointRole classify(const Eigen::Vector3d& p_enu_m, PointClass source) const;
  bool insideAnyPrism(const Eigen::Vector3d& p_enu_m) const;
  std::size_t prismCount() const { return prism_count_; }
  std::size_t rejectedPrisms() const { return rejected_prisms_; }

 private:
  struct Prism {
    std::array<Eigen::Vector2d, kMaxPolygonVertices> v;
    std::size_t n = 0;
    Eigen::Vector2d lo, hi;
    double z_min_m = 0, z_max_m = 0;
  };
  static bool insidePolygon(const Prism& prism, double x, double y);

  bool use_point_classes_;
  double ground_height_m_;
  GroundMode ground_mode_;
  std::array<Prism, kMaxPrisms> prisms_{};
  std::size_t prism_count_ = 0;
  std::size_t rejected_prisms_ = 0;
};

}  // namespace gatsbi::map
