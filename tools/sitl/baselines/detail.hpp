#pragma once
// Internal pieces shared by the oracle and SIP baselines (not part of the library's interface).
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/exec/budget.hpp"
#include "core/gtsp/instance.hpp"
#include "core/motion/collision_checker.hpp"
#include "core/motion/occupancy.hpp"
#include "core/motion/planner.hpp"
#include "tools/sitl/baselines/baselines.hpp"

namespace gatsbi::sitl::baselines::detail {

inline motion::Vec3 toMotion(const Vec3& p) { return {p.x(), p.y(), p.z()}; }
inline Vec3 toEigen(const motion::Vec3& p) { return {p.x, p.y, p.z}; }
inline gtsp::Point3 toPoint(const Vec3& p) { return {p.x(), p.y(), p.z()}; }

// Options that make no sense, as one line (empty when fine).
std::string checkOptions(const BaselineOptions& o);

// The ground truth voxelised again (same world, resolution and rule) over a region that also holds
// the take-off point with room around it: the caller's truth grid covers only the infrastructure's
// box grown by its margin, and the take-off spot may lie outside it.
Result<VoxelGrid> planningGrid(const Scene& scene, const VoxelGrid& truth, const Vec3& takeoff, double clearance_m);

// A dense motion grid over the grid's region raised by extra_top_m (kept free: only when nothing
// of the world lies above the region, see freeHeadroomM()): every non-free voxel occupied (full
// truth), or only the infrastructure voxels (what SIP knows). Unknown outside.
motion::VoxelGrid motionGridOf(const VoxelGrid& grid, bool infrastructure_only, double extra_top_m);
// Free air that may be added above the grid's region: VoxelGrid::build clips the region to the
// world's box plus one voxel, so over a bridge there is no room to fly across. `wanted_m` when
// the region reaches above every triangle, else 0.
double freeHeadroomM(const World& world, const VoxelGrid& grid, double wanted_m);
// The grid's region in metres, raised by extra_top_m.
motion::Aabb regionBox(const VoxelGrid& grid, double extra_top_m);

// What SIP's mesh encloses: the free voxels of `grid`'s region (not infrastructure) above the
// ground plane's layer that air from the region's boundary cannot reach through the
// infrastructure voxels (the inside of a closed tank or silo). Obstacles are not walls here: SIP
// does not know them (VoxelGrid's kEnclosed also counts space the terrain closes off).
class MeshInside {
 public:
  MeshInside(const VoxelGrid& grid, double ground_z_m);
  bool inside(const Vec3& p) const;
  std::size_t insideVoxels() const { return inside_count_; }

 private:
  std::size_t index(const VoxelKey& v) const {
    return (static_cast<std::size_t>(v.k - lo_.k) * ny_ + static_cast<std::size_t>(v.j - lo_.j)) * nx_ +
           static_cast<std::size_t>(v.i - lo_.i);
  }
  const VoxelGrid& grid_;
  VoxelKey lo_, hi_;
  std::size_t nx_ = 0, ny_ = 0;
  std::vector<std::uint8_t> reached_;  // 1: outside air (or blocked), 0: inside
  std::size_t inside_count_ = 0;
};

// SIP's viewing directions for a triangle with unit normal n, best first: n itself, then two rings
// inside the incidence cone (at 1/2 and 19/20 of cone_rad), 8 azimuths each, starting with the one
// tilted furthest up and alternating either way round. Unit vectors.
std::vector<Vec3> coneDirections(const Vec3& n, double cone_rad);
// True when no infrastructure triangle other than `self` meets the segment from c (on triangle
// `self`) to p: what SIP's mesh says about the line of sight (obstacles and the ground unknown).
bool centroidInView(const World& world, std::size_t self, const Vec3& c, const Vec3& p);

// The camera pose at p looking at `aim` as the options' mount allows; the axis is recomputed from
// the pose's yaw and pitch, exactly as expectedFaces() does from a Stop.
struct Aim {
  double yaw_rad = 0.0;
  double pitch_rad = 0.0;
  Vec3 axis = Vec3::UnitX();
};
Aim aimAt(const inspect::CameraModel& camera, const Vec3& p, const Vec3& aim);

// Where the vehicle can get to from the take-off point: a flood over a lattice of step_m (points
// the checker calls free, joined to their 6 neighbours by free segments). A point is reachable
// when a free segment joins it to a reached lattice point of its own or a neighbouring cell.
class Reachability {
 public:
  Reachability(const motion::CollisionChecker& checker, const Vec3& from, double step_m);
  bool reachable(const Vec3& p) const;
  std::size_t reachedPoints() const { return reached_; }
  // A free polyline from a to b through reached lattice points (A*, 6-neighbours), then reduced to
  // the points that cannot see past each other. Empty when either end is not reachable.
  std::vector<Vec3> path(const Vec3& a, const Vec3& b) const;

