#include "core/motion/rrt_star.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace gatsbi::motion {

namespace {
constexpr double kSamePointM = 1e-6;
constexpr int kSampleTries = 32;
constexpr std::int8_t kUnchecked = 0, kValid = 1, kInvalid = 2;
}  // namespace

const char* toString(PlanStatus s) {
  switch (s) {
    case PlanStatus::kSolved: return "solved";
    case PlanStatus::kStartEqualsGoal: return "start equals goal";
    case PlanStatus::kNoPathWithinBudget: return "no path within the budget";
    case PlanStatus::kPoolExhausted: return "node pool exhausted before a path was found";
    case PlanStatus::kStartOutsideBounds: return "start outside the planning bounds";
    case PlanStatus::kStartInCollision: return "start in collision (occupied, unknown or too close)";
    case PlanStatus::kGoalOutsideBounds: return "goal outside the planning bounds";
    case PlanStatus::kGoalUnknown: return "goal in unknown space";
    case PlanStatus::kGoalInCollision: return "goal in collision (occupied or too close)";
    case PlanStatus::kNotPrepared: return "collision checker not prepared";
    case PlanStatus::kInvalidInput: return "invalid input";
    case PlanStatus::kPathTooLong: return "path longer than max_path_points";
  }
  return "unknown";
}

RrtStar::RrtStar(const RrtConfig& config, const CollisionChecker& checker)
    : config_(config),
      checker_(checker),
      rng_(config.seed),
      grid_(std::max(config.max_nodes, 2)),
      parent_(static_cast<std::size_t>(std::max(config.max_nodes, 2))),
      cost_(static_cast<std::size_t>(std::max(config.max_nodes, 2))),
      first_child_(static_cast<std::size_t>(std::max(config.max_nodes, 2))),
      next_sibling_(static_cast<std::size_t>(std::max(config.max_nodes, 2))),
      stack_(static_cast<std::size_t>(std::max(config.max_nodes, 2))),
      nbr_ids_(static_cast<std::size_t>(std::max(config.max_neighbours, 1))),
      nbr_d2_(static_cast<std::size_t>(std::max(config.max_neighbours, 1))),
      nbr_cost_(static_cast<std::size_t>(std::max(config.max_neighbours, 1))),
      order_(static_cast<std::size_t>(std::max(config.max_neighbours, 1))),
      nbr_state_(static_cast<std::size_t>(std::max(config.max_neighbours, 1))),
      path_(std::max(config.max_path_points, 2)) {
  config_.max_nodes = std::max(config_.max_nodes, 2);
  config_.max_neighbours = std::max(config_.max_neighbours, 1);
}

bool RrtStar::check(const Vec3& a, const Vec3& b) {
  ++result_.segment_checks;
  ++call_work_;
  budget_->charge(1);
  return checker_.segmentFree(a, b);
}

std::int32_t RrtStar::addNode(const Vec3& p, std::int32_t parent, double cost) {
  const std::int32_t id = grid_.size();
  if (!grid_.insert(p)) return -1;
  const auto u = static_cast<std::size_t>(id);
  parent_[u] = parent;
  cost_[u] = cost;
  first_child_[u] = -1;
  next_sibling_[u] = -1;
  if (parent >= 0) {
    next_sibling_[u] = first_child_[static_cast<std::size_t>(parent)];
    first_child_[static_cast<std::size_t>(parent)] = id;
  }
  return id;
}

