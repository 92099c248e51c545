// Shared pieces of the two baselines: options check, motion grids, aiming, leg planning and cache,
// route assembly, expected inspection and the collision counts.
#include <algorithm>
#include <cmath>
#include <queue>

#include "tools/sitl/baselines/detail.hpp"

namespace gatsbi::sitl::baselines {

const char* toString(BaselineStatus s) {
  switch (s) {
    case BaselineStatus::kOk: return "ok";
    case BaselineStatus::kInvalidOptions: return "invalid options";
    case BaselineStatus::kEmptyWorld: return "empty world";
    case BaselineStatus::kNoInfrastructure: return "no infrastructure";
    case BaselineStatus::kNothingInspectable: return "nothing inspectable";
    case BaselineStatus::kTakeoffBlocked: return "take-off point blocked";
    case BaselineStatus::kPlannerSetupFailed: return "planner setup failed";
    case BaselineStatus::kTooLarge: return "too many viewpoints";
    case BaselineStatus::kSolverFailed: return "GTSP solver failed";
  }
  return "unknown";
}

Vec3 takeoffPoint(const Scene& scene, const BaselineOptions& options) {
  if (options.takeoff_enu_m) return *options.takeoff_enu_m;
  return scene.home_enu_m + Vec3(0.0, 0.0, options.takeoff_altitude_m);
}

bool segmentTouchesState(const VoxelGrid& grid, const Vec3& a, const Vec3& b, VoxelState s) {
  return grid.walkSegment(a, b, [&](const VoxelKey& v) { return grid.state(v) == s; });
}

std::vector<VoxelFace> expectedFaces(const VoxelGrid& truth, const mission::Route& route, const ViewParams& view) {
  const std::vector<VoxelFace> faces = truth.exposedFaces();
  std::vector<std::uint8_t> seen(faces.size(), 0);
  for (const mission::RouteLeg& leg : route.legs) {
    if (!leg.stop.capture) continue;
    const Vec3 axis = inspect::opticalAxis(leg.stop.yaw_enu_rad, leg.stop.gimbal_pitch_rad);
    for (std::size_t i : facesCoveredByPicture(truth, faces, leg.stop.position_enu_m, axis, view)) seen[i] = 1;
  }
  std::vector<VoxelFace> out;
  for (std::size_t i = 0; i < faces.size(); ++i)
    if (seen[i] != 0) out.push_back(faces[i]);
  return out;  // exposedFaces() order: by voxel, then face
}

namespace detail {

BaselinePlan failed(BaselineStatus s, std::string why) {
  BaselinePlan p;
  p.status = s;
  p.detail = std::move(why);
  return p;
}

std::string checkOptions(const BaselineOptions& o) {
  const ViewParams& v = o.view;
  if (!(std::isfinite(v.min_m) && std::isfinite(v.max_m) && v.min_m > 0 && v.max_m > v.min_m))
    return "view band must satisfy 0 < min_m < max_m";
  if (!(v.cone_rad > 0 && v.cone_rad < 1.5707963267948966)) return "view cone must be in (0, 90) degrees";
  if (!(v.half_fov_rad > 0 && v.half_fov_rad < 1.5707963267948966)) return "half FOV must be in (0, 90) degrees";
  if (!(std::isfinite(o.vehicle_radius_m) && std::isfinite(o.safety_margin_m) && o.vehicle_radius_m >= 0 &&
        o.safety_margin_m >= 0))
    return "vehicle radius and safety margin must be finite and >= 0";
  if (!std::isfinite(o.takeoff_altitude_m)) return "take-off altitude must be finite";
  if (o.takeoff_enu_m && !o.takeoff_enu_m->allFinite()) return "take-off point must be finite";
  if (o.gtsp_work_units == 0) return "gtsp_work_units must be > 0";
  if (o.leg_work_units < 16) return "leg_work_units must be >= 16";
  if (o.max_gtsp_vertices < 2) return "max_gtsp_vertices must be >= 2";
  if (o.sip_max_viewpoints < 1 || o.sip_max_viewpoints > 32768) return "sip_max_viewpoints must be in [1, 32768]";
  if (o.lazy_rounds < 0) return "lazy_rounds must be >= 0";
  if (!(o.dd_ratio >= 1.0)) return "dd_ratio must be >= 1";
  if (!(o.distance_step_m > 0) || o.cone_rings < 0 || o.ring_azimuths < 1 || !(o.dedupe_cell_m >= 0))
    return "oracle sampling: distance_step_m > 0, cone_rings >= 0, ring_azimuths >= 1, dedupe_cell_m >= 0";
  return {};
}

Result<VoxelGrid> planningGrid(const Scene& scene, const VoxelGrid& truth, const Vec3& takeoff, double clearance_m) {
  const Aabb& infra = scene.world.infrastructureAabb().empty() ? scene.world.aabb() : scene.world.infrastructureAabb();
  const Vec3 outside = (infra.min_enu_m - takeoff).cwiseMax(takeoff - infra.max_enu_m).cwiseMax(Vec3::Zero());
  const double r = truth.resolution_m();
  VoxeliseOptions vo;
  vo.resolution_m = r;
  // Room for the take-off point, and up to the top of the world (so that free air can be added
  // above it: nothing is higher), within reason.
  const double to_top = scene.world.aabb().max_enu_m.z() - infra.max_enu_m.z() + r;
  vo.margin_m = std::min(std::max({8.0, outside.maxCoeff() + clearance_m + 3.0 * r, to_top}), 40.0);
  vo.max_cells = std::size_t{96} << 20;
  return VoxelGrid::build(scene.world, vo);
}

motion::VoxelGrid motionGridOf(const VoxelGrid& grid, bool infrastructure_only, double extra_top_m) {
  const VoxelKey lo = grid.regionMin(), hi = grid.regionMax();
  const double r = grid.resolution_m();
  const auto extra = static_cast<std::int32_t>(std::ceil(std::max(0.0, extra_top_m) / r - 1e-9));
  motion::VoxelGrid g(r, {lo.i, lo.j, lo.k}, hi.i - lo.i + 1, hi.j - lo.j + 1, hi.k - lo.k + 1 + extra,
                      motion::Occupancy::kFree);
  for (std::int32_t k = lo.k; k <= hi.k; ++k)
    for (std::int32_t j = lo.j; j <= hi.j; ++j)
      for (std::int32_t i = lo.i; i <= hi.i; ++i) {
        const VoxelState s = grid.state({i, j, k});
        const bool blocked = infrastructure_only ? s == VoxelState::kInfrastructure : s != VoxelState::kFree;
        if (blocked) g.set({i, j, k}, motion::Occupancy::kOccupied);
      }
  return g;
}

double freeHeadroomM(const World& world, const VoxelGrid& grid, double wanted_m) {
  const double top = (grid.regionMax().k + 1) * grid.resolution_m();
  return top >= world.aabb().max_enu_m.z() ? wanted_m : 0.0;
}

motion::Aabb regionBox(const VoxelGrid& grid, double extra_top_m) {
  const double r = grid.resolution_m();
  const VoxelKey lo = grid.regionMin(), hi = grid.regionMax();
  const auto extra = static_cast<std::int32_t>(std::ceil(std::max(0.0, extra_top_m) / r - 1e-9));
  return {{lo.i * r, lo.j * r, lo.k * r}, {(hi.i + 1) * r, (hi.j + 1) * r, (hi.k + 1 + extra) * r}};
}

MeshInside::MeshInside(const VoxelGrid& grid, double ground_z_m)
    : grid_(grid), lo_(grid.regionMin()), hi_(grid.regionMax()) {
  nx_ = static_cast<std::size_t>(hi_.i - lo_.i + 1);
  ny_ = static_cast<std::size_t>(hi_.j - lo_.j + 1);
  const auto nz = static_cast<std::size_t>(hi_.k - lo_.k + 1);
  const auto ground_k = static_cast<std::int32_t>(std::floor(ground_z_m / grid.resolution_m()));
  reached_.assign(nx_ * ny_ * nz, 0);
  std::vector<VoxelKey> queue;
  const auto visit = [&](const VoxelKey& v) {
    std::uint8_t& r = reached_[index(v)];
    if (r != 0) return;
    r = 1;
    // The ground layer and below, and the mesh itself, are walls: marked, not flooded from.
    if (v.k > ground_k && grid.state(v) != VoxelState::kInfrastructure) queue.push_back(v);
  };
  for (std::int32_t k = lo_.k; k <= hi_.k; ++k)
    for (std::int32_t j = lo_.j; j <= hi_.j; ++j)
      for (std::int32_t i = lo_.i; i <= hi_.i; ++i) {
        const bool boundary = i == lo_.i || i == hi_.i || j == lo_.j || j == hi_.j || k == lo_.k || k == hi_.k;
        const VoxelKey v{i, j, k};
        if (k <= ground_k || grid.state(v) == VoxelState::kInfrastructure) reached_[index(v)] = 1;
        else if (boundary) visit(v);
      }
  while (!queue.empty()) {
    const VoxelKey v = queue.back();
    queue.pop_back();
    const VoxelKey next[6] = {{v.i - 1, v.j, v.k}, {v.i + 1, v.j, v.k}, {v.i, v.j - 1, v.k},
                              {v.i, v.j + 1, v.k}, {v.i, v.j, v.k - 1}, {v.i, v.j, v.k + 1}};
    for (const VoxelKey& w : next)
      if (grid.inRegion(w)) visit(w);
  }
  inside_count_ = static_cast<std::size_t>(std::count(reached_.begin(), reached_.end(), std::uint8_t{0}));
}

bool MeshInside::inside(const Vec3& p) const {
  const VoxelKey v = grid_.keyOf(p);
  return grid_.inRegion(v) && reached_[index(v)] == 0;
}

std::vector<Vec3> coneDirections(const Vec3& n, double cone_rad) {
  // "Up" in the plane normal to n (any perpendicular when n is vertical).
  Vec3 up = Vec3::UnitZ() - n.z() * n;
  if (up.norm() < 1e-6) up = Vec3::UnitX() - n.x() * n;
  up.normalize();
  const Vec3 side = n.cross(up);
  constexpr double kQuarter = 0.7853981633974483;  // 45 degrees
  constexpr int kAzimuthSteps[8] = {0, 1, -1, 2, -2, 3, -3, 4};
  std::vector<Vec3> out{n};
  for (const double fraction : {0.5, 0.95}) {
    const double tilt = fraction * cone_rad;
    for (const int step : kAzimuthSteps) {
      const double phi = step * kQuarter;
      const Vec3 across = std::cos(phi) * up + std::sin(phi) * side;
      out.push_back((std::cos(tilt) * n + std::sin(tilt) * across).normalized());
    }
  }
  return out;
}

bool centroidInView(const World& world, std::size_t self, const Vec3& c, const Vec3& p) {
  const Vec3 d = p - c;
  const double len_m = d.norm();
  if (!(len_m > 0)) return true;
  const Vec3 u = d / len_m;
  // Step past obstacle hits (SIP does not know them) and the triangle itself.
  double from_m = 1e-6;
  for (;;) {
    const RayHit h = world.raycast(c, u, len_m, from_m);
    if (!h.hit) return true;
    if (h.tag == SurfaceTag::kInfrastructure && h.triangle != self) return false;
    from_m = h.distance_m + 1e-6;
  }
}

Aim aimAt(const inspect::CameraModel& camera, const Vec3& p, const Vec3& aim) {
  const inspect::CameraPose pose = inspect::aimCamera(camera, p, aim);
  return {pose.yaw_enu_rad, pose.pitch_rad, inspect::opticalAxis(pose.yaw_enu_rad, pose.pitch_rad)};
}

Reachability::Reachability(const motion::CollisionChecker& checker, const Vec3& from, double step_m)
    : checker_(checker), step_(step_m) {
  const motion::Aabb& b = checker.bounds();
  origin_ = Vec3(b.min_m.x, b.min_m.y, b.min_m.z) + Vec3::Constant(0.5 * step_m);
  nx_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor((b.max_m.x - b.min_m.x) / step_m)));
  ny_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor((b.max_m.y - b.min_m.y) / step_m)));
  nz_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor((b.max_m.z - b.min_m.z) / step_m)));
  state_.assign(static_cast<std::size_t>(nx_ * ny_ * nz_), 0);
  std::vector<std::int64_t> queue;
  const auto mark = [&](std::int64_t i, std::int64_t j, std::int64_t k, const Vec3& prev) {
    if (i < 0 || j < 0 || k < 0 || i >= nx_ || j >= ny_ || k >= nz_) return;
    const std::int64_t idx = index(i, j, k);
    if (state_[static_cast<std::size_t>(idx)] != 0) return;
    const Vec3 q = pointAt(i, j, k);
    if (!checker_.pointFree(toMotion(q))) {
      state_[static_cast<std::size_t>(idx)] = 2;
      return;
    }
    if (!checker_.segmentFree(toMotion(prev), toMotion(q))) return;  // may be reached another way
    state_[static_cast<std::size_t>(idx)] = 1;
    ++reached_;
    queue.push_back(idx);
  };
  if (checker_.pointFree(toMotion(from))) {
    const Vec3 u = (from - origin_) / step_;
    const auto i0 = static_cast<std::int64_t>(std::floor(u.x())), j0 = static_cast<std::int64_t>(std::floor(u.y())),
               k0 = static_cast<std::int64_t>(std::floor(u.z()));
    for (int dk = -1; dk <= 2; ++dk)
      for (int dj = -1; dj <= 2; ++dj)
        for (int di = -1; di <= 2; ++di) mark(i0 + di, j0 + dj, k0 + dk, from);
  }
  for (std::size_t h = 0; h < queue.size(); ++h) {
    const std::int64_t idx = queue[h];
    const std::int64_t i = idx % nx_, j = (idx / nx_) % ny_, k = idx / (nx_ * ny_);
    const Vec3 q = pointAt(i, j, k);
    mark(i - 1, j, k, q);
    mark(i + 1, j, k, q);
    mark(i, j - 1, k, q);
    mark(i, j + 1, k, q);
    mark(i, j, k - 1, q);
    mark(i, j, k + 1, q);
  }
}

