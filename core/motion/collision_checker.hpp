#pragma once
// Fast, conservative collision checking of the vehicle against a snapshot of the map.
//
// The vehicle is a sphere of collision radius R = body radius + safety margin. A point is free
// when the sphere around it touches no blocked voxel box; a segment is free when the sphere
// swept along it (a capsule) touches none. Blocked means occupied OR unknown: FCL and OctoMap
// treat unmapped space as free, this checker does not. Positions outside the planning bounds are
// never free (the bounds limit where the vehicle's centre may go; the voxels the sphere can reach
// around them are part of the snapshot).
//
// How (README.md): prepare() copies the voxel states of the bounds, padded by R, into a dense
// byte grid (a free voxel that an occupied neighbour's surface runs into, OccupancyView::
// surfaceFaces, is blocked, kept at VehicleShape::reachRadiusM() instead of R) and marks "safe" every free voxel whose box is farther than R from every blocked box.
// A segment walks the voxels it crosses (3-D DDA, one voxel per step: resolution-aware by
// construction); safe voxels cost one byte read; in the thin band of non-safe voxels next to
// obstacles the part of the segment inside the voxel is tested exactly (a convex piecewise-
// quadratic minimisation) against each nearby blocked box. Conservative by construction: it never
// calls free what the exact capsule test (FCL, see fcl_checker.hpp) calls a collision; a pad of
// kNumericPadM on R absorbs rounding.
//
// Memory: two bytes per snapshot voxel, allocated in the constructor for CheckerConfig::max_cells;
// prepare() and the queries never allocate. Queries are const and not thread-safe (counters).
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "core/motion/geometry.hpp"
#include "core/motion/occupancy.hpp"

namespace gatsbi::motion {

struct VehicleShape {
  double radius_m = 0.4;  // body (rotors included)
  double margin_m = 0.3;  // safety margin on top
  // The margin kept from voxels a surface runs into (OccupancyView::surfaceFaces), at most margin_m.
  double reach_margin_m = 0.3;
  double collisionRadiusM() const { return radius_m + margin_m; }
  double reachRadiusM() const { return radius_m + std::min(margin_m, reach_margin_m); }
};

struct CheckerConfig {
  VehicleShape vehicle;
  std::int64_t max_cells = 4'000'000;  // snapshot capacity (voxels of the padded bounds)
};

enum class CheckerStatus : std::uint8_t {
  kOk = 0,
  kNotPrepared,        // no snapshot yet
  kInvalidBounds,      // empty, inverted or non-finite planning bounds
  kInvalidResolution,  // the view's resolution is not a positive finite number
  kInvalidVehicle,     // negative or non-finite radius or margins
  kRegionTooLarge,     // the padded bounds need more voxels than max_cells
  kResolutionTooFine,  // R spans more voxels than the neighbour table holds (R / r >= ~7)
  kAllocationFailed,   // FclChecker only: OctoMap or FCL could not allocate
};
const char* toString(CheckerStatus s);

// Why a point is or is not a valid vehicle position.
enum class PointClass : std::uint8_t {
  kFree = 0,
  kOccupied,       // the point's own voxel is occupied
  kUnknown,        // the point's own voxel is unknown
  kTooClose,       // free voxel, but the sphere reaches a blocked (occupied or unknown) voxel
  kOutsideBounds,  // outside the planning bounds
  kInvalid,        // not a finite point, or no snapshot
};
const char* toString(PointClass c);

struct CheckerCounters {
  std::uint64_t point_checks = 0;
  std::uint64_t segment_checks = 0;
  std::uint64_t segments_free = 0;
  std::uint64_t voxels_visited = 0;  // by segment walks
  std::uint64_t exact_voxels = 0;    // non-safe voxels that needed the exact test
  std::uint64_t box_tests = 0;       // segment-vs-box minimisations
};

class CollisionChecker {
 public:
  static constexpr double kNumericPadM = 1e-3;
  static constexpr int kMaxOffsets = 4096;
  static constexpr int kClearanceSteps = 32;  // centre clearance stored in units of r / 32