void RrtStar::reparent(std::int32_t node, std::int32_t new_parent, double new_cost) {
  const auto u = static_cast<std::size_t>(node);
  // Unlink from the old parent's child list.
  const std::int32_t old = parent_[u];
  std::int32_t* link = &first_child_[static_cast<std::size_t>(old)];
  while (*link != node) link = &next_sibling_[static_cast<std::size_t>(*link)];
  *link = next_sibling_[u];
  parent_[u] = new_parent;
  next_sibling_[u] = first_child_[static_cast<std::size_t>(new_parent)];
  first_child_[static_cast<std::size_t>(new_parent)] = node;
  const double delta = new_cost - cost_[u];
  cost_[u] = new_cost;
  // Push the change down the subtree (explicit stack: no recursion depth to worry about).
  std::int32_t top = 0;
  for (std::int32_t c = first_child_[u]; c >= 0; c = next_sibling_[static_cast<std::size_t>(c)]) stack_[static_cast<std::size_t>(top++)] = c;
  while (top > 0) {
    const std::int32_t n = stack_[static_cast<std::size_t>(--top)];
    cost_[static_cast<std::size_t>(n)] += delta;
    for (std::int32_t c = first_child_[static_cast<std::size_t>(n)]; c >= 0; c = next_sibling_[static_cast<std::size_t>(c)]) {
      stack_[static_cast<std::size_t>(top++)] = c;
    }
  }
}

Vec3 RrtStar::sampleUniform() {
  const Aabb& b = checker_.bounds();
  return {b.min_m.x + rng_.unit() * (b.max_m.x - b.min_m.x), b.min_m.y + rng_.unit() * (b.max_m.y - b.min_m.y),
          b.min_m.z + rng_.unit() * (b.max_m.z - b.min_m.z)};
}

bool RrtStar::insideEllipsoid(const Vec3& p, double c_best) const {
  return distance(p, start_) + distance(p, goal_) <= c_best;
}

Vec3 RrtStar::sample() {
  if (goal_node_ < 0) {
    if (rng_.unit() < config_.goal_bias) return goal_;
    return sampleUniform();
  }
  if (!config_.informed) return sampleUniform();
  const double c_best = cost_[static_cast<std::size_t>(goal_node_)];
  const double a = 0.5 * c_best;
  const double b = 0.5 * std::sqrt(std::max(0.0, c_best * c_best - c_min_ * c_min_));
  const double ellipsoid_volume = 4.0 / 3.0 * std::numbers::pi * a * b * b;
  const Aabb& bounds = checker_.bounds();
  if (ellipsoid_volume >= bounds.volume()) {
    // The ellipsoid is larger than the bounds: sample the bounds, keep what lies inside it.
    Vec3 p = sampleUniform();
    for (int t = 1; t < kSampleTries && !insideEllipsoid(p, c_best); ++t) p = sampleUniform();
    return p;
  }
  const Vec3 centre = lerp(start_, goal_, 0.5);
  for (int t = 0; t < kSampleTries; ++t) {
    Vec3 u;
    double r2 = 2.0;
    for (int s = 0; s < kSampleTries && r2 > 1.0; ++s) {
      u = {2.0 * rng_.unit() - 1.0, 2.0 * rng_.unit() - 1.0, 2.0 * rng_.unit() - 1.0};
      r2 = squaredNorm(u);
    }
    if (r2 > 1.0) continue;
    const Vec3 p = centre + basis_[0] * (a * u.x) + basis_[1] * (b * u.y) + basis_[2] * (b * u.z);
    if (bounds.contains(p)) return p;
  }
  return sampleUniform();
}

std::int32_t RrtStar::neighbourCount() const {
  const double k_rrt = config_.rewire_factor * std::numbers::e * (1.0 + 1.0 / 3.0);
  const double k = std::ceil(k_rrt * std::log(static_cast<double>(grid_.size()) + 1.0));
  return std::clamp(static_cast<std::int32_t>(k), 1, config_.max_neighbours);
}

