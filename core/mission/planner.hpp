#pragma once
// The GATSBI loop (the paper's Algorithm 1) as an anytime leg source, and the frontier baseline.
//
// One iteration: freeze the map (map integration waits), take the BN voxels (V_BN) and generate
// candidate viewpoints (core/inspect), unfreeze; build the GTSP instance (a cluster per BN voxel,
// the vehicle as the start of an open path); solve it (anytime, core/gtsp) within the iteration's
// work budget; snapshot the map for collision checking; evaluate the first leg lazily with RRT*
// (re-solving while its planned length exceeds DD x Euclidean); hand the legs of the tour to the
// executive one by one (each planned with RRT* just before it is flown; a viewpoint whose voxels
// were all inspected meanwhile is skipped); replan after planner.replan_period_s or when the tour
// ends. Pictures taken are booked (core/inspect/bookkeeping: BN -> BI under the contract's rule).
//
// When no BN voxel has a viewpoint (none seen yet, or those seen cannot be looked at from mapped
// free space), the planner explores: frontier targets are unknown cells next to infrastructure and
// next to known free space (what hides the rest of the structure), else, when no infrastructure is
// known at all, unknown space around the vehicle. Each target is tried once. The mission finishes
// when V_BN is empty and no infrastructure frontier is left, or every remaining BN voxel is proven
// uninspectable (no candidate, no frontier that could change it); then it flies home (RRT*) and the
// executive lands. The voxels left uninspectable are listed (uninspectable()).
//
// Time: step(budget) is the planner task's body; each call does a slice (generation and solving
// resume where they stopped; building, the map snapshot, a lazy evaluation and a leg plan are
// bounded single steps). Iteration budgets are counted in work units (deterministic in SITL and in
// flight alike). A wall clock, when given, measures each iteration's computation for reports only.
// Memory: everything is allocated in the constructor for the configured capacities.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "core/exec/budget.hpp"
#include "core/exec/clock.hpp"
#include "core/gtsp/instance.hpp"
#include "core/gtsp/cover_solver.hpp"
#include "core/gtsp/solver.hpp"
#include "core/inspect/bookkeeping.hpp"
#include "core/inspect/gtsp_builder.hpp"
#include "core/inspect/viewpoints.hpp"
#include "core/map/semantic_map.hpp"
#include "core/mission/leg_source.hpp"
#include "core/mission/map_occupancy.hpp"
#include "core/motion/collision_checker.hpp"
#include "core/motion/lazy_edges.hpp"
#include "core/motion/planner.hpp"