void Reachability::anchors(const Vec3& p, std::vector<std::int64_t>& out) const {
  out.clear();
  const Vec3 u = (p - origin_) / step_;
  const auto i0 = static_cast<std::int64_t>(std::floor(u.x())), j0 = static_cast<std::int64_t>(std::floor(u.y())),
             k0 = static_cast<std::int64_t>(std::floor(u.z()));
  for (int dk = -1; dk <= 2; ++dk)
    for (int dj = -1; dj <= 2; ++dj)
      for (int di = -1; di <= 2; ++di) {
        const std::int64_t i = i0 + di, j = j0 + dj, k = k0 + dk;
        if (i < 0 || j < 0 || k < 0 || i >= nx_ || j >= ny_ || k >= nz_) continue;
        if (state_[static_cast<std::size_t>(index(i, j, k))] != 1) continue;
        if (checker_.segmentFree(toMotion(pointAt(i, j, k)), toMotion(p))) out.push_back(index(i, j, k));
      }
}

bool Reachability::reachable(const Vec3& p) const {
  std::vector<std::int64_t> a;
  anchors(p, a);
  return !a.empty();
}

std::vector<Vec3> Reachability::path(const Vec3& a, const Vec3& b) const {
  std::vector<std::int64_t> from, to;
  anchors(a, from);
  anchors(b, to);
  if (from.empty() || to.empty()) return {};
  const auto at = [&](std::int64_t idx) { return pointAt(idx % nx_, (idx / nx_) % ny_, idx / (nx_ * ny_)); };
  // A* from every anchor of a to any anchor of b; g in lattice steps plus the anchor segments.
  std::vector<double> g(state_.size(), INFINITY);
  std::vector<std::int64_t> parent(state_.size(), -1);
  std::vector<std::uint8_t> goal(state_.size(), 0), closed(state_.size(), 0);
  for (std::int64_t t : to) goal[static_cast<std::size_t>(t)] = 1;
  using Entry = std::pair<double, std::int64_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const auto h = [&](std::int64_t idx) { return (at(idx) - b).norm(); };
  for (std::int64_t s : from) {
    const double d = (at(s) - a).norm();
    if (d < g[static_cast<std::size_t>(s)]) {
      g[static_cast<std::size_t>(s)] = d;
      open.push({d + h(s), s});
    }
  }
  std::int64_t reached = -1;
  while (!open.empty()) {
    const auto [f, idx] = open.top();
    open.pop();
    if (closed[static_cast<std::size_t>(idx)] != 0) continue;
    closed[static_cast<std::size_t>(idx)] = 1;
    if (goal[static_cast<std::size_t>(idx)] != 0) {
      reached = idx;
      break;
    }
    const std::int64_t i = idx % nx_, j = (idx / nx_) % ny_, k = idx / (nx_ * ny_);
    const std::int64_t nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
    for (const auto& q : nb) {
      if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= nx_ || q[1] >= ny_ || q[2] >= nz_) continue;
      const std::int64_t n = index(q[0], q[1], q[2]);
      if (state_[static_cast<std::size_t>(n)] != 1 || closed[static_cast<std::size_t>(n)] != 0) continue;
      // Reached neighbours were joined by a free segment when one reached the other, but not every
      // pair of reached neighbours was checked.
      if (!checker_.segmentFree(toMotion(at(idx)), toMotion(at(n)))) continue;
      const double gn = g[static_cast<std::size_t>(idx)] + step_;
      if (gn < g[static_cast<std::size_t>(n)]) {
        g[static_cast<std::size_t>(n)] = gn;
        parent[static_cast<std::size_t>(n)] = idx;
        open.push({gn + h(n), n});
      }
    }
  }
  if (reached < 0) return {};
  std::vector<Vec3> pts{b};
  for (std::int64_t v = reached; v >= 0; v = parent[static_cast<std::size_t>(v)]) pts.push_back(at(v));
  pts.push_back(a);
  std::reverse(pts.begin(), pts.end());
  // Keep only the points that cannot see past each other: from each kept point, the farthest one
  // in sight.
  std::vector<Vec3> out{pts.front()};
  std::size_t i = 0;
  while (i + 1 < pts.size()) {
    std::size_t j = pts.size() - 1;
    while (j > i + 1 && !checker_.segmentFree(toMotion(pts[i]), toMotion(pts[j]))) --j;
    out.push_back(pts[j]);
    i = j;
  }
  return out;
}

