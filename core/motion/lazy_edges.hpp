#pragma once
// Lazy edge evaluation ("GTSP-Based View Point Selection" in the paper): before the vehicle flies
// the next leg of the tour, that leg is planned for real. If its planned length exceeds
// dd_ratio (DD, default 1.25) times its Euclidean length, the edge's cost in the GTSP instance
// (and the solver's mirror of it) becomes the planned length and the tour is re-solved; this
// repeats until the first leg is within DD of its Euclidean length (or was already evaluated:
// its cost is then the true one and the solver still chose it). A leg without a path ends the
// evaluation with the viewpoint to blacklist; what blacklisting means is the caller's choice.
//
// Inputs: the instance and its loaded solver (the tour starts at the instance's start vertex,
// the vehicle), a LegPlanner, a Budget. Outputs: LazyResult with the accepted first leg (or why
// none), and the decision log, one LegDecision per step, for the flight log.
//
// Budget: shared by the leg plans and the re-solves (each re-solve gets at most
// resolve_work_units; with a clock also at most resolve_time_fraction of the time left; each leg
// plan is capped by the planner's own configuration). Memory: the decision log and the table of
// evaluated edges are allocated in the constructor (max_rounds); run() never allocates.
#include <cstdint>
#include <span>
#include <vector>

#include "core/exec/budget.hpp"
#include "core/exec/clock.hpp"
#include "core/gtsp/instance.hpp"
#include "core/gtsp/solver.hpp"
#include "core/motion/planner.hpp"

namespace gatsbi::motion {

struct LazyConfig {
  double dd_ratio = 1.25;
  std::int32_t max_rounds = 32;
  std::uint64_t resolve_work_units = 200'000;
  double resolve_time_fraction = 0.25;
  // Also set the reverse edge (to -> from) when its cost is still the Euclidean one.
  bool symmetric_update = true;
};

enum class LegVerdict : std::uint8_t {
  kWithinDd = 0,  // planned length <= DD x Euclidean: fly it
  kKnown,         // this edge was evaluated before and carries its planned cost: fly it
  kUpdated,       // planned length > DD x Euclidean: cost updated, tour re-solved
  kNoPath,        // the planner found no path (see plan_status)
};
const char* toString(LegVerdict v);

struct LegDecision {
  std::int32_t round = 0;
  gtsp::VertexId from = gtsp::kNoVertex;
  gtsp::VertexId to = gtsp::kNoVertex;
  double euclidean_m = 0.0;
  double planned_m = 0.0;  // 0 when there is no path
  double ratio = 0.0;      // planned / Euclidean (0 when there is no path)
  LegVerdict verdict = LegVerdict::kWithinDd;
  PlanStatus plan_status = PlanStatus::kNotPrepared;
  gtsp::Cost tour_cost_before = 0.0;
  gtsp::Cost tour_cost_after = 0.0;     // after the re-solve (kUpdated), else = before
  gtsp::VertexId next_after = gtsp::kNoVertex;  // first leg target after the re-solve (kUpdated)
  std::uint64_t work_used = 0;          // by this step (plan + re-solve)
};

enum class LazyOutcome : std::uint8_t {
  kAccepted = 0,     // fly from -> to
  kBlacklist,        // no path to `blacklisted` (the first leg's target)
  kNothingToFly,     // the tour has fewer than two vertices
  kStartBlocked,     // the vehicle's own position is not a valid start (see plan status)
  kBudgetExhausted,  // ran out before a leg was accepted
  kRoundLimit,       // max_rounds updates without an accepted leg
  kSolverError,      // the solver has no tour or rejected an update (see solver_status)
  kPlannerError,     // the planner cannot plan at all (no map snapshot, invalid input)
};
const char* toString(LazyOutcome o);

struct LazyResult {
  LazyOutcome outcome = LazyOutcome::kSolverError;
  gtsp::VertexId from = gtsp::kNoVertex;
  gtsp::VertexId to = gtsp::kNoVertex;
  gtsp::VertexId blacklisted = gtsp::kNoVertex;
  double planned_m = 0.0;  // of the accepted leg
  std::int32_t rounds = 0;
  gtsp::Status solver_status = gtsp::Status::kOk;
  std::span<const LegDecision> decisions;  // valid until the next run()
};

class LazyEdgeEvaluator {
 public:
  // `clock` (optional) must be the clock of the budgets passed to run().
  explicit LazyEdgeEvaluator(const LazyConfig& config, const exec::Clock* clock = nullptr);

  // Edges evaluated by an earlier run() are not remembered: the instance may have been rebuilt.
  LazyResult run(gtsp::Instance& instance, gtsp::TourSolver& solver, LegPlanner& planner, exec::Budget& budget);

 private:
  struct Evaluated {
    gtsp::VertexId from;
    gtsp::VertexId to;
  };
  bool wasEvaluated(gtsp::VertexId from, gtsp::VertexId to) const;
  gtsp::SolveResult resolve(gtsp::TourSolver& solver, exec::Budget& budget);

  LazyConfig config_;
  const exec::Clock* clock_;
  std::vector<LegDecision> log_;
  std::int32_t log_count_ = 0;
  std::vector<Evaluated> evaluated_;
  std::int32_t evaluated_count_ = 0;
};

}  // namespace gatsbi::motion