namespace gatsbi::mission {

enum class PlannerMode : std::uint8_t { kGatsbi = 0, kFrontier = 1 };

struct PlannerSettings {
  PlannerMode mode = PlannerMode::kGatsbi;
  inspect::CandidateConfig candidates;
  inspect::BookConfig book;
  // kCovering (default): a vertex per picture covering every BN voxel it inspects (CoverSolver);
  // kPaper: the paper's reduction exactly, a vertex per (viewpoint, BN voxel) pair (Solver).
  inspect::Reduction reduction = inspect::Reduction::kCovering;
  std::int32_t max_gtsp_vertices = 3000;
  std::int32_t crowded_shots_per_voxel = 4;  // BuildConfig::crowded_shots_per_voxel (0: off)
  double stop_cost_m = 0.0;           // one picture stop in metres of flight (BuildConfig::visit_cost_m)
  // Each iteration's solve starts from the stops of the current tour not flown yet (the one being
  // flown to first), kept in order and repaired (TourSolver::warmStartPartial), instead of a
  // construction from scratch: the receding horizon then keeps its course between iterations.
  bool warm_start = true;
  // A tour stop whose voxels still to inspect are all planned for a later stop is passed over
  // (the covering solver's drop of a redundant vertex, done again after the pictures since).
  bool skip_stops_covered_later = true;
  gtsp::SolverConfig solver;          // capacity filled in from max_gtsp_vertices
  motion::PlannerConfig legs;         // RRT* + shortcut per leg
  motion::CheckerConfig checker;
  motion::LazyConfig lazy;
  double replan_period_s = 10.0;
  std::uint64_t gtsp_work_units = 10'000'000;  // per iteration, in the solver's own units
  // The GTSP solvers count one unit per edge-cost evaluation, a few ns; the budget the executive
  // hands the planner counts units of ~100 ns (the scheduler's). A solve takes this many of its
  // units per unit of the executive's, so that in lockstep it takes the simulated time it would
  // take in flight. 1: the same units (tests that set gtsp_work_units directly).
  std::uint64_t gtsp_units_per_work_unit = 1;
  // In flight (budgets with a deadline) the solve also ends once its calls have taken this long
  // on the budget's clock: an evaluation costs more than the calibration's few ns when the matrix
  // does not fit the cache (inspection_world's 3000 vertices: 3-5 x). Lockstep budgets count work
  // only, so SITL runs stay reproducible. planner.gtsp_budget_ms; default: no time limit.
  exec::TimeUs gtsp_time_us = exec::Budget::kNoDeadline;
  std::uint64_t leg_work_units = 2'000'000;    // per leg plan (RRT* + shortcut)
  std::uint64_t lazy_work_units = 6'000'000;   // per lazy evaluation
  // Planning bounds (the geofence around home, known once the vehicle reports it), ENU metres.
  double geofence_radius_m = 100.0;
  double geofence_max_altitude_m = 50.0;
  double ground_z_m = 0.0;
  double snapshot_margin_m = 12.0;   // collision snapshot: box of vehicle + tour, grown by this
  // A leg is planned against a collision snapshot at most this old, else against a fresh one round
  // the leg: the map grows while the vehicle flies, and a stop planned before a roof was seen can
  // lie inside it by the time it is served.
  double snapshot_max_age_s = 0.5;
  // In flight, the next leg_check_ahead_m of the leg being flown are checked against the map as it
  // is, every leg_check_period_s: an occupied voxel mapped within the clearance of it since the leg
  // was planned makes the executive stop where it is and the planner replan (legBlocked()). Parts
  // of a leg that were closer than the clearance when handed out (an escape from a spot seen too
  // close, a retreat along the flown track) are held to what they had then. 0: not checked.
  double leg_check_period_s = 0.25;
  double leg_check_ahead_m = 20.0;
  double max_duration_s = 3600.0;
  double frontier_min_m = 3.0;       // distance band of a frontier viewpoint to its target
  double frontier_max_m = 8.0;
  double frontier_ray_max_m = 30.0;  // reach of the rays that look for unknown space round the vehicle
  std::int32_t max_frontier_targets = 256;  // examined per search, nearest first
  std::size_t flown_capacity = 1 << 16;
  std::size_t max_uninspectable = 1 << 14;
  // A vehicle from which leg plans keep failing at the start's end (out of budget: a pocket the
  // sampler cannot leave, such as an arch's spandrel bay; start in collision: a wall seen within
  // the clearance since it got there) is stuck: after stuck_failures such failures in a row it
  // flies back along its own track (breadcrumbs every metre, flown hence free) until it is
  // retreat_m in a straight line from where it got stuck, and replans there. A stop that failed
  // that way is blacklisted only once it has also failed from another place.
  std::int32_t stuck_failures = 3;
  // With candidates.polar_fallback: polar viewpoints (core/inspect) join only in the first
  // iteration that has nothing else to inspect, and stay on from then. Each one is a voxel or two in
  // a pocket; offered from the start they pull the tour into pockets while easy voxels wait
  // (inspection_world, an hour: 2795 voxels against 3896 without them).
  bool defer_polar = true;
  // The second lattice stop in a 4 x 4 x 4-voxel block blacklisted for want of a path takes the
  // block's lattice positions with it (inspect::latticeRegionKey; counted in pockets_blacklisted).
  bool pocket_blocks = true;
  // After a leg to a polar stop found no path, the tour's later polar stops within this distance
  // of it are deferred to the next iteration and struck (deferStopsLike; 0: only stops at the very
  // same position are). 3 m is about the pockets the leaning LiDAR maps: the inside of a silo (its
  // samples over 5 m of height, 1.5 m across), the gaps behind chemical_plant's pipes (2-3 m).
  double pocket_radius_m = 3.0;
  // A BN voxel whose planned pictures missed it this many times is given up (0: never).
  std::int32_t max_voxel_misses = 3;
  double retreat_m = 10.0;
  std::size_t breadcrumb_capacity = 1024;
};

enum class Stage : std::uint8_t {
  kIdle = 0,      // waiting for the executive to ask
  kGenerate,      // candidates (map frozen)
  kBuild,
  kSolve,
  kSnapshot,
  kLazy,
  kTour,          // flying a tour: next leg planned on request
  kFrontier,      // searching a frontier viewpoint
  kHome,          // planning the way home
  kFinished,
};
std::string_view toString(Stage s);

struct IterationRecord {
  std::int32_t index = 0;
  double t_start_s = 0.0;
  std::int32_t bn_voxels = 0;
  std::int32_t clusters = 0;
  std::int32_t vertices = 0;
  std::int32_t uninspectable_voxels = 0;
  double tour_cost_m = 0.0;
  std::int32_t tour_viewpoints = 0;
  std::int32_t lazy_rounds = 0;
  std::int32_t pending_voxels = 0;
  std::int32_t deferred_voxels = 0;
  double compute_s = 0.0;   // wall clock (when one was given), 0 otherwise
  double stage_s[10] = {};  // of which per stage (index: Stage)
  bool frontier = false;
};

inline constexpr std::size_t kPlanStatusCount = static_cast<std::size_t>(motion::PlanStatus::kPathTooLong) + 1;

struct PlannerCounters {
  std::uint64_t iterations = 0;
  std::uint64_t legs = 0;
  std::uint64_t frontier_legs = 0;
  std::uint64_t look_turns = 0;      // quarter turns in place when no frontier was reachable
  std::uint64_t leg_plan_failures = 0;
  std::uint64_t viewpoints_skipped = 0;   // already inspected when their turn came
  std::uint64_t blacklisted = 0;
  std::uint64_t lazy_updates = 0;         // edges whose cost the lazy evaluation replaced
  std::uint64_t lazy_leg_failures = 0;    // first legs the lazy evaluation found no path for (not in leg_plan_failures)
  std::uint64_t leg_snapshots = 0;        // collision snapshots made for a leg (the iteration's too old or too small)
  std::uint64_t leg_checks = 0;           // in-flight checks of the rest of a leg (leg_check_period_s)
  std::uint64_t legs_blocked = 0;         // of which found structure mapped across it: the executive stopped
  std::uint64_t leg_check_lookups = 0;    // map lookups those checks made
  std::uint64_t warm_starts = 0;          // iterations whose solve started from the previous tour
  std::uint64_t polar_joined_iteration = 0;  // the iteration polar viewpoints joined in (defer_polar; 0: not yet)
  std::uint64_t crowded_builds = 0;       // instances built again with crowded_shots_per_voxel (capacity full)
  std::uint64_t warm_struck_left_out = 0; // stops left out of that seed: their leg had failed once (budget_strikes)
  std::uint64_t frontier_targets_tried = 0;
  std::uint64_t snapshot_failures = 0;
  std::uint64_t captures = 0;
  std::uint64_t capture_queue_overflow = 0;
  std::uint64_t build_failures = 0;
  std::uint64_t solves_time_capped = 0;   // solves ended by gtsp_time_us before their work budget (flight)
  std::uint64_t escapes = 0;
  std::uint64_t reopened_voxels = 0;      // BI voxels made BN again: every inspected face since seen covered
  // Queries of the map's infrastructure (reopening, frontier targets, the finish list) that filled
  // their scratch (4 x planner.max_voxels) and so saw only part of the structure: raise max_voxels.
  std::uint64_t infrastructure_truncated = 0;
  std::uint64_t planned_voxels = 0;       // BN voxels the stops flown to were planned to inspect
  // Planned voxels the picture missed, by the rule's first failing condition for the voxel's best
  // face (against the map, with the pose the picture was actually taken from).
  std::uint64_t missed_distance = 0, missed_cone = 0, missed_fov = 0, missed_occluded = 0, missed_other = 0;
  // missed_other split: already BI (an earlier picture), vanished (now free or unknown), covered (the face's
  // neighbour is occupied now); the rest of missed_other became an obstacle.
  std::uint64_t missed_already = 0, missed_vanished = 0, missed_covered = 0;
  std::uint64_t planned_voxels_hit = 0;   // of which inspected by the picture taken there
  std::uint64_t observe_legs = 0;         // legs to observation stops (no picture)
  std::uint64_t blocked_retreats = 0;     // of which along the flown track unchecked: the start is blocked, or the checked track ends within 2 m
  std::uint64_t retreats = 0;             // legs back along the track out of a pocket (stuck_failures)
  std::uint64_t voxels_given_up = 0;      // BN voxels left out after max_voxel_misses missed pictures
  std::uint64_t budget_strikes = 0;       // leg plans out of budget that did not blacklist their stop
  std::uint64_t stops_covered_later = 0;  // tour stops passed over: a later stop plans every voxel they still had (skip_stops_covered_later)
  std::uint64_t stops_deferred = 0;       // tour stops left to the next iteration after a leg found no path (deferStopsLike)
  std::uint64_t pockets_blacklisted = 0;  // 4x4x4-voxel blocks whose lattice points all went (two stops there with no path)
  std::uint64_t reversed_legs = 0;        // legs found by the search from the goal after the one from the start found none
  // At the finish, the BN voxels left (uninspectable()) by why: occupied all round; faces only
  // towards unmapped space; given up after missed pictures; a face towards mapped free space and no
  // viewpoint left.
  std::uint64_t uninspectable_no_face = 0, uninspectable_unmapped_face = 0, uninspectable_given_up = 0, uninspectable_no_viewpoint = 0;
  motion::PlanStatus last_leg_failure = motion::PlanStatus::kSolved;  // why the last failed leg plan failed
  std::uint64_t leg_failures_by_status[kPlanStatusCount] = {};  // leg_plan_failures by why (index: PlanStatus)
  motion::LazyOutcome last_lazy = motion::LazyOutcome::kAccepted;
};

// The leg planner seen by the lazy edge evaluation: a leg that starts where the vehicle is but
// where the collision snapshot calls it blocked (it hovers a little off its viewpoint, next to
// unmapped space) starts at the nearest free point instead (escapePoint()).
class EscapingLegPlanner final : public motion::LegPlanner {
 public:
  EscapingLegPlanner(motion::PointToPointPlanner& inner, const motion::CollisionChecker& checker) : inner_(inner), checker_(checker) {}
  motion::LegPlan planLeg(const motion::Vec3& from_m, const motion::Vec3& to_m, exec::Budget& budget) override;

