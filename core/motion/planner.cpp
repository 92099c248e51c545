#include "core/motion/planner.hpp"

#include <algorithm>

namespace gatsbi::motion {

exec::Budget childBudget(const exec::Budget& parent, const exec::Clock* clock, double time_fraction,
                         std::uint64_t work_cap) {
  const std::uint64_t work = std::min(parent.workLeft(), work_cap);
  if (clock != nullptr && parent.hasDeadline()) {
    const exec::TimeUs left = parent.timeLeftUs();
    const double f = std::clamp(time_fraction, 0.0, 1.0);
    const exec::TimeUs deadline = parent.deadlineUs() - left + static_cast<exec::TimeUs>(static_cast<double>(left) * f);
    return exec::Budget(clock, deadline, work);
  }
  return exec::Budget(nullptr, exec::Budget::kNoDeadline, work);
}

PointToPointPlanner::PointToPointPlanner(const PlannerConfig& config, const CollisionChecker& checker,
                                         const exec::Clock* clock)
    : config_(config),
      clock_(clock),
      rrt_(config.rrt, checker),
      shortener_(config.shortcut, checker),
      path_(std::max(config.rrt.max_path_points, config.shortcut.max_points)) {}

PlannerResult PointToPointPlanner::plan(const Vec3& start_m, const Vec3& goal_m, exec::Budget& budget) {
  return planCapped(start_m, goal_m, budget, 0);
}

PlannerResult PointToPointPlanner::planCapped(const Vec3& start_m, const Vec3& goal_m, exec::Budget& budget,
                                              std::uint64_t work_cap) {
  PlannerResult r;
  path_.clear();
  const std::uint64_t left = work_cap == 0 ? budget.workLeft() : std::min(work_cap, budget.workLeft());
  const std::uint64_t shortcut_work = config_.shortcut.max_work == 0 ? left / 4 : config_.shortcut.max_work;
  const std::uint64_t reserve = std::min(shortcut_work, left / 4);
  const std::uint64_t rrt_work = std::max<std::uint64_t>(left - reserve, 1);  // 0 would mean "no cap"
  const std::uint64_t configured = config_.rrt.max_work == 0 ? exec::Budget::kNoWorkLimit : config_.rrt.max_work;
  const std::uint64_t used_before = budget.workUsed();
  const std::uint64_t parent_left = budget.workLeft();
  bool time_stop = false;
  if (clock_ != nullptr && budget.hasDeadline()) {
    // Stop the RRT* early enough in time to leave the shortening its share.
    exec::Budget rrt_budget = childBudget(budget, clock_, 1.0 - config_.shortcut_time_fraction, std::min(rrt_work, configured));
    r.rrt = rrt_.plan(start_m, goal_m, rrt_budget);
    budget.charge(rrt_budget.workUsed());
    time_stop = rrt_budget.timeLeftUs() == 0;
    // Stopped by the clock without a path: the shortening's share has nothing to work on, so most
    // of it goes to the same search (the tree and the sample sequence continue).
    const std::uint64_t rrt_cap = std::min(rrt_work, configured);
    if (config_.late_search_fraction > 0.0 && r.rrt.status == PlanStatus::kNoPathWithinBudget && time_stop &&
        !r.rrt.pool_full && !budget.exhausted() && rrt_budget.workUsed() < rrt_cap) {
      const std::uint64_t first_work = r.rrt.work_used;
      exec::Budget late = childBudget(budget, clock_, config_.late_search_fraction, rrt_cap - rrt_budget.workUsed());
      r.rrt = rrt_.resume(late);
      r.rrt.work_used += first_work;
      budget.charge(late.workUsed());
      time_stop = late.timeLeftUs() == 0;
    }
  } else {
    rrt_.setMaxWork(std::min(rrt_work, configured));
    r.rrt = rrt_.plan(start_m, goal_m, budget);
    rrt_.setMaxWork(config_.rrt.max_work);
    time_stop = budget.hasDeadline() && budget.timeLeftUs() == 0;
  }
  r.status = r.rrt.status;
  if (r.status == PlanStatus::kNoPathWithinBudget) {
    // Whose limit stopped the search: the caller's (deadline, or its work left was the tighter
    // limit) or the planner's own caps (leg cap, RrtConfig::max_work)?
    const std::uint64_t own = std::min(work_cap == 0 ? exec::Budget::kNoWorkLimit : work_cap, configured);
    r.caller_limited = time_stop || budget.exhausted() || parent_left <= own;
  }
  if (hasPath(r.rrt.status)) {
    path_.assign(rrt_.path());
    if (work_cap != 0) {
      const std::uint64_t spent = budget.workUsed() - used_before;
      const std::uint64_t rest = spent >= work_cap ? 0 : work_cap - spent;
      exec::Budget capped = childBudget(budget, clock_, 1.0, rest);
      if (rest > 0) r.shortcut = shortener_.shorten(path_, capped);
      budget.charge(capped.workUsed());
    } else {
      r.shortcut = shortener_.shorten(path_, budget);
    }
    r.length_m = path_.lengthM();
  }
  last_ = r;
  return r;
}

LegPlan PointToPointPlanner::planLeg(const Vec3& from_m, const Vec3& to_m, exec::Budget& budget) {
  const PlannerResult r = planCapped(from_m, to_m, budget, config_.leg_work_cap);
  return {r.status, r.length_m, r.caller_limited};
}

}  // namespace gatsbi::motion
