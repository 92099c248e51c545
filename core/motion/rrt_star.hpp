#pragma once
// RRT* in R^3 (position only; yaw is set at the waypoints by the caller), anytime under a Budget.
//
//  - k-nearest rewiring with k = ceil(rewire_factor * e * (1 + 1/d) * log(n + 1)), d = 3, capped;
//  - goal bias until the first solution, informed sampling in the prolate hyperspheroid with
//    foci start and goal afterwards (rejecting samples outside the bounds), and samples that
//    cannot improve the solution are dropped before any collision check;
//  - the parent is chosen among the neighbours in order of cost, so usually one check decides;
//    rewiring checks only edges that would lower a neighbour's cost; costs flow down the subtree;
//  - a free straight line start-goal is returned at once: it is optimal.
//
// Budget: one work unit per iteration plus one per segment check, charged to the caller's
// Budget, which is polled every iteration; RrtConfig::max_work caps one plan() call on top.
// plan() restarts from the seed (same seed, inputs and work budget => same path, bit for bit);
// resume() keeps growing the same tree.
//
// Memory: the node pool, the neighbour index and all scratch are allocated in the constructor
// for RrtConfig::max_nodes; plan() and resume() never allocate. A full pool ends the search with
// the best path so far (pool_full).
//
// How it fails (values, never exceptions): see PlanStatus.
#include <cstdint>
#include <span>
#include <vector>

#include "core/exec/budget.hpp"
#include "core/gtsp/rng.hpp"
#include "core/motion/collision_checker.hpp"
#include "core/motion/geometry.hpp"
#include "core/motion/node_grid.hpp"
#include "core/motion/waypoints.hpp"

namespace gatsbi::motion {

struct RrtConfig {
  std::int32_t max_nodes = 50'000;
  std::int32_t max_path_points = 512;
  double range_m = 4.0;          // steering distance
  double goal_bias = 0.05;       // probability of sampling the goal before a solution exists
  double rewire_factor = 1.0;    // multiplies k_rrt = e (1 + 1/3)
  std::int32_t max_neighbours = 64;
  bool informed = true;
  bool try_direct = true;        // check the straight line first
  std::uint64_t seed = 1;
  std::uint64_t max_work = 0;    // per plan() / resume() call; 0 = only the caller's budget
  // An extension that collides is tried once more at this fraction of its length (0 = never): a
  // tree rooted in a pocket narrower than range_m grows at all.
  double short_step_fraction = 0.0;
};

enum class PlanStatus : std::uint8_t {
  kSolved = 0,
  kStartEqualsGoal,      // a one-point path of length 0
  kNoPathWithinBudget,   // the budget ran out (or max_work) before the goal was reached
  kPoolExhausted,        // the node pool filled up before the goal was reached
  kStartOutsideBounds,
  kStartInCollision,     // occupied, unknown or within the safety radius (see start_class)
  kGoalOutsideBounds,
  kGoalUnknown,          // the goal's voxel is unknown space
  kGoalInCollision,      // occupied or within the safety radius (see goal_class)
  kNotPrepared,          // the collision checker has no map snapshot
  kInvalidInput,         // non-finite start or goal, or resume() without a plan()
  kPathTooLong,          // the solution has more points than max_path_points
};
const char* toString(PlanStatus s);
inline bool hasPath(PlanStatus s) { return s == PlanStatus::kSolved || s == PlanStatus::kStartEqualsGoal; }
// The search ran and found nothing (as opposed to a start or goal refused before any search).
inline bool noPathFound(PlanStatus s) { return s == PlanStatus::kNoPathWithinBudget || s == PlanStatus::kPoolExhausted; }

struct PlanResult {
  PlanStatus status = PlanStatus::kNotPrepared;
  double cost_m = 0.0;                 // path length when hasPath(status)
  PointClass start_class = PointClass::kInvalid;
  PointClass goal_class = PointClass::kInvalid;
  std::int32_t nodes = 0;
  std::uint64_t iterations = 0;
  std::uint64_t segment_checks = 0;
  std::uint64_t work_used = 0;         // charged by this call
  std::uint64_t first_solution_iteration = 0;
  double first_solution_cost_m = 0.0;
  bool pool_full = false;
  bool direct = false;                 // the straight line was free
};

class RrtStar {
 public:
  RrtStar(const RrtConfig& config, const CollisionChecker& checker);

  PlanResult plan(const Vec3& start_m, const Vec3& goal_m, exec::Budget& budget);
  PlanResult resume(exec::Budget& budget);

  // The best path of the last call, start first (empty without one). Valid until the next call.
  std::span<const Vec3> path() const { return path_.points(); }
  const RrtConfig& config() const { return config_; }
  void setSeed(std::uint64_t seed) { config_.seed = seed; }
  void setMaxWork(std::uint64_t units) { config_.max_work = units; }
  void setShortStep(double fraction) { config_.short_step_fraction = fraction; }

 private:
  bool check(const Vec3& a, const Vec3& b);
  Vec3 sample();
  Vec3 sampleUniform();
  bool insideEllipsoid(const Vec3& p, double c_best) const;
  std::int32_t neighbourCount() const;
  void iterate();
  std::int32_t addNode(const Vec3& p, std::int32_t parent, double cost);
  void reparent(std::int32_t node, std::int32_t new_parent, double new_cost);
  PlanResult finish();

  RrtConfig config_;
  const CollisionChecker& checker_;
  gtsp::Rng rng_;
  NodeGrid grid_;
  std::vector<std::int32_t> parent_;
  std::vector<double> cost_;
  std::vector<std::int32_t> first_child_;
  std::vector<std::int32_t> next_sibling_;
  std::vector<std::int32_t> stack_;
  std::vector<std::int32_t> nbr_ids_;
  std::vector<double> nbr_d2_;
  std::vector<double> nbr_cost_;
  std::vector<std::int32_t> order_;
  std::vector<std::int8_t> nbr_state_;
  Waypoints path_;

  // Current problem.
  bool active_ = false;
  Vec3 start_;
  Vec3 goal_;
  double c_min_ = 0.0;
  Vec3 basis_[3];
  std::int32_t goal_node_ = -1;
  PlanResult result_;
  exec::Budget* budget_ = nullptr;
  std::uint64_t call_work_ = 0;
};

}  // namespace gatsbi::motion