 private:
  motion::PointToPointPlanner& inner_;
  const motion::CollisionChecker& checker_;
};

// The nearest point within max_m of p (26 directions, steps of 0.1 m) that the checker calls
// free; nullopt when there is none. p itself when it is free.
std::optional<motion::Vec3> escapePoint(const motion::CollisionChecker& checker, const motion::Vec3& p, double max_m = 1.5);

// The least distance between the segment a-b and the box of a voxel the view calls occupied (the
// planner passes its MapOccupancy, so this agrees with the collision snapshot on what is occupied),
// cap_m when none is nearer. Exact per box (motion::segmentBoxDistanceSq); `lookups` (if given)
// counts the voxels looked up.
double occupiedClearanceM(const motion::OccupancyView& view, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double cap_m,
                          std::uint64_t* lookups = nullptr);

// Where to look at a frontier cell from (an unknown cell beside the structure): a point of known
// free space (clearance_m) min_m..max_m from it, in steps of 2.5 m, inside the bounds, with a line
// of sight to it; the nearest to the vehicle, favouring the `prefer` side. nullopt: none yet.
struct FrontierLook {
  double min_m = 3.0;
  double max_m = 8.0;
  double clearance_m = 1.1;
  double max_elevation_rad = 0.0;  // shallow looks from above, inside the LiDAR's field (0: only the 26 lattice directions)
  Eigen::Vector3d bounds_min_enu_m = Eigen::Vector3d::Constant(-1e9);
  Eigen::Vector3d bounds_max_enu_m = Eigen::Vector3d::Constant(1e9);
};
std::optional<Eigen::Vector3d> frontierVantage(const map::SemanticMap& map, const map::VoxelIndex& cell, const Eigen::Vector3d& prefer,
                                               const Eigen::Vector3d& vehicle_enu_m, const FrontierLook& look, exec::Budget& budget);

// Whether every voxel stop `index` of a tour still has to inspect (still_to_inspect(voxel)) is
// planned for a later stop too: a picture stop (not `observe`) not left to the next iteration (not
// `deferred`). False for an observation stop and for a stop with nothing left (skipped anyway).
// Stop: voxel_begin, voxel_count (its planned faces in `faces`), observe, deferred.
template <class Stop, class StillToInspect>
bool coveredByLaterStops(std::span<const Stop> stops, std::span<const inspect::FaceRef> faces, std::size_t index,
                         const StillToInspect& still_to_inspect) {
  const Stop& s = stops[index];
  if (s.observe) return false;
  bool any = false;
  for (std::int32_t i = 0; i < s.voxel_count; ++i) {
    const map::VoxelIndex v = faces[static_cast<std::size_t>(s.voxel_begin + i)].voxel;
    if (!still_to_inspect(v)) continue;
    any = true;
    bool later = false;
    for (std::size_t j = index + 1; j < stops.size() && !later; ++j) {
      const Stop& t = stops[j];
      if (t.observe || t.deferred) continue;
      for (std::int32_t k = 0; k < t.voxel_count && !later; ++k) later = faces[static_cast<std::size_t>(t.voxel_begin + k)].voxel == v;
    }
    if (!later) return false;
  }
  return any;
}

class InspectionPlanner final : public LegSource {
 public:
  // wall_clock may be null (no compute timing).
  InspectionPlanner(const PlannerSettings& settings, map::SemanticMap& map, const exec::Clock* wall_clock = nullptr);
  ~InspectionPlanner() override;