void RrtStar::iterate() {
  ++result_.iterations;
  ++call_work_;
  budget_->charge(1);
  const Vec3 x_rand = sample();
  const std::int32_t near = grid_.nearest(x_rand);
  const Vec3 p_near = grid_.position(near);
  const double d = distance(p_near, x_rand);
  if (d < kSamePointM) return;
  const double step = std::min(d, config_.range_m);
  Vec3 x_new = step < d ? p_near + (x_rand - p_near) * (step / d) : x_rand;
  // A node that cannot lie on a better path than the current one is not worth a check.
  const bool solved = goal_node_ >= 0;
  const double c_best = solved ? cost_[static_cast<std::size_t>(goal_node_)] : std::numeric_limits<double>::infinity();
  if (solved && distance(start_, x_new) + distance(x_new, goal_) >= c_best) return;
  if (!check(p_near, x_new)) {
    const double short_step = step * config_.short_step_fraction;
    if (short_step < kSamePointM) return;
    x_new = p_near + (x_rand - p_near) * (short_step / d);
    if (solved && distance(start_, x_new) + distance(x_new, goal_) >= c_best) return;
    if (!check(p_near, x_new)) return;
  }

  // Choose the parent: neighbours in order of the cost through them, first free edge wins.
  const std::int32_t k = neighbourCount();
  const std::int32_t count = grid_.nearestK(x_new, k, nbr_ids_.data(), nbr_d2_.data());
  std::int32_t parent = near;
  double best = cost_[static_cast<std::size_t>(near)] + distance(p_near, x_new);
  for (std::int32_t i = 0; i < count; ++i) {
    const auto u = static_cast<std::size_t>(i);
    nbr_d2_[u] = std::sqrt(nbr_d2_[u]);  // from here on: distances
    nbr_cost_[u] = cost_[static_cast<std::size_t>(nbr_ids_[u])] + nbr_d2_[u];
    nbr_state_[u] = nbr_ids_[u] == near ? kValid : kUnchecked;
    std::int32_t p = i;
    while (p > 0 && nbr_cost_[static_cast<std::size_t>(order_[static_cast<std::size_t>(p - 1)])] > nbr_cost_[u]) {
      order_[static_cast<std::size_t>(p)] = order_[static_cast<std::size_t>(p - 1)];
      --p;
    }
    order_[static_cast<std::size_t>(p)] = i;
  }
  for (std::int32_t r = 0; r < count; ++r) {
    const auto u = static_cast<std::size_t>(order_[static_cast<std::size_t>(r)]);
    if (nbr_cost_[u] >= best) break;
    if (nbr_ids_[u] == near) continue;
    if (check(grid_.position(nbr_ids_[u]), x_new)) {
      nbr_state_[u] = kValid;
      parent = nbr_ids_[u];
      best = nbr_cost_[u];
      break;
    }
    nbr_state_[u] = kInvalid;
  }
  const std::int32_t id = addNode(x_new, parent, best);
  if (id < 0) {
    result_.pool_full = true;
    return;
  }
  if (x_new == goal_ && goal_node_ < 0) goal_node_ = id;

  // Rewire the neighbours through the new node where that is shorter.
  for (std::int32_t i = 0; i < count; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const std::int32_t n = nbr_ids_[u];
    if (n == parent) continue;
    const double via = best + nbr_d2_[u];
    if (via >= cost_[static_cast<std::size_t>(n)] - 1e-12) continue;
    if (nbr_state_[u] == kInvalid) continue;
    if (nbr_state_[u] == kUnchecked && !check(x_new, grid_.position(n))) continue;
    reparent(n, id, via);
  }

  // Connect the goal once it is in reach.
  if (goal_node_ < 0 && distance(x_new, goal_) <= config_.range_m && check(x_new, goal_)) {
    goal_node_ = addNode(goal_, id, best + distance(x_new, goal_));
    if (goal_node_ < 0) result_.pool_full = true;
  }
  if (goal_node_ >= 0 && result_.first_solution_iteration == 0) {
    result_.first_solution_iteration = result_.iterations;
    result_.first_solution_cost_m = cost_[static_cast<std::size_t>(goal_node_)];
  }
}

