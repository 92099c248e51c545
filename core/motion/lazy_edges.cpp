#include "core/motion/lazy_edges.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::motion {

const char* toString(LegVerdict v) {
  switch (v) {
    case LegVerdict::kWithinDd: return "within DD";
    case LegVerdict::kKnown: return "already evaluated";
    case LegVerdict::kUpdated: return "updated and re-solved";
    case LegVerdict::kNoPath: return "no path";
  }
  return "unknown";
}

const char* toString(LazyOutcome o) {
  switch (o) {
    case LazyOutcome::kAccepted: return "accepted";
    case LazyOutcome::kBlacklist: return "blacklist viewpoint";
    case LazyOutcome::kNothingToFly: return "nothing to fly";
    case LazyOutcome::kStartBlocked: return "start blocked";
    case LazyOutcome::kBudgetExhausted: return "budget exhausted";
    case LazyOutcome::kRoundLimit: return "round limit";
    case LazyOutcome::kSolverError: return "solver error";
    case LazyOutcome::kPlannerError: return "planner error";
  }
  return "unknown";
}

LazyEdgeEvaluator::LazyEdgeEvaluator(const LazyConfig& config, const exec::Clock* clock)
    : config_(config),
      clock_(clock),
      log_(static_cast<std::size_t>(std::max(config.max_rounds, 1)) + 1),
      evaluated_(2 * static_cast<std::size_t>(std::max(config.max_rounds, 1))) {
  config_.max_rounds = std::max(config_.max_rounds, 1);
}

bool LazyEdgeEvaluator::wasEvaluated(gtsp::VertexId from, gtsp::VertexId to) const {
  for (std::int32_t i = 0; i < evaluated_count_; ++i) {
    const Evaluated& e = evaluated_[static_cast<std::size_t>(i)];
    if (e.from == from && e.to == to) return true;
  }
  return false;
}

gtsp::SolveResult LazyEdgeEvaluator::resolve(gtsp::TourSolver& solver, exec::Budget& budget) {
  exec::Budget child = childBudget(budget, clock_, config_.resolve_time_fraction, config_.resolve_work_units);
  gtsp::SolveResult r = solver.solve(child);
  budget.charge(child.workUsed());
  return r;
}

LazyResult LazyEdgeEvaluator::run(gtsp::Instance& instance, gtsp::TourSolver& solver, LegPlanner& planner,
                                  exec::Budget& budget) {
  log_count_ = 0;
  evaluated_count_ = 0;
  LazyResult res;
  const auto done = [&](LazyOutcome o) {
    res.outcome = o;
    res.decisions = {log_.data(), static_cast<std::size_t>(log_count_)};
    return res;
  };
  if (!solver.hasTour()) {
    const gtsp::SolveResult sr = resolve(solver, budget);
    res.solver_status = sr.status;
    if (!solver.hasTour()) return done(LazyOutcome::kSolverError);
  }
  for (std::int32_t round = 0; round < config_.max_rounds; ++round) {
    res.rounds = round + 1;
    const std::span<const gtsp::VertexId> tour = solver.bestTour();
    if (tour.size() < 2) return done(LazyOutcome::kNothingToFly);
    if (budget.exhausted()) return done(LazyOutcome::kBudgetExhausted);
    const gtsp::VertexId from = tour[0], to = tour[1];
    res.from = from;
    res.to = to;
    const gtsp::Point3& pa = instance.point(from);
    const gtsp::Point3& pb = instance.point(to);
    const Vec3 a{pa.x_m, pa.y_m, pa.z_m}, b{pb.x_m, pb.y_m, pb.z_m};
    const double euclid = distance(a, b);
    LegDecision& d = log_[static_cast<std::size_t>(log_count_++)];
    d = LegDecision{};
    d.round = round;
    d.from = from;
    d.to = to;
    d.euclidean_m = euclid;
    d.tour_cost_before = solver.bestCost();
    d.tour_cost_after = d.tour_cost_before;
    if (wasEvaluated(from, to)) {
      d.verdict = LegVerdict::kKnown;
      d.planned_m = instance.travelCost(from, to);
      d.ratio = euclid > 0.0 ? d.planned_m / euclid : 1.0;
      d.plan_status = PlanStatus::kSolved;
      res.planned_m = d.planned_m;
      return done(LazyOutcome::kAccepted);
    }
    const std::uint64_t work0 = budget.workUsed();
    const LegPlan leg = planner.planLeg(a, b, budget);
    d.plan_status = leg.status;
    if (!hasPath(leg.status)) {
      d.verdict = LegVerdict::kNoPath;
      d.work_used = budget.workUsed() - work0;
      switch (leg.status) {
        case PlanStatus::kStartInCollision:
        case PlanStatus::kStartOutsideBounds: return done(LazyOutcome::kStartBlocked);
        case PlanStatus::kNotPrepared:
        case PlanStatus::kInvalidInput: return done(LazyOutcome::kPlannerError);
        case PlanStatus::kNoPathWithinBudget:
          // Running out of the shared budget proves nothing about the viewpoint.
          if (leg.caller_limited || budget.exhausted()) return done(LazyOutcome::kBudgetExhausted);
          break;
        default: break;
      }
      res.blacklisted = to;
      return done(LazyOutcome::kBlacklist);
    }
    d.planned_m = leg.length_m;
    d.ratio = euclid > 0.0 ? leg.length_m / euclid : 1.0;
    if (leg.length_m <= config_.dd_ratio * euclid + 1e-9) {
      d.verdict = LegVerdict::kWithinDd;
      d.work_used = budget.workUsed() - work0;
      res.planned_m = leg.length_m;
      return done(LazyOutcome::kAccepted);
    }
    // The Euclidean estimate was poor: use the planned length and re-solve.
    d.verdict = LegVerdict::kUpdated;
    // Edges carry the instance's visit cost on top of the travel: keep it on the new length.
    const double euclid_back = instance.travelCost(to, from);
    const double cost_there = leg.length_m + instance.edgeVisitCost(from, to);
    const double cost_back = leg.length_m + instance.edgeVisitCost(to, from);
    gtsp::Status st = instance.setCost(from, to, cost_there);
    if (st == gtsp::Status::kOk) st = solver.updateCost(from, to, cost_there);
    evaluated_[static_cast<std::size_t>(evaluated_count_++)] = {from, to};
    if (st == gtsp::Status::kOk && config_.symmetric_update && std::abs(euclid_back - euclid) <= 1e-9 * std::max(1.0, euclid)) {
      st = instance.setCost(to, from, cost_back);
      if (st == gtsp::Status::kOk) st = solver.updateCost(to, from, cost_back);
      evaluated_[static_cast<std::size_t>(evaluated_count_++)] = {to, from};
    }
    if (st != gtsp::Status::kOk) {
      res.solver_status = st;
      d.work_used = budget.workUsed() - work0;
      return done(LazyOutcome::kSolverError);
    }
    const gtsp::SolveResult sr = resolve(solver, budget);
    res.solver_status = sr.status;
    d.tour_cost_after = solver.bestCost();
    const std::span<const gtsp::VertexId> after = solver.bestTour();
    d.next_after = after.size() >= 2 ? after[1] : gtsp::kNoVertex;
    d.work_used = budget.workUsed() - work0;
  }
  return done(LazyOutcome::kRoundLimit);
}

}  // namespace gatsbi::motion