  // --- the planner task ---
  void step(exec::Budget& budget);
  // Map integration must not change the map while this is true.
  bool mapFrozen() const { return stage_ == Stage::kGenerate; }
  // The executive's position, every frame (also records the flown space).
  void observeVehicle(const VehicleView& v);

  // --- LegSource (the mission task) ---
  void observe(const VehicleView& vehicle) override { observeVehicle(vehicle); }
  LegRequest nextLeg(const VehicleView& vehicle, Leg& out) override;
  void onCapture(const CaptureReport& capture) override;
  void onLegAborted(const VehicleView& vehicle) override;
  bool legBlocked() const override { return leg_blocked_; }
  bool homeReached() const override { return home_reached_; }

  Stage stage() const { return stage_; }
  const PlannerCounters& counters() const { return counters_; }
  // Whether the viewpoint generator offers polar viewpoints now (PlannerSettings::defer_polar).
  bool polarViewpointsOn() const { return generator_.polarEnabled(); }
  std::span<const IterationRecord> iterations() const { return iterations_; }
  double maxIterationComputeS() const { return max_iteration_s_; }
  double totalComputeS() const { return total_compute_s_; }
  const inspect::InspectionBook& book() const { return book_; }
  // BN voxels left when the mission finished (no viewpoint from any mapped free position).
  std::span<const map::VoxelIndex> uninspectable() const { return uninspectable_; }
  std::string_view finishReason() const { return finish_reason_; }
  // One line for the log: "stage=... iterations=... legs=..." (no wall-clock figure: the flight log
  // of a SITL run must not depend on the host's speed).
  std::size_t describe(std::span<char> out) const;