 private:
  // Reached lattice points around p joined to it by a free segment.
  void anchors(const Vec3& p, std::vector<std::int64_t>& out) const;
  Vec3 pointAt(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return origin_ + step_ * Vec3(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
  }
  std::int64_t index(std::int64_t i, std::int64_t j, std::int64_t k) const { return (k * ny_ + j) * nx_ + i; }
  const motion::CollisionChecker& checker_;
  double step_;
  Vec3 origin_ = Vec3::Zero();
  std::int64_t nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint8_t> state_;  // 0 unseen, 1 reached, 2 blocked
  std::size_t reached_ = 0;
};

// Point-to-point legs between GTSP vertices, planned once and cached by unordered pair.
struct PlannedLeg {
  bool ok = false;
  bool direct = false;
  double length_m = 0.0;
  std::vector<Vec3> path;  // from the lower vertex id to the higher one
};

class LegPlanning {
 public:
  // `reach` (optional, must outlive this) gives a lattice path when the RRT* finds none in its budget.
  LegPlanning(const motion::CollisionChecker& checker, const BaselineOptions& options, std::vector<Vec3> positions,
              const Reachability* reach = nullptr);
  // The leg from vertex a to vertex b (planned on first use). `reversed` says whether path runs b -> a.
  const PlannedLeg& leg(gtsp::VertexId a, gtsp::VertexId b, bool* reversed);
  // A fresh plan between two points with `work` units (not cached).
  PlannedLeg planPoints(const Vec3& from, const Vec3& to, std::uint64_t work);
  const Vec3& position(gtsp::VertexId v) const { return positions_[static_cast<std::size_t>(v)]; }
  std::size_t vertexCount() const { return positions_.size(); }
  BaselineReport& counters() { return counters_; }  // legs_planned, _direct, _failed, _fallback, motion_work_used

 private:
  const BaselineOptions& options_;
  const motion::CollisionChecker& checker_;
  const Reachability* reach_;
  std::unique_ptr<motion::PointToPointPlanner> planner_;
  std::unique_ptr<motion::PathShortener> shortener_;
  std::vector<Vec3> positions_;
  std::map<std::pair<gtsp::VertexId, gtsp::VertexId>, PlannedLeg> cache_;
  BaselineReport counters_;
};

// Flown length of a closed tour from its planned legs (infinite when a leg has no path).
double plannedTourM(std::span<const gtsp::VertexId> tour, LegPlanning& legs);

// The paper's lazy edge evaluation applied to whole tours: every leg of the best tour is planned;
// legs longer than dd_ratio x Euclidean (dd_ratio 1: every leg) or without a path get their
// planned length (infinite) as cost in the instance and the solver, and the tour is re-solved; up
// to options.lazy_rounds times. Returns the tour with the shortest planned length among those
// planned (and `also`, a feasible tour of the same instance, e.g. the warm start).
template <class SolverT>
std::vector<gtsp::VertexId> lazyRefine(gtsp::Instance& instance, SolverT& solver, LegPlanning& legs,
                                       const BaselineOptions& o, BaselineReport& report,
                                       std::span<const gtsp::VertexId> also = {}) {
  std::set<std::pair<gtsp::VertexId, gtsp::VertexId>> updated;
  std::vector<gtsp::VertexId> best(also.begin(), also.end());
  double best_m = best.empty() ? gtsp::kInfiniteCost : plannedTourM(best, legs);
  for (std::int32_t round = 0;; ++round) {
    const auto current = solver.bestTour();
    const std::vector<gtsp::VertexId> tour(current.begin(), current.end());
    const double planned = plannedTourM(tour, legs);
    if (best.empty() || planned < best_m) {
      best = tour;
      best_m = planned;
    }
    if (round >= o.lazy_rounds || tour.size() < 2) break;
    bool changed = false;
    for (std::size_t i = 0; i < tour.size(); ++i) {
      const gtsp::VertexId a = tour[i], b = tour[(i + 1) % tour.size()];
      const auto key = std::minmax(a, b);
      if (updated.count(key) != 0) continue;
      bool rev = false;
      const PlannedLeg& leg = legs.leg(a, b, &rev);
      const double euclid = (legs.position(a) - legs.position(b)).norm();
      double cost = 0.0;
      if (!leg.ok) cost = gtsp::kInfiniteCost;
      else if (leg.length_m > o.dd_ratio * euclid + 1e-6) cost = leg.length_m;
      else continue;
      instance.setSymmetricCost(a, b, cost);
      solver.updateCost(a, b, cost);
      solver.updateCost(b, a, cost);
      updated.insert(key);
      ++report.lazy_updates;
      changed = true;
    }
    if (!changed) break;
    exec::Budget budget = exec::Budget::work(o.resolve_work_units);
    const auto r = solver.solve(budget);
    report.gtsp_work_used += r.work_used;
    ++report.lazy_rounds;
  }
  report.final_tour_m = best_m;
  return best;
}

// Turns a tour (start vertex first) into the route: a leg per reachable vertex (unreachable ones
// are skipped and counted), then the way back to the start with capture = false. aims[v] is what
// the camera at vertex v looks at. Fills the leg and stop counters and length_m.
void assembleRoute(std::span<const gtsp::VertexId> tour, const std::vector<Vec3>& aims, LegPlanning& legs,
                   const BaselineOptions& o, BaselinePlan& plan);

// Fills expected_faces / expected_voxels and the expected counts; counts unsafe legs against the
// truth checker and (count_collisions) legs through obstacle voxels of `planning` (the truth
// voxelised over the planning region).
void finishPlan(const VoxelGrid& truth, const VoxelGrid& planning, const std::vector<VoxelFace>& faces,
                const std::vector<FaceInspectability>& inspectable, const motion::CollisionChecker& truth_checker,
                const BaselineOptions& o, bool count_collisions, BaselinePlan& plan);

BaselinePlan failed(BaselineStatus s, std::string detail);

}  // namespace gatsbi::sitl::baselines::detail
