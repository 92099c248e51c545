#pragma once
// The point-to-point planner the executive uses: RRT* and then shortening, inside one Budget.
// This is "our" side of `gatsbi-bench rrt` and the LegPlanner of the lazy edge evaluation.
//
// Budget split: the RRT* gets the caller's budget less a reserve for shortening — with a clock,
// its deadline is moved forward by shortcut_time_fraction of the time left; in work units, the
// reserve is min(shortcut.max_work, work left / 4). Shortening then gets what is left. With a
// clock, a search that ran out of its share without finding a path keeps going (same tree, same
// sample sequence) for late_search_fraction of the time the shortening would have had: there is
// nothing to shorten yet.
//
// Two trees, one after the other (reverse_search_fraction > 0): that fraction of the query's
// budget is kept for a search from the goal back to the start, and the rest is split as above.
// When the search from the start finds no path, the one from the goal gets its share and what the
// first left (with a clock: up to where the shortening's share begins, then the late search), and
// its path is flown reversed; when it does find one, the kept share is not spent, so the path is
// the one the query would have given without it. A goal deep inside a structure open only at its
// ends (a roofed deck, a tunnel) is hard to enter from outside: a tree grown outside must sample
// inside the opening, while a tree grown inside leaves through it for most samples beyond it.
// Nothing here reads a clock: the clock (optional) is the one the Budget
// was made with.
#include <cstdint>
#include <span>

#include "core/exec/budget.hpp"
#include "core/exec/clock.hpp"
#include "core/motion/collision_checker.hpp"
#include "core/motion/rrt_star.hpp"
#include "core/motion/shortcut.hpp"
#include "core/motion/waypoints.hpp"

namespace gatsbi::motion {

// A Budget that ends no later than `parent`: at most `work_cap` of the parent's remaining work
// units and, when a clock is given and the parent has a deadline, at `time_fraction` of the
// parent's remaining time. Charge the parent with child.workUsed() afterwards.
exec::Budget childBudget(const exec::Budget& parent, const exec::Clock* clock, double time_fraction,
                         std::uint64_t work_cap);

// What the lazy edge evaluation needs from a planner.
struct LegPlan {
  PlanStatus status = PlanStatus::kNotPrepared;
  double length_m = 0.0;  // of the path that would be flown; meaningful when hasPath(status)
  // kNoPathWithinBudget because the caller's budget ran short, not the planner's own leg cap:
  // that proves nothing about the goal.
  bool caller_limited = false;
};
class LegPlanner {
 public:
  virtual ~LegPlanner() = default;
  virtual LegPlan planLeg(const Vec3& from_m, const Vec3& to_m, exec::Budget& budget) = 0;
};

struct PlannerConfig {
  RrtConfig rrt;
  ShortcutConfig shortcut;
  double shortcut_time_fraction = 0.15;
  double late_search_fraction = 0.8;  // of the shortening's time, for a search without a path (0 = off)
  std::uint64_t leg_work_cap = 0;  // planLeg(): at most this many work units per leg (0 = none)
  double reverse_search_fraction = 0.0;  // of the query's budget, kept for the search from the goal (0 = one tree)
  double reverse_short_step_fraction = 0.25;  // RrtConfig::short_step_fraction of the search from the goal
};

struct PlannerResult {
  PlanResult rrt;
  ShortcutResult shortcut;
  PlanStatus status = PlanStatus::kNotPrepared;
  double length_m = 0.0;  // after shortening
  bool caller_limited = false;  // see LegPlan
  // The path came from the search from the goal (rrt's iterations, checks and work count both
  // searches; its other figures are the second search's).
  bool reversed = false;
};

class PointToPointPlanner final : public LegPlanner {
 public:
  // `clock` may be null (work-unit budgets only); it must be the clock of the budgets passed in.
  PointToPointPlanner(const PlannerConfig& config, const CollisionChecker& checker, const exec::Clock* clock = nullptr);

  PlannerResult plan(const Vec3& start_m, const Vec3& goal_m, exec::Budget& budget);
  // Same, spending at most work_cap units of `budget` (0 = no cap).
  PlannerResult planCapped(const Vec3& start_m, const Vec3& goal_m, exec::Budget& budget, std::uint64_t work_cap);
  LegPlan planLeg(const Vec3& from_m, const Vec3& to_m, exec::Budget& budget) override;

  // The shortened path of the last call (start first).
  std::span<const Vec3> path() const { return path_.points(); }
  RrtStar& rrt() { return rrt_; }
  const PlannerResult& last() const { return last_; }

 private:
  PlannerConfig config_;
  const exec::Clock* clock_;
  RrtStar rrt_;
  PathShortener shortener_;
  Waypoints path_;
  PlannerResult last_;
};

}  // namespace gatsbi::motion