 private:
  struct TourStop {
    Eigen::Vector3d position_enu_m;
    inspect::CameraPose pose;
    std::int32_t voxel_begin = 0;   // planned faces in tour_faces_
    std::int32_t voxel_count = 0;
    inspect::PositionKey key = 0;
    bool observe = false;  // an observation stop: fly there, no picture (its voxels get mapped)
    bool deferred = false; // left to the next iteration: a leg to it would fail as one just did (deferStopsLike)
  };

  void beginIteration(bool frontier);
  void reopenCoveredVoxels();
  // infra_scratch_ := the map's infrastructure voxels, faces exposed as the inspection rule has it
  // (a neighbour not occupied).
  void ruleInfrastructure(bool uninspected_only, bool require_exposed);
  void stepBuild();
  void loadTour();  // the solver's best tour as stops
  void warmStartFromTour();  // the new instance's solve starts from what is left of the flown tour
  void stepSnapshot();
  void stepLazy(exec::Budget& budget);
  void stepTourLeg(exec::Budget& budget);
  void serveTourLeg(exec::Budget& budget);  // the next useful stop of the current tour
  // After a leg to `failed` found no path from here: the tour's later stops at the same position
  // (another picture from there: the same search from the same start) and, for a polar sample,
  // its later polar stops within pocket_radius_m (the same pocket: a tilted LiDAR maps free space
  // inside a silo or behind pipes that no path enters) are deferred to the next iteration, the
  // polar ones struck as if they had failed once (blameGoal). Before this, silo (scene seed 5) tried
  // 35 samples inside one silo one after another from one place in 0.35 s, 0.8 s of computation.
  void deferStopsLike(const TourStop& failed);
  void stepFrontier(exec::Budget& budget);
  void stepHome(exec::Budget& budget);
  void processCaptures(exec::Budget& budget);
  void startFlying(const Leg& leg);             // the leg just handed out (its clearance floors)
  void checkFlyingLeg(exec::Budget& budget);    // leg_check_period_s
  // Collision snapshot of the box round a and b (and the tour's stops when around_tour), grown by
  // snapshot_margin_m; whole_bounds: the planning bounds.
  bool prepareSnapshot(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool whole_bounds, bool around_tour = true);
  // Plans vehicle -> goal into pending_leg_ (true on success).
  bool planLegTo(const Eigen::Vector3d& goal, exec::Budget& budget);
  bool stopStillUseful(const TourStop& s) const;
  // Every voxel the stop still has to inspect is planned for a later stop of the tour too
  // (pictures since the solve took the rest): flying there would do only what that stop does.
  bool stopCoveredLater(std::size_t index) const;
  // A leg plan failed: counts towards being stuck; true when the goal is to blame (blacklist it).
  bool blameGoal(inspect::PositionKey key);
  // Blacklists a blamed stop's position, with its neighbourhood and (polar) its pocket's block; a
  // lattice stop with no path (`no_path`: the planner ran out of budget or nodes) marks its block,
  // and the second such stop in a block blacklists the block's lattice points.
  void blacklistPosition(inspect::PositionKey key, const Eigen::Vector3d& position_enu_m, bool no_path);
  void noteMissedVoxel(map::VoxelIndex v);
  // Back along the breadcrumbs (see PlannerSettings::stuck_failures) into pending_leg_.
  bool planRetreat();
  void finish(std::string_view reason);
  bool inBounds(const Eigen::Vector3d& p) const;

