#include "core/motion/planner.hpp"

#include <algorithm>
#include <cmath>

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

namespace {
// `fraction` of `units`, rounded, at least 1 (0 would mean "no cap"); no limit stays no limit.
std::uint64_t shareOf(std::uint64_t units, double fraction) {
  if (fraction >= 1.0 || units > (std::uint64_t{1} << 52)) return units;  // all, or as good as no limit
  return std::max<std::uint64_t>(static_cast<std::uint64_t>(std::llround(static_cast<double>(units) * std::max(fraction, 0.0))), 1);
}
// The earlier search's effort, added to the later one's.
void addEffort(PlanResult& into, const PlanResult& earlier) {
  into.iterations += earlier.iterations;
  into.segment_checks += earlier.segment_checks;
  into.work_used += earlier.work_used;
}
}  // namespace

PlannerResult PointToPointPlanner::planCapped(const Vec3& start_m, const Vec3& goal_m, exec::Budget& budget,
                                              std::uint64_t work_cap) {
  PlannerResult r;
  path_.clear();
  // `all` is the query's budget; the search from the goal's share comes off it first, and `one`
  // (the rest) is split as a one-search query's would be: search, then shortening.
  const std::uint64_t all = work_cap == 0 ? budget.workLeft() : std::min(work_cap, budget.workLeft());
  const double reverse_fraction = std::clamp(config_.reverse_search_fraction, 0.0, 0.95);
  const std::uint64_t one = reverse_fraction > 0.0 ? shareOf(all, 1.0 - reverse_fraction) : all;
  const std::uint64_t shortcut_work = config_.shortcut.max_work == 0 ? one / 4 : config_.shortcut.max_work;
  const std::uint64_t reserve = std::min(shortcut_work, one / 4);
  const std::uint64_t rrt_work = std::max<std::uint64_t>(one - reserve, 1);  // 0 would mean "no cap"
  const std::uint64_t configured = config_.rrt.max_work == 0 ? exec::Budget::kNoWorkLimit : config_.rrt.max_work;
  const std::uint64_t rrt_cap = std::min(rrt_work, configured);
  const std::uint64_t used_before = budget.workUsed();
  const std::uint64_t parent_left = budget.workLeft();
  const bool timed = clock_ != nullptr && budget.hasDeadline();
  // With a clock, the same split in time: the first search ends at first_end_us, a one-search
  // query's shortening at one_end_us; the second search ends where the shortening's share of
  // what is left begins (second_end_us).
  const exec::TimeUs now0_us = timed ? budget.deadlineUs() - budget.timeLeftUs() : 0;
  const double time_all = timed ? static_cast<double>(budget.timeLeftUs()) : 0.0;
  const double time_one = time_all * (1.0 - reverse_fraction);
  const exec::TimeUs one_end_us = now0_us + static_cast<exec::TimeUs>(time_one);
  const exec::TimeUs first_end_us = now0_us + static_cast<exec::TimeUs>(time_one * (1.0 - config_.shortcut_time_fraction));
  const exec::TimeUs second_end_us = now0_us + static_cast<exec::TimeUs>(time_all - time_one * config_.shortcut_time_fraction);
  bool time_stop = false;
  // One search from a to b, at most `work` units and, with a clock, until end_us.
  auto search = [&](const Vec3& a, const Vec3& b, exec::TimeUs end_us, std::uint64_t work) {
    PlanResult p;
    if (timed) {
      exec::Budget child(clock_, std::min(end_us, budget.deadlineUs()), std::min(budget.workLeft(), work));
      p = rrt_.plan(a, b, child);
      budget.charge(child.workUsed());
      time_stop = child.timeLeftUs() == 0;
    } else {
      rrt_.setMaxWork(work);
      p = rrt_.plan(a, b, budget);
      rrt_.setMaxWork(config_.rrt.max_work);
      time_stop = budget.hasDeadline() && budget.timeLeftUs() == 0;
    }
    return p;
  };
  r.rrt = search(start_m, goal_m, first_end_us, rrt_cap);
  std::uint64_t search_used = budget.workUsed() - used_before;
  // The search from the goal: its own share and what the first search left of its.
  const std::uint64_t second_cap = std::min(all - std::min(all, reserve), configured);
  if (reverse_fraction > 0.0 && noPathFound(r.rrt.status) && !budget.exhausted() && search_used < second_cap) {
    const PlanResult forward = r.rrt;
    // It starts where a path could not be found to, often a pocket narrower than the range (its
    // late search below keeps the short steps; they are reset at the end).
    rrt_.setShortStep(config_.reverse_short_step_fraction);
    r.rrt = search(goal_m, start_m, second_end_us, second_cap - search_used);
    addEffort(r.rrt, forward);
    r.reversed = true;
    search_used = budget.workUsed() - used_before;
  }
  const std::uint64_t search_cap = r.reversed ? second_cap : rrt_cap;
  // Stopped by the clock without a path: the shortening's share has nothing to work on, so most
  // of it goes to the same search (the tree and the sample sequence continue).
  if (timed && config_.late_search_fraction > 0.0 && r.rrt.status == PlanStatus::kNoPathWithinBudget && time_stop &&
      !r.rrt.pool_full && !budget.exhausted() && search_used < search_cap) {
    const PlanResult before = r.rrt;
    exec::Budget late = childBudget(budget, clock_, config_.late_search_fraction, search_cap - search_used);
    r.rrt = rrt_.resume(late);
    addEffort(r.rrt, before);
    budget.charge(late.workUsed());
    time_stop = late.timeLeftUs() == 0;
  }
  rrt_.setShortStep(config_.rrt.short_step_fraction);
  r.status = r.rrt.status;
  if (r.status == PlanStatus::kNoPathWithinBudget) {
    // Whose limit stopped the search: the caller's (deadline, or its work left was the tighter
    // limit) or the planner's own caps (leg cap, RrtConfig::max_work)?
    const std::uint64_t own = std::min(work_cap == 0 ? exec::Budget::kNoWorkLimit : work_cap, configured);
    r.caller_limited = time_stop || budget.exhausted() || parent_left <= own;
  }
  if (hasPath(r.rrt.status)) {
    path_.assign(rrt_.path());
    if (r.reversed) path_.reverse();
    // The shortening has what is left of the query's budget; after the first search, not the
    // second's share (unspent, it stays the caller's).
    const std::uint64_t limit = r.reversed ? all : one;
    const std::uint64_t spent = budget.workUsed() - used_before;
    const std::uint64_t rest = spent >= limit ? 0 : limit - spent;
    if (work_cap == 0 && !r.reversed && reverse_fraction == 0.0) {
      r.shortcut = shortener_.shorten(path_, budget);
    } else {
      exec::Budget capped = timed ? exec::Budget(clock_, r.reversed ? budget.deadlineUs() : std::min(one_end_us, budget.deadlineUs()), rest)
                                  : childBudget(budget, nullptr, 1.0, rest);
      if (rest > 0) r.shortcut = shortener_.shorten(path_, capped);
      budget.charge(capped.workUsed());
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