  explicit CollisionChecker(const CheckerConfig& config);

  // Takes a snapshot of `view` for planning inside `bounds_m`. Call again when the map changes.
  // On failure the checker is unprepared and every query answers "not free".
  CheckerStatus prepare(const OccupancyView& view, const Aabb& bounds_m);

  bool prepared() const { return prepared_; }
  const Aabb& bounds() const { return bounds_; }
  double resolutionM() const { return resolution_m_; }
  double collisionRadiusM() const { return config_.vehicle.collisionRadiusM(); }
  const CheckerConfig& config() const { return config_; }

  PointClass classify(const Vec3& p_m) const;
  bool pointFree(const Vec3& p_m) const { return classify(p_m) == PointClass::kFree; }
  // The sphere swept from a to b touches nothing blocked, and both ends are inside the bounds.
  bool segmentFree(const Vec3& a_m, const Vec3& b_m) const;

  const CheckerCounters& counters() const { return counters_; }
  void resetCounters() { counters_ = {}; }

  // Snapshot statistics.
  std::int64_t snapshotVoxels() const { return static_cast<std::int64_t>(nx_) * ny_ * nz_; }
  std::int64_t blockedVoxels() const { return blocked_voxels_; }
  std::int64_t nearVoxels() const { return near_voxels_; }
  // Free voxels of the view blocked because an occupied neighbour's surface reaches into them
  // (OccupancyView::surfaceFaces); counted in blockedVoxels() too.
  std::int64_t reachedVoxels() const { return reached_voxels_; }

 private:
  struct Offset {
    std::int64_t linear = 0;
    std::int8_t dx = 0, dy = 0, dz = 0;
  };
  static constexpr std::uint8_t kStateMask = 0x3;  // Occupancy value
  static constexpr std::uint8_t kSafeBit = 0x4;
  static constexpr std::uint8_t kReachedBit = 0x8;  // free in the view, blocked by a surface reaching in

  std::size_t linear(std::int32_t i, std::int32_t j, std::int32_t k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(nx_) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(ny_) * static_cast<std::size_t>(k));
  }
  // Grid-local voxel coordinates of a point in bounds (clamped to the bounds voxels).
  void localCell(const Vec3& u, std::int32_t& i, std::int32_t& j, std::int32_t& k) const;
  bool nearVoxelFree(std::size_t idx, std::int32_t i, std::int32_t j, std::int32_t k, const Vec3& p0,
                     const Vec3& p1) const;

  CheckerConfig config_;
  bool prepared_ = false;
  Aabb bounds_;
  double resolution_m_ = 0.0;
  double inv_resolution_ = 0.0;
  double reach_cells_ = 0.0;     // (R + pad) / r
  double reach_cells_sq_ = 0.0;
  double reached_cells_sq_ = 0.0;  // the same from reached voxels: (reachRadiusM() + pad) / r, squared
  Vec3 origin_m_;                // world position of the snapshot's voxel (0, 0, 0) corner
  VoxelKey origin_key_;
  std::int32_t nx_ = 0, ny_ = 0, nz_ = 0;
  std::int32_t pad_ = 0;         // voxels of padding on every side of the bounds voxels
  std::int32_t lo_[3] = {0, 0, 0};  // bounds voxels, grid-local, inclusive
  std::int32_t hi_[3] = {0, 0, 0};
  std::vector<std::uint8_t> cells_;
  std::vector<std::uint8_t> clearance_;
  std::array<Offset, kMaxOffsets> offsets_{};
  std::int32_t offset_count_ = 0;
  std::int64_t blocked_voxels_ = 0;
  std::int64_t near_voxels_ = 0;
  std::int64_t reached_voxels_ = 0;
  mutable CheckerCounters counters_;
};

// Squared distance between the segment p0-p1 and the box [lo, hi] (exact; convex piecewise
// quadratic minimised interval by interval). Exposed for tests.
double segmentBoxDistanceSq(const Vec3& p0, const Vec3& p1, const Vec3& lo, const Vec3& hi);

}  // namespace gatsbi::motion