  PlannerSettings settings_;
  map::SemanticMap& map_;
  const exec::Clock* wall_clock_;
  FlownSpace flown_;
  MapOccupancy occupancy_;
  inspect::ViewpointGenerator generator_;
  inspect::GtspBuilder builder_;
  gtsp::Instance instance_;
  std::unique_ptr<gtsp::TourSolver> solver_;
  motion::CollisionChecker checker_;
  motion::PointToPointPlanner leg_planner_;
  motion::LazyEdgeEvaluator lazy_;
  EscapingLegPlanner escaping_;
  inspect::InspectionBook book_;
  inspect::ViewpointBlacklist blacklist_;
  inspect::KeySet frontier_tried_;

  Eigen::Vector3d bounds_min_enu_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d bounds_max_enu_m_ = Eigen::Vector3d::Zero();
  Stage stage_ = Stage::kIdle;
  bool leg_wanted_ = false;
  bool leg_ready_ = false;
  bool home_reached_ = false;
  bool going_home_ = false;
  double snapshot_t_s_ = -1e300;  // sim time the collision snapshot was prepared
  Leg pending_leg_;
  // The first this many segments of pending_leg_ may pass closer than the clearance (an escape, a
  // retreat, a turn in place): their in-flight floor is what they have when handed out.
  std::int32_t pending_near_segments_ = 0;
  Leg flying_leg_;                                   // the leg the executive flies
  std::vector<double> flying_floor_m_ = std::vector<double>(kMaxLegPoints);  // per segment
  bool flying_ = false;
  bool leg_blocked_ = false;
  std::int32_t flying_segment_ = 0;                  // the segment the vehicle is on
  double next_leg_check_s_ = 0.0;
  VehicleView vehicle_;
  bool have_vehicle_ = false;
  double mission_start_s_ = -1.0;
  double iteration_start_s_ = 0.0;
  std::uint64_t solve_work_ = 0;
  exec::TimeUs solve_us_ = 0;  // the iteration's solve calls on their budgets' clock (deadline budgets only)
  double iteration_wall_s_ = 0.0;
  double max_iteration_s_ = 0.0;
  double total_compute_s_ = 0.0;