namespace {
motion::PlannerConfig plannerConfig(const BaselineOptions& o) {
  motion::PlannerConfig pc;
  pc.rrt.seed = o.seed;
  pc.rrt.max_nodes = static_cast<std::int32_t>(std::clamp<std::uint64_t>(o.leg_work_units, 64, 200'000));
  pc.rrt.max_path_points = 512;
  pc.shortcut.max_points = 512;
  pc.shortcut.seed = o.seed * 7919 + 7;
  return pc;
}
}  // namespace

LegPlanning::LegPlanning(const motion::CollisionChecker& checker, const BaselineOptions& options,
                         std::vector<Vec3> positions, const Reachability* reach)
    : options_(options),
      checker_(checker),
      reach_(reach),
      planner_(std::make_unique<motion::PointToPointPlanner>(plannerConfig(options), checker)),
      shortener_(std::make_unique<motion::PathShortener>(plannerConfig(options).shortcut, checker)),
      positions_(std::move(positions)) {}

PlannedLeg LegPlanning::planPoints(const Vec3& from, const Vec3& to, std::uint64_t work) {
  PlannedLeg leg;
  exec::Budget budget = exec::Budget::work(work);
  const motion::PlannerResult r = planner_->plan(toMotion(from), toMotion(to), budget);
  ++counters_.legs_planned;
  counters_.motion_work_used += budget.workUsed();
  if (!motion::hasPath(r.status)) {
    // The RRT* may run out of budget in cluttered space: the lattice knows a way if there is one.
    std::vector<Vec3> pts;
    if (reach_ != nullptr && r.status == motion::PlanStatus::kNoPathWithinBudget) pts = reach_->path(from, to);
    if (pts.size() < 2 || pts.size() > 512) {
      ++counters_.legs_failed;
      return leg;
    }
    motion::Waypoints wp(512);
    for (const Vec3& q : pts) wp.push(toMotion(q));
    exec::Budget sb = exec::Budget::work(work);
    shortener_->shorten(wp, sb);
    counters_.motion_work_used += sb.workUsed();
    ++counters_.legs_fallback;
    leg.ok = true;
    for (const motion::Vec3& q : wp.points()) leg.path.push_back(toEigen(q));
    leg.path.front() = from;
    leg.path.back() = to;
    for (std::size_t i = 1; i < leg.path.size(); ++i) leg.length_m += (leg.path[i] - leg.path[i - 1]).norm();
    return leg;
  }
  leg.ok = true;
  leg.direct = r.rrt.direct;
  if (leg.direct) ++counters_.legs_direct;
  for (const motion::Vec3& q : planner_->path()) leg.path.push_back(toEigen(q));
  if (leg.path.empty()) leg.path.push_back(from);
  leg.path.front() = from;  // exact ends: the previous stop and this one
  if (leg.path.size() == 1) leg.path.push_back(to);
  leg.path.back() = to;
  for (std::size_t i = 1; i < leg.path.size(); ++i) leg.length_m += (leg.path[i] - leg.path[i - 1]).norm();
  return leg;
}

const PlannedLeg& LegPlanning::leg(gtsp::VertexId a, gtsp::VertexId b, bool* reversed) {
  const auto key = std::minmax(a, b);
  if (reversed != nullptr) *reversed = a > b;
  auto it = cache_.find(key);
  if (it != cache_.end()) return it->second;
  PlannedLeg leg = planPoints(position(key.first), position(key.second), options_.leg_work_units);
  return cache_.emplace(key, std::move(leg)).first->second;
}

double plannedTourM(std::span<const gtsp::VertexId> tour, LegPlanning& legs) {
  if (tour.size() < 2) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < tour.size(); ++i) {
    bool rev = false;
    const PlannedLeg& leg = legs.leg(tour[i], tour[(i + 1) % tour.size()], &rev);
    if (!leg.ok) return gtsp::kInfiniteCost;
    sum += leg.length_m;
  }
  return sum;
}

void assembleRoute(std::span<const gtsp::VertexId> tour, const std::vector<Vec3>& aims, LegPlanning& legs,
                   const BaselineOptions& o, BaselinePlan& plan) {
  BaselineReport& rep = plan.report;
  mission::Route& route = plan.route;
  if (tour.empty()) return;
  const gtsp::VertexId start = tour[0];
  gtsp::VertexId cur = start;
  double last_yaw = 0.0;
  for (std::size_t i = 1; i < tour.size(); ++i) {
    const gtsp::VertexId v = tour[i];
    bool rev = false;
    const PlannedLeg& leg = legs.leg(cur, v, &rev);
    if (!leg.ok) {
      ++rep.skipped_stops;
      continue;
    }
    mission::RouteLeg out;
    out.path_enu_m = leg.path;
    if (rev) std::reverse(out.path_enu_m.begin(), out.path_enu_m.end());
    const Vec3& p = legs.position(v);
    const Aim aim = aimAt(o.camera, p, aims[static_cast<std::size_t>(v)]);
    out.stop.position_enu_m = p;
    out.stop.yaw_enu_rad = aim.yaw_rad;
    out.stop.gimbal_pitch_rad = aim.pitch_rad;
    out.stop.capture = true;
    last_yaw = aim.yaw_rad;
    route.legs.push_back(std::move(out));
    plan.aim_points_enu_m.push_back(aims[static_cast<std::size_t>(v)]);
    ++rep.stops;
    cur = v;
  }
  // The way back: the cached leg, else a longer plan, else the legs flown so far in reverse.
  mission::RouteLeg back;
  bool rev = false;
  const PlannedLeg& home = legs.leg(cur, start, &rev);
  if (home.ok) {
    back.path_enu_m = home.path;
    if (rev) std::reverse(back.path_enu_m.begin(), back.path_enu_m.end());
  } else {
    PlannedLeg retry = legs.planPoints(legs.position(cur), legs.position(start), 4 * o.leg_work_units);
    if (retry.ok) {
      back.path_enu_m = retry.path;
    } else {
      for (auto it = route.legs.rbegin(); it != route.legs.rend(); ++it)
        for (auto q = it->path_enu_m.rbegin(); q != it->path_enu_m.rend(); ++q)
          if (back.path_enu_m.empty() || (back.path_enu_m.back() - *q).norm() > 0) back.path_enu_m.push_back(*q);
      if (back.path_enu_m.empty()) back.path_enu_m.push_back(legs.position(start));
    }
  }
  back.stop.position_enu_m = legs.position(start);
  back.stop.yaw_enu_rad = last_yaw;
  back.stop.gimbal_pitch_rad = 0.0;
  back.stop.capture = false;
  route.legs.push_back(std::move(back));
  plan.aim_points_enu_m.push_back(legs.position(start));
  rep.legs = route.legs.size();
  rep.length_m = route.lengthM();
}

void finishPlan(const VoxelGrid& truth, const VoxelGrid& planning, const std::vector<VoxelFace>& faces,
                const std::vector<FaceInspectability>& inspectable, const motion::CollisionChecker& truth_checker,
                const BaselineOptions& o, bool count_collisions, BaselinePlan& plan) {
  BaselineReport& rep = plan.report;
  plan.expected_faces = expectedFaces(truth, plan.route, o.view);
  rep.expected_faces = plan.expected_faces.size();
  plan.expected_voxels.clear();
  for (const VoxelFace& f : plan.expected_faces)
    if (plan.expected_voxels.empty() || !(plan.expected_voxels.back() == f.voxel)) plan.expected_voxels.push_back(f.voxel);
  rep.expected_inspected_voxels = plan.expected_voxels.size();
  // Inspectable voxels (sorted, from faces sorted by voxel).
  std::vector<VoxelKey> insp;
  for (std::size_t i = 0; i < faces.size(); ++i)
    if (inspectable[i].inspectable && (insp.empty() || !(insp.back() == faces[i].voxel))) insp.push_back(faces[i].voxel);
  rep.inspectable_voxels = insp.size();
  std::vector<VoxelKey> both;
  std::set_intersection(plan.expected_voxels.begin(), plan.expected_voxels.end(), insp.begin(), insp.end(),
                        std::back_inserter(both));
  rep.expected_inspectable_voxels = both.size();
  rep.exposed_faces = faces.size();
  rep.collisions = 0;
  rep.unsafe_legs = 0;
  for (const mission::RouteLeg& leg : plan.route.legs) {
    bool hit = false, unsafe = false;
    for (std::size_t i = 1; i < leg.path_enu_m.size(); ++i) {
      const Vec3& a = leg.path_enu_m[i - 1];
      const Vec3& b = leg.path_enu_m[i];
      if (count_collisions && !hit && segmentTouchesState(planning, a, b, VoxelState::kObstacle)) hit = true;
      if (!unsafe && !truth_checker.segmentFree(toMotion(a), toMotion(b))) unsafe = true;
    }
    if (leg.path_enu_m.size() == 1 && !truth_checker.pointFree(toMotion(leg.path_enu_m[0]))) unsafe = true;
    rep.collisions += hit ? 1 : 0;
    rep.unsafe_legs += unsafe ? 1 : 0;
  }
}

}  // namespace detail
}  // namespace gatsbi::sitl::baselines