PlanResult RrtStar::finish() {
  result_.nodes = grid_.size();
  result_.work_used = call_work_;
  path_.clear();
  if (goal_node_ < 0) {
    result_.status = result_.pool_full ? PlanStatus::kPoolExhausted : PlanStatus::kNoPathWithinBudget;
    return result_;
  }
  std::int32_t depth = 0;
  for (std::int32_t n = goal_node_; n >= 0; n = parent_[static_cast<std::size_t>(n)]) ++depth;
  if (depth > path_.capacity()) {
    result_.status = PlanStatus::kPathTooLong;
    return result_;
  }
  path_.resize(depth);
  std::int32_t at = depth - 1;
  for (std::int32_t n = goal_node_; n >= 0; n = parent_[static_cast<std::size_t>(n)]) path_[at--] = grid_.position(n);
  result_.status = PlanStatus::kSolved;
  result_.cost_m = cost_[static_cast<std::size_t>(goal_node_)];
  return result_;
}

PlanResult RrtStar::plan(const Vec3& start_m, const Vec3& goal_m, exec::Budget& budget) {
  active_ = false;
  result_ = PlanResult{};
  path_.clear();
  goal_node_ = -1;
  call_work_ = 0;
  budget_ = &budget;
  if (!checker_.prepared()) return result_;  // kNotPrepared
  if (!isFinite(start_m) || !isFinite(goal_m)) {
    result_.status = PlanStatus::kInvalidInput;
    return result_;
  }
  result_.start_class = checker_.classify(start_m);
  result_.goal_class = checker_.classify(goal_m);
  if (result_.start_class == PointClass::kOutsideBounds) {
    result_.status = PlanStatus::kStartOutsideBounds;
    return result_;
  }
  if (result_.start_class != PointClass::kFree) {
    result_.status = PlanStatus::kStartInCollision;
    return result_;
  }
  switch (result_.goal_class) {
    case PointClass::kFree: break;
    case PointClass::kOutsideBounds: result_.status = PlanStatus::kGoalOutsideBounds; return result_;
    case PointClass::kUnknown: result_.status = PlanStatus::kGoalUnknown; return result_;
    default: result_.status = PlanStatus::kGoalInCollision; return result_;
  }
  if (distance(start_m, goal_m) < kSamePointM) {
    path_.push(start_m);
    result_.status = PlanStatus::kStartEqualsGoal;
    return result_;
  }
  rng_.reseed(config_.seed);
  start_ = start_m;
  goal_ = goal_m;
  c_min_ = distance(start_m, goal_m);
  // Frame of the informed ellipsoid: first axis from start to goal.
  basis_[0] = (goal_m - start_m) * (1.0 / c_min_);
  const Vec3 e0 = basis_[0];
  const Vec3 helper = (std::abs(e0.x) <= std::abs(e0.y) && std::abs(e0.x) <= std::abs(e0.z)) ? Vec3{1, 0, 0}
                      : (std::abs(e0.y) <= std::abs(e0.z))                                    ? Vec3{0, 1, 0}
                                                                                              : Vec3{0, 0, 1};
  const Vec3 c = cross(e0, helper);
  basis_[1] = c * (1.0 / norm(c));
  basis_[2] = cross(e0, basis_[1]);
  grid_.reset(checker_.bounds());
  addNode(start_m, -1, 0.0);
  active_ = true;
  if (config_.try_direct && check(start_m, goal_m)) {
    goal_node_ = addNode(goal_m, 0, c_min_);
    result_.direct = true;
    result_.first_solution_cost_m = c_min_;
    return finish();
  }
  return resume(budget);
}

PlanResult RrtStar::resume(exec::Budget& budget) {
  budget_ = &budget;
  call_work_ = 0;
  if (!active_) {
    result_.status = PlanStatus::kInvalidInput;
    return result_;
  }
  for (;;) {
    if (budget.exhausted()) break;
    if (config_.max_work != 0 && call_work_ >= config_.max_work) break;
    if (result_.pool_full || grid_.size() >= grid_.capacity()) {
      result_.pool_full = true;
      break;
    }
    // The straight line is the optimum: nothing left to improve.
    if (goal_node_ >= 0 && cost_[static_cast<std::size_t>(goal_node_)] <= c_min_ * (1.0 + 1e-9)) break;
    iterate();
  }
  return finish();
}

}  // namespace gatsbi::motion