  std::vector<TourStop> tour_;
  std::vector<inspect::FaceRef> tour_faces_;  // the faces each stop is planned to inspect
  std::size_t tour_next_ = 0;
  std::vector<inspect::Viewpoint> viewpoint_scratch_;
  std::vector<std::pair<inspect::PositionKey, gtsp::VertexId>> vertex_keys_;  // warm start: the instance's vertices by position
  std::vector<gtsp::VertexId> warm_order_;
  std::vector<inspect::Capture> capture_queue_;
  std::size_t capture_n_ = 0;
  std::vector<map::InfraVoxel> infra_scratch_;
  std::vector<map::VoxelIndex> uninspectable_;
  std::vector<IterationRecord> iterations_;
  std::string finish_reason_;
  PlannerCounters counters_;
  std::int32_t frontier_failures_in_row_ = 0;
  std::int32_t start_blocked_in_row_ = 0;        // leg plans in a row whose start was in collision (a leg planned resets it)
  std::int32_t look_turns_ = 0;                  // quarter turns made round look_origin_
  Eigen::Vector3d look_origin_ = Eigen::Vector3d::Constant(1e9);
  double retry_at_s_ = 0.0;
  std::vector<inspect::FaceRef> served_faces_;  // planned faces (of BN voxels) of the stop being flown to
  // Each queued capture's planned faces (served_faces_ when it was taken), in queue order.
  std::vector<inspect::FaceRef> capture_planned_;
  inspect::KeySet struck_;
  inspect::KeySet pocket_marked_;                // blocks with one lattice stop blacklisted for want of a path
  inspect::KeySet observed_;                     // observation stops already flown to
  inspect::KeySet given_up_;                     // BN voxels given up (noteMissedVoxel)
  std::vector<inspect::PositionKey> miss_key_list_ = std::vector<inspect::PositionKey>(4096);  // voxels missed, with counts
  std::vector<std::int32_t> miss_count_ = std::vector<std::int32_t>(4096);
  std::size_t miss_n_ = 0;                       // stops that failed once for lack of budget
  std::vector<Eigen::Vector3d> breadcrumbs_;     // ring: positions flown, >= 1 m apart
  std::size_t crumb_head_ = 0, crumb_count_ = 0;
  bool climbed_ = false;                         // within kClimbDoneToleranceM of the take-off altitude once: crumbs from then on
  std::int32_t stuck_count_ = 0;
  std::int32_t home_retreats_ = 0;
  Eigen::Vector3d stuck_origin_ = Eigen::Vector3d::Constant(1e9);
  std::vector<std::uint32_t> capture_planned_n_;  // per capture_queue_ slot
  std::size_t capture_planned_used_ = 0;
};

}  // namespace gatsbi::mission
