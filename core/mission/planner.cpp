#include "core/mission/planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>

namespace gatsbi::mission {
namespace {

motion::Vec3 toMotion(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
Eigen::Vector3d toEigen(const motion::Vec3& p) { return {p.x, p.y, p.z}; }

gtsp::Capacity capacityFor(const PlannerSettings& s) {
  gtsp::Capacity c;
  c.max_vertices = std::max<std::int32_t>(s.max_gtsp_vertices, 16);
  c.max_clusters = static_cast<std::int32_t>(inspect::normalizedConfig(s.candidates).max_voxels) + 1;
  c.max_memberships = c.max_vertices * 24;
  return c;
}

gtsp::SolverConfig solverConfigFor(const PlannerSettings& s) {
  gtsp::SolverConfig c = s.solver;
  c.capacity = capacityFor(s);
  return c;
}

// The 26 unit directions of the voxel neighbourhood, axis directions first (deterministic order).
struct Directions {
  Eigen::Vector3d d[26];
  Directions() {
    int n = 0;
    for (int pass = 1; pass <= 3; ++pass) {
      for (int x = -1; x <= 1; ++x)
        for (int y = -1; y <= 1; ++y)
          for (int z = -1; z <= 1; ++z) {
            const int nz = (x != 0) + (y != 0) + (z != 0);
            if (nz != pass) continue;
            d[n++] = Eigen::Vector3d(x, y, z).normalized();
          }
    }
  }
};
const Directions kDirections;

// Frontier searches in a row that found nothing reachable before the mission is declared over.
constexpr std::int32_t kFrontierPatience = 15;
// Leg plans one frontier search may make (each bounded by the leg budget).
constexpr std::int32_t kFrontierPlansPerStep = 4;
// Quarter turns in place before a frontier search counts as having found nothing.
constexpr std::int32_t kLookTurns = 4;
// Leg plans in a row with the start in collision after which the mission's end is called stuck.
constexpr std::int32_t kStuckStartFailures = 8;
// The climb is done (breadcrumbs begin) within this much of the take-off altitude.
constexpr double kClimbDoneToleranceM = 0.5;

// Leg plan failures that say nothing against the goal: the start is blocked or boxed in.
bool startSideFailure(motion::PlanStatus s) {
  return motion::noPathFound(s) || s == motion::PlanStatus::kStartInCollision || s == motion::PlanStatus::kStartOutsideBounds ||
         s == motion::PlanStatus::kNotPrepared;
}

}  // namespace

double occupiedClearanceM(const motion::OccupancyView& view, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double cap_m,
                          std::uint64_t* lookups) {
  if (!a.allFinite() || !b.allFinite() || !(cap_m > 0.0)) return 0.0;
  const double res = view.resolutionM();
  const double length_m = (b - a).norm();
  // Pieces of at most 2 m, so that the boxes examined hug the segment.
  const int pieces = std::max(1, static_cast<int>(std::ceil(length_m / 2.0)));
  double best_sq = cap_m * cap_m;
  std::uint64_t n = 0;
  for (int k = 0; k < pieces; ++k) {
    const Eigen::Vector3d p0 = a + (b - a) * (static_cast<double>(k) / pieces);
    const Eigen::Vector3d p1 = a + (b - a) * (static_cast<double>(k + 1) / pieces);
    const Eigen::Vector3d mid = 0.5 * (p0 + p1);
    const double reach = std::sqrt(best_sq) + 0.5 * (p1 - p0).norm();
    const auto lo = map::indexAt(p0.cwiseMin(p1) - Eigen::Vector3d::Constant(cap_m), res);
    const auto hi = map::indexAt(p0.cwiseMax(p1) + Eigen::Vector3d::Constant(cap_m), res);
    if (!lo || !hi) return 0.0;  // off the map: nothing known there
    for (std::int32_t z = lo->k; z <= hi->k; ++z)
      for (std::int32_t y = lo->j; y <= hi->j; ++y)
        for (std::int32_t x = lo->i; x <= hi->i; ++x) {
          if (map::boxDistanceSq(mid, map::VoxelIndex{x, y, z}, res) > reach * reach) continue;
          ++n;
          if (view.at(motion::VoxelKey{x, y, z}) != motion::Occupancy::kOccupied) continue;
          const motion::Vec3 box_lo{x * res, y * res, z * res};
          const motion::Vec3 box_hi{(x + 1) * res, (y + 1) * res, (z + 1) * res};
          best_sq = std::min(best_sq, motion::segmentBoxDistanceSq(toMotion(p0), toMotion(p1), box_lo, box_hi));
        }
  }
  if (lookups != nullptr) *lookups += n;
  return std::sqrt(best_sq);
}

std::optional<motion::Vec3> escapePoint(const motion::CollisionChecker& checker, const motion::Vec3& p, double max_m) {
  if (checker.pointFree(p)) return p;
  for (double d = 0.1; d <= max_m + 1e-9; d += 0.1) {
    for (const Eigen::Vector3d& dir : kDirections.d) {
      const motion::Vec3 q{p.x + dir.x() * d, p.y + dir.y() * d, p.z + dir.z() * d};
      if (checker.pointFree(q)) return q;
    }
  }
  return std::nullopt;
}

std::optional<Eigen::Vector3d> frontierVantage(const map::SemanticMap& map, const map::VoxelIndex& cell, const Eigen::Vector3d& prefer,
                                               const Eigen::Vector3d& vehicle_enu_m, const FrontierLook& look, exec::Budget& budget) {
  // The 26 lattice directions see a cell level or from 45 degrees up; the shallow ones (16
  // azimuths at half and all of max_elevation_rad, from above) keep it inside an upright LiDAR's
  // vertical field. A cell under an overhang, next to the ground, is seen only from those
  // (meshFlat: the lower row of a wall that no beam had hit).
  constexpr int kAzimuths = 16;
  Eigen::Vector3d dirs[std::size(kDirections.d) + 2 * kAzimuths];
  std::size_t n = 0;
  for (const Eigen::Vector3d& d : kDirections.d) dirs[n++] = d;
  for (int a = 0; a < kAzimuths && look.max_elevation_rad > 0.0; ++a) {
    const double th = a * (2.0 * 3.14159265358979323846 / kAzimuths);
    for (const double f : {0.5, 1.0}) {
      const double el = look.max_elevation_rad * f;
      dirs[n++] = Eigen::Vector3d(std::cos(el) * std::cos(th), std::cos(el) * std::sin(th), std::sin(el));
    }
  }
  const double r = map.resolutionM();
  const Eigen::Vector3d target = map::centerOf(cell, r);
  std::optional<Eigen::Vector3d> best;
  double best_score = 1e300;
  for (double d = look.min_m; d <= look.max_m + 1e-9; d += 2.5) {
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d p = target + dirs[k] * d;
      if ((p.array() < look.bounds_min_enu_m.array()).any() || (p.array() > look.bounds_max_enu_m.array()).any()) continue;
      if (p.z() < look.bounds_min_enu_m.z() + look.clearance_m) continue;
      if (!map::indexAt(p, r)) continue;
      if (!map.isKnownFree(p, look.clearance_m)) continue;
      if (!map.lineOfSight(p, target, cell)) continue;
      const double score = (p - vehicle_enu_m).norm() - 2.0 * dirs[k].dot(prefer);
      if (score < best_score) {
        best_score = score;
        best = p;
      }
    }
    budget.charge(n * 8);
  }
  return best;
}

motion::LegPlan EscapingLegPlanner::planLeg(const motion::Vec3& from_m, const motion::Vec3& to_m, exec::Budget& budget) {
  const std::optional<motion::Vec3> from = escapePoint(checker_, from_m);
  return inner_.planLeg(from ? *from : from_m, to_m, budget);
}

std::string_view toString(Stage s) {
  switch (s) {
    case Stage::kIdle: return "idle";
    case Stage::kGenerate: return "generate";
    case Stage::kBuild: return "build";
    case Stage::kSolve: return "solve";
    case Stage::kSnapshot: return "snapshot";
    case Stage::kLazy: return "lazy";
    case Stage::kTour: return "tour";
    case Stage::kFrontier: return "frontier";
    case Stage::kHome: return "home";
    case Stage::kFinished: return "finished";
  }
  return "?";
}

void FlownSpace::add(const Eigen::Vector3d& p) {
  if (!p.allFinite()) return;
  if (last_valid_ && (p - last_).squaredNorm() < 0.04) return;  // moved < 0.2 m: nothing new
  last_ = p;
  last_valid_ = true;
  map::forEachVoxelInBall(p, radius_m_, res_m_, [&](map::VoxelIndex v) {
    keys_.insert(inspect::positionKey(v));
    return true;
  });
}

InspectionPlanner::InspectionPlanner(const PlannerSettings& settings, map::SemanticMap& map, const exec::Clock* wall_clock)
    : settings_(settings),
      map_(map),
      wall_clock_(wall_clock),
      flown_(settings.flown_capacity, map.resolutionM(), settings.candidates.clearance_m + 0.05),
      occupancy_(map, &flown_),
      generator_(settings.candidates),
      builder_(capacityFor(settings), settings.candidates),
      instance_(capacityFor(settings)),
      solver_(settings.reduction == inspect::Reduction::kCovering
                  ? std::unique_ptr<gtsp::TourSolver>(std::make_unique<gtsp::CoverSolver>(solverConfigFor(settings)))
                  : std::unique_ptr<gtsp::TourSolver>(std::make_unique<gtsp::Solver>(solverConfigFor(settings)))),
      checker_(settings.checker),
      leg_planner_(settings.legs, checker_, nullptr),
      lazy_(settings.lazy, nullptr),
      escaping_(leg_planner_, checker_),
      book_(settings.book),
      blacklist_(1 << 14),
      frontier_tried_(1 << 15),
      struck_(1 << 14),
      pocket_marked_(1 << 12),
      observed_(1 << 14),
      given_up_(1 << 14) {
  if (settings_.defer_polar) generator_.setPolarEnabled(false);
  breadcrumbs_.resize(std::max<std::size_t>(settings.breadcrumb_capacity, 2));
  viewpoint_scratch_.resize(static_cast<std::size_t>(capacityFor(settings).max_vertices));
  tour_.reserve(viewpoint_scratch_.size());
  vertex_keys_.reserve(viewpoint_scratch_.size());
  warm_order_.reserve(viewpoint_scratch_.size());
  tour_faces_.reserve(viewpoint_scratch_.size() * 8);
  capture_queue_.resize(256);
  served_faces_.reserve(4096);
  capture_planned_.resize(16384);
  capture_planned_n_.assign(capture_queue_.size(), 0);
  infra_scratch_.reserve(static_cast<std::size_t>(inspect::normalizedConfig(settings.candidates).max_voxels) * 4);
  uninspectable_.reserve(settings.max_uninspectable);
  iterations_.reserve(4096);
  finish_reason_.reserve(128);
}

InspectionPlanner::~InspectionPlanner() = default;

bool InspectionPlanner::inBounds(const Eigen::Vector3d& p) const {
  return (p.array() >= bounds_min_enu_m_.array()).all() && (p.array() <= bounds_max_enu_m_.array()).all();
}

void InspectionPlanner::observeVehicle(const VehicleView& v) {
  vehicle_ = v;
  have_vehicle_ = true;
  const double rad = settings_.geofence_radius_m;
  bounds_min_enu_m_ = Eigen::Vector3d(v.home_enu_m.x() - rad, v.home_enu_m.y() - rad, settings_.ground_z_m);
  bounds_max_enu_m_ = Eigen::Vector3d(v.home_enu_m.x() + rad, v.home_enu_m.y() + rad, v.home_enu_m.z() + settings_.geofence_max_altitude_m);
  if (mission_start_s_ < 0) mission_start_s_ = v.t_s;
  flown_.add(v.position_enu_m);
  if (!v.position_enu_m.allFinite()) return;
  // The track a retreat walks back starts where the climb ends: the take-off column leads down to
  // the ground. (A retreat 0.5 s into the mission, from a start the LiDAR on its side had not yet
  // seen all round, walked the climb's crumbs and set the vehicle down on box_girder_bridge; every
  // leg from there started in collision with the ground, and the mission ended with 0 voxels.)
  if (!climbed_ && v.position_enu_m.z() < v.takeoff_enu_m.z() - kClimbDoneToleranceM) return;
  climbed_ = true;
  const std::size_t cap = breadcrumbs_.size();
  const std::size_t last = (crumb_head_ + cap - 1) % cap;
  if (crumb_count_ == 0 || (breadcrumbs_[last] - v.position_enu_m).squaredNorm() >= 1.0) {
    breadcrumbs_[crumb_head_] = v.position_enu_m;
    crumb_head_ = (crumb_head_ + 1) % cap;
    crumb_count_ = std::min(crumb_count_ + 1, cap);
  }
}

LegRequest InspectionPlanner::nextLeg(const VehicleView& vehicle, Leg& out) {
  observeVehicle(vehicle);
  if (leg_ready_) {
    out = pending_leg_;
    leg_ready_ = false;
    leg_wanted_ = false;
    ++counters_.legs;
    startFlying(out);
    if (going_home_) {
      home_reached_ = true;
      going_home_ = false;
    }
    return LegRequest::kLeg;
  }
  flying_ = false;  // the executive asks: the leg handed out last is over
  leg_blocked_ = false;
  if (stage_ == Stage::kFinished) return LegRequest::kFinished;
  leg_wanted_ = true;
  return LegRequest::kWait;
}

void InspectionPlanner::onCapture(const CaptureReport& c) {
  ++counters_.captures;
  if (capture_n_ >= capture_queue_.size()) {
    ++counters_.capture_queue_overflow;
    return;
  }
  inspect::Capture& q = capture_queue_[capture_n_++];
  q.t_s = c.t_s;
  q.position_enu_m = c.position_enu_m;
  q.axis_enu = c.axis_enu;
  q.image_id = static_cast<std::uint32_t>(c.index);
  // The voxels this picture was planned for go with it (the next stop may be served before the
  // capture is booked, e.g. while the map is frozen for the next iteration).
  const std::size_t n = std::min(served_faces_.size(), capture_planned_.size() - capture_planned_used_);
  std::copy(served_faces_.begin(), served_faces_.begin() + static_cast<std::ptrdiff_t>(n),
            capture_planned_.begin() + static_cast<std::ptrdiff_t>(capture_planned_used_));
  capture_planned_n_[capture_n_ - 1] = static_cast<std::uint32_t>(n);
  capture_planned_used_ += n;
  served_faces_.clear();
}

void InspectionPlanner::onLegAborted(const VehicleView& vehicle) {
  observeVehicle(vehicle);
  leg_ready_ = false;
  flying_ = false;
  leg_blocked_ = false;
  if (stage_ == Stage::kTour) stage_ = Stage::kIdle;  // replan from where it is
}

void InspectionPlanner::processCaptures(exec::Budget& budget) {
  if (capture_n_ == 0 || mapFrozen()) return;
  const std::size_t done = book_.processCaptures(map_, {capture_queue_.data(), capture_n_}, budget);
  const inspect::MapOccupancy occupied(map_, settings_.book.unknown);
  std::size_t planned_done = 0;
  for (std::size_t i = 0; i < done; ++i) {
    const inspect::Capture& shot = capture_queue_[i];
    const std::size_t n = capture_planned_n_[i];
    counters_.planned_voxels += n;
    for (std::size_t k = planned_done; k < planned_done + n; ++k) {
      const inspect::FaceRef face = capture_planned_[k];
      if (map_.label(face.voxel) == map::Label::kInfraInspected) {
        ++counters_.planned_voxels_hit;
        continue;
      }
      noteMissedVoxel(face.voxel);
      // Why not: the rule's first failing condition for the planned face, from where it was taken.
      const inspect::ViewCheck c = inspect::checkFaceView(settings_.book.view, map_.resolutionM(), face, shot.position_enu_m, shot.axis_enu, occupied);
      const map::Label now = map_.label(face.voxel);
      if (now != map::Label::kInfraUninspected || occupied(map::neighbour(face.voxel, static_cast<int>(face.face)))) {
        ++counters_.missed_other;  // no longer BN, or the face no longer exposed:
        if (now == map::Label::kInfraInspected) ++counters_.missed_already;                       // an earlier picture did it
        else if (now == map::Label::kFree || now == map::Label::kUnknown) ++counters_.missed_vanished;  // the voxel is no longer occupied
        else if (now == map::Label::kInfraUninspected) ++counters_.missed_covered;                // its face's neighbour is now occupied
        continue;
      }
      switch (c.verdict) {
        case inspect::ViewVerdict::kTooClose:
        case inspect::ViewVerdict::kTooFar: ++counters_.missed_distance; break;
        case inspect::ViewVerdict::kOutsideCone: ++counters_.missed_cone; break;
        case inspect::ViewVerdict::kOutsideFov: ++counters_.missed_fov; break;
        case inspect::ViewVerdict::kOccluded: ++counters_.missed_occluded; break;
        default: ++counters_.missed_other; break;
      }
    }
    planned_done += n;
  }
  std::copy(capture_planned_.begin() + static_cast<std::ptrdiff_t>(planned_done),
            capture_planned_.begin() + static_cast<std::ptrdiff_t>(capture_planned_used_), capture_planned_.begin());
  capture_planned_used_ -= planned_done;
  std::copy(capture_planned_n_.begin() + static_cast<std::ptrdiff_t>(done), capture_planned_n_.begin() + static_cast<std::ptrdiff_t>(capture_n_),
            capture_planned_n_.begin());
  // processCaptures numbers captures in order; keep the rest queued.
  std::copy(capture_queue_.begin() + static_cast<std::ptrdiff_t>(done), capture_queue_.begin() + static_cast<std::ptrdiff_t>(capture_n_),
            capture_queue_.begin());
  capture_n_ -= done;
}

void InspectionPlanner::startFlying(const Leg& leg) {
  flying_leg_ = leg;
  flying_ = true;
  leg_blocked_ = false;
  flying_segment_ = 0;
  next_leg_check_s_ = vehicle_.t_s + settings_.leg_check_period_s;
  const double clearance_m = settings_.checker.vehicle.collisionRadiusM();
  for (std::int32_t i = 0; i + 1 < leg.point_count; ++i) {
    flying_floor_m_[static_cast<std::size_t>(i)] =
        i < pending_near_segments_ ? occupiedClearanceM(occupancy_, leg.points_enu_m[i], leg.points_enu_m[i + 1], clearance_m) : clearance_m;
  }
}

namespace {
Eigen::Vector3d closestOnSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 0.0) return a;
  return a + std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) * ab;
}
constexpr double kLegCheckToleranceM = 0.05;  // rounding between the planner's checker and this exact test
}  // namespace

void InspectionPlanner::checkFlyingLeg(exec::Budget& budget) {
  if (!flying_ || leg_blocked_ || !(settings_.leg_check_period_s > 0.0) || vehicle_.t_s < next_leg_check_s_) return;
  next_leg_check_s_ = vehicle_.t_s + settings_.leg_check_period_s;
  const Leg& leg = flying_leg_;
  if (leg.point_count < 2) return;
  ++counters_.leg_checks;
  // Where along the leg the vehicle is: the nearest segment, moving on while the next is nearer.
  const Eigen::Vector3d& here = vehicle_.position_enu_m;
  auto nearest = [&](std::int32_t i) { return closestOnSegment(leg.points_enu_m[i], leg.points_enu_m[i + 1], here); };
  std::int32_t seg = std::min(flying_segment_, leg.point_count - 2);
  Eigen::Vector3d from = nearest(seg);
  while (seg + 2 < leg.point_count) {
    const Eigen::Vector3d next = nearest(seg + 1);
    if ((next - here).squaredNorm() > (from - here).squaredNorm()) break;
    ++seg;
    from = next;
  }
  flying_segment_ = seg;
  const double clearance_m = settings_.checker.vehicle.collisionRadiusM();
  std::uint64_t lookups = 0;
  double ahead_m = 0.0;
  for (std::int32_t i = seg; i + 1 < leg.point_count && ahead_m < settings_.leg_check_ahead_m; ++i) {
    const Eigen::Vector3d a = i == seg ? from : leg.points_enu_m[i];
    const Eigen::Vector3d& b = leg.points_enu_m[i + 1];
    if (occupiedClearanceM(occupancy_, a, b, clearance_m, &lookups) < flying_floor_m_[static_cast<std::size_t>(i)] - kLegCheckToleranceM) {
      leg_blocked_ = true;
      ++counters_.legs_blocked;
      break;
    }
    ahead_m += (b - a).norm();
  }
  counters_.leg_check_lookups += lookups;
  budget.charge(lookups);
}

void InspectionPlanner::step(exec::Budget& budget) {
  const exec::TimeUs w0 = wall_clock_ != nullptr ? wall_clock_->nowUs() : 0;
  const Stage stage_at_start = stage_;
  processCaptures(budget);
  checkFlyingLeg(budget);
  if (have_vehicle_ && stage_ != Stage::kFinished && stage_ != Stage::kHome && mission_start_s_ >= 0 &&
      vehicle_.t_s - mission_start_s_ > settings_.max_duration_s && !mapFrozen()) {
    finish("mission time limit reached");
  }
  // While an iteration computes, the vehicle keeps flying the previous tour.
  const bool computing = stage_ == Stage::kGenerate || stage_ == Stage::kBuild || stage_ == Stage::kSolve ||
                         stage_ == Stage::kSnapshot || stage_ == Stage::kLazy;
  if (computing && leg_wanted_ && !leg_ready_ && tour_next_ < tour_.size()) serveTourLeg(budget);
  switch (stage_) {
    case Stage::kIdle:
      if (leg_wanted_ && !leg_ready_ && have_vehicle_ && vehicle_.t_s >= retry_at_s_)
        beginIteration(settings_.mode == PlannerMode::kFrontier);
      break;
    case Stage::kGenerate:
      if (generator_.step(budget) == inspect::GeneratorPhase::kDone) stage_ = Stage::kBuild;
      break;
    case Stage::kBuild: stepBuild(); break;
    case Stage::kSolve: {
      const std::uint64_t left = settings_.gtsp_work_units > solve_work_ ? settings_.gtsp_work_units - solve_work_ : 0;
      exec::Budget slice = budget.sliceFine(left, settings_.gtsp_units_per_work_unit);
      const bool timed = budget.hasDeadline();
      const exec::TimeUs t0_us = timed ? budget.clock()->nowUs() : 0;
      const gtsp::SolveResult r = solver_->solve(slice);
      if (timed) solve_us_ += budget.clock()->nowUs() - t0_us;
      budget.chargeFine(slice.workUsed(), settings_.gtsp_units_per_work_unit);
      solve_work_ += std::max<std::uint64_t>(slice.workUsed(), 1);
      if (r.status != gtsp::Status::kOk) {
        ++counters_.build_failures;
        stage_ = Stage::kFrontier;
      } else if (solve_work_ >= settings_.gtsp_work_units) {
        stage_ = Stage::kSnapshot;
      } else if (timed && solve_us_ >= settings_.gtsp_time_us) {
        ++counters_.solves_time_capped;
        stage_ = Stage::kSnapshot;
      }
      break;
    }
    case Stage::kSnapshot: stepSnapshot(); break;
    case Stage::kLazy: stepLazy(budget); break;
    case Stage::kTour:
      if (leg_wanted_ && !leg_ready_) {
        stepTourLeg(budget);
      } else if (!leg_wanted_ && vehicle_.t_s - iteration_start_s_ >= settings_.replan_period_s) {
        // Receding horizon: plan the next iteration while the vehicle flies its current leg.
        beginIteration(false);
      }
      break;
    case Stage::kFrontier:
      if (leg_wanted_ && !leg_ready_) stepFrontier(budget);
      break;
    case Stage::kHome:
      if (leg_wanted_ && !leg_ready_) stepHome(budget);
      break;
    case Stage::kFinished: break;
  }
  if (wall_clock_ != nullptr) {
    const double dt = static_cast<double>(wall_clock_->nowUs() - w0) * 1e-6;
    iteration_wall_s_ += dt;
    total_compute_s_ += dt;
    if (!iterations_.empty()) {
      iterations_.back().compute_s = iteration_wall_s_;
      iterations_.back().stage_s[static_cast<int>(stage_at_start)] += dt;
    }
    max_iteration_s_ = std::max(max_iteration_s_, iteration_wall_s_);
  }
}

void InspectionPlanner::beginIteration(bool frontier) {
  ++counters_.iterations;
  IterationRecord rec;
  rec.index = static_cast<std::int32_t>(counters_.iterations);
  rec.t_start_s = vehicle_.t_s;
  rec.frontier = frontier;
  if (iterations_.size() < iterations_.capacity()) iterations_.push_back(rec);
  iteration_wall_s_ = 0.0;
  iteration_start_s_ = vehicle_.t_s;
  if (frontier) {
    tour_.clear();
    tour_next_ = 0;
    stage_ = Stage::kFrontier;
    return;
  }
  map_.setVehiclePosition(vehicle_.position_enu_m);
  reopenCoveredVoxels();
  if (generator_.begin(map_, vehicle_.position_enu_m, &blacklist_, &observed_, &given_up_) != inspect::BeginStatus::kOk) {
    ++counters_.build_failures;
    finish("viewpoint generator refused its configuration");
    return;
  }
  stage_ = Stage::kGenerate;
}

void InspectionPlanner::ruleInfrastructure(bool uninspected_only, bool require_exposed) {
  infra_scratch_.clear();
  map::InfraQuery q;
  q.uninspected_only = uninspected_only;
  q.require_exposed = require_exposed;
  q.exposure = map::FaceExposure::kNeighbourNotOccupied;  // the inspection rule's exposure
  q.max_voxels = infra_scratch_.capacity();
  map_.infrastructureVoxels(q, infra_scratch_);
  if (infra_scratch_.size() >= infra_scratch_.capacity()) ++counters_.infrastructure_truncated;
}

void InspectionPlanner::reopenCoveredVoxels() {
  // A face inspected while the voxel across it was not yet mapped as surface, since seen occupied,
  // no longer counts (CONTRACT.md: a voxel is inspected when one of its exposed faces is); a voxel
  // whose every inspected face is covered so is BN again. Left BI, it was counted inspected by the
  // planner and not by the rule (box_girder_bridge, scene seed 4: six deck voxels whose tops were
  // pictured before the layer above them was mapped).
  ruleInfrastructure(false, false);
  for (const map::InfraVoxel& v : infra_scratch_) {
    if (v.inspected_faces == 0 || (v.inspected_faces & v.exposed_faces) != 0) continue;
    if (map_.clearFacesInspected(v.index, v.inspected_faces) == map::MarkResult::kMarked) ++counters_.reopened_voxels;
  }
  infra_scratch_.clear();
}

void InspectionPlanner::stepBuild() {
  const inspect::BuildReport r =
      builder_.build(generator_, vehicle_.position_enu_m,
                     {settings_.reduction, true, settings_.stop_cost_m, settings_.crowded_shots_per_voxel}, instance_);
  if (r.crowded) ++counters_.crowded_builds;
  if (!iterations_.empty()) {
    IterationRecord& rec = iterations_.back();
    rec.bn_voxels = static_cast<std::int32_t>(generator_.voxels().size());
    rec.clusters = r.clusters;
    rec.vertices = r.vertices;
    rec.uninspectable_voxels = r.uninspectable_voxels;
    rec.pending_voxels = r.pending_voxels;
    rec.deferred_voxels = r.deferred_voxels;
  }
  if (r.status == inspect::BuildStatus::kOk && r.clusters > 0) {
    solver_->reseed(settings_.solver.seed + counters_.iterations);
    if (solver_->load(instance_) == gtsp::Status::kOk) {
      warmStartFromTour();
      solve_work_ = 0;
      solve_us_ = 0;
      stage_ = Stage::kSolve;
      return;
    }
    ++counters_.build_failures;
  } else if (r.status != inspect::BuildStatus::kNothingToInspect) {
    ++counters_.build_failures;
  }
  // Nothing with a viewpoint. Deferred polar viewpoints join now, in a new iteration at once.
  const bool nothing = r.status == inspect::BuildStatus::kNothingToInspect || (r.status == inspect::BuildStatus::kOk && r.clusters == 0);
  if (nothing && settings_.candidates.polar_fallback && !generator_.polarEnabled()) {
    generator_.setPolarEnabled(true);
    counters_.polar_joined_iteration = counters_.iterations + 1;
    beginIteration(false);
    return;
  }
  // Else explore (the frontier search decides whether the mission is over).
  stage_ = Stage::kFrontier;
  if (!iterations_.empty()) iterations_.back().frontier = true;
}

void InspectionPlanner::warmStartFromTour() {
  // Only the covering solver repairs a partial order (the paper's reduction would answer kWrongModel).
  if (!settings_.warm_start || settings_.reduction != inspect::Reduction::kCovering) return;
  // The stop being flown to (the vehicle gets there whatever this iteration decides), then the
  // stops not served yet, each as the new instance's vertex at the same position whose camera axis
  // is closest to the old one.
  std::size_t first = tour_next_;
  if (!leg_wanted_ && first > 0 && first <= tour_.size() && tour_[first - 1].position_enu_m == pending_leg_.stop.position_enu_m) --first;
  if (first >= tour_.size()) return;
  vertex_keys_.clear();
  const gtsp::VertexId n = instance_.vertexCount();
  for (gtsp::VertexId v = 0; v < n && vertex_keys_.size() < vertex_keys_.capacity(); ++v) {
    const auto vp = builder_.viewpoint(v);
    if (vp && vp->position_key != 0) vertex_keys_.emplace_back(vp->position_key, v);
  }
  std::sort(vertex_keys_.begin(), vertex_keys_.end());
  warm_order_.clear();
  for (std::size_t i = first; i < tour_.size() && warm_order_.size() < warm_order_.capacity(); ++i) {
    const TourStop& s = tour_[i];
    if (struck_.contains(s.key)) {  // its leg failed once: the solve decides afresh where it goes
      ++counters_.warm_struck_left_out;
      continue;
    }
    auto it = std::lower_bound(vertex_keys_.begin(), vertex_keys_.end(), std::make_pair(s.key, gtsp::VertexId{-1}));
    gtsp::VertexId best = gtsp::kNoVertex;
    double best_dot = -2.0;
    for (; it != vertex_keys_.end() && it->first == s.key; ++it) {
      const auto vp = builder_.viewpoint(it->second);
      const double dot = vp->pose.axis_enu.dot(s.pose.axis_enu);
      if (dot > best_dot) {
        best_dot = dot;
        best = it->second;
      }
    }
    if (best != gtsp::kNoVertex) warm_order_.push_back(best);
  }
  if (!warm_order_.empty() && solver_->warmStartPartial(warm_order_) == gtsp::Status::kOk) ++counters_.warm_starts;
}

bool InspectionPlanner::prepareSnapshot(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool whole_bounds, bool around_tour) {
  Eigen::Vector3d lo = a.cwiseMin(b), hi = a.cwiseMax(b);
  if (whole_bounds) {
    lo = bounds_min_enu_m_;
    hi = bounds_max_enu_m_;
  } else {
    for (std::size_t i = 0; around_tour && i < tour_.size(); ++i) {
      lo = lo.cwiseMin(tour_[i].position_enu_m);
      hi = hi.cwiseMax(tour_[i].position_enu_m);
    }
    lo -= Eigen::Vector3d::Constant(settings_.snapshot_margin_m);
    hi += Eigen::Vector3d::Constant(settings_.snapshot_margin_m);
    lo = lo.cwiseMax(bounds_min_enu_m_);
    hi = hi.cwiseMin(bounds_max_enu_m_);
  }
  motion::Aabb box{toMotion(lo), toMotion(hi)};
  if (!box.valid()) {
    ++counters_.snapshot_failures;
    return false;
  }
  // Shrink (around the pair's midpoint) until it fits the checker's capacity.
  for (int attempt = 0; attempt < 8; ++attempt) {
    const motion::CheckerStatus s = checker_.prepare(occupancy_, box);
    if (s == motion::CheckerStatus::kOk) {
      snapshot_t_s_ = vehicle_.t_s;
      return true;
    }
    if (s != motion::CheckerStatus::kRegionTooLarge) break;
    const motion::Vec3 mid = (box.min_m + box.max_m) * 0.5;
    const motion::Vec3 half = (box.max_m - box.min_m) * 0.5 * 0.8;
    const motion::Vec3 pa = toMotion(a.cwiseMin(b)), pb = toMotion(a.cwiseMax(b));
    box.min_m = {std::min(mid.x - half.x, pa.x - 2.0), std::min(mid.y - half.y, pa.y - 2.0), std::min(mid.z - half.z, pa.z - 2.0)};
    box.max_m = {std::max(mid.x + half.x, pb.x + 2.0), std::max(mid.y + half.y, pb.y + 2.0), std::max(mid.z + half.z, pb.z + 2.0)};
  }
  ++counters_.snapshot_failures;
  return false;
}

void InspectionPlanner::stepSnapshot() {
  loadTour();  // the tour's stops bound the snapshot
  if (!prepareSnapshot(vehicle_.position_enu_m, vehicle_.position_enu_m, false)) {
    stage_ = Stage::kTour;  // legs will try their own snapshots
    return;
  }
  stage_ = Stage::kLazy;
}

void InspectionPlanner::stepLazy(exec::Budget& budget) {
  exec::Budget b = exec::Budget::work(settings_.lazy_work_units);
  const motion::LazyResult r = lazy_.run(instance_, *solver_, escaping_, b);
  budget.charge(b.workUsed());
  if (!iterations_.empty()) iterations_.back().lazy_rounds = r.rounds;
  counters_.last_lazy = r.outcome;
  for (const auto& d : r.decisions)
    if (d.verdict == motion::LegVerdict::kUpdated) ++counters_.lazy_updates;
  if (r.outcome == motion::LazyOutcome::kBlacklist) {
    // As for the tour's legs: a failure at the start's end strikes the stop, and a stuck vehicle
    // backs out along its track before the next iteration.
    ++counters_.lazy_leg_failures;
    counters_.last_leg_failure = leg_planner_.last().status;
    const auto vp = builder_.viewpoint(r.blacklisted);
    const inspect::PositionKey key = vp ? vp->position_key : 0;
    if (blameGoal(key)) {
      blacklistPosition(key, vp ? vp->position_enu_m : vehicle_.position_enu_m, motion::noPathFound(counters_.last_leg_failure));
      ++counters_.blacklisted;
    } else if (stuck_count_ >= settings_.stuck_failures && !leg_ready_) {
      planRetreat();
    }
    stage_ = Stage::kIdle;  // a new iteration (without it, if blacklisted)
    return;
  }
  // Accepted, or no verdict within the budget: fly the (possibly re-solved) tour, each leg planned
  // for real before it is flown.
  loadTour();
  stage_ = Stage::kTour;
}

void InspectionPlanner::loadTour() {
  const std::span<const gtsp::VertexId> tour = solver_->bestTour();
  const std::size_t n = builder_.viewpointsOfTour(tour, viewpoint_scratch_);
  tour_.clear();
  tour_faces_.clear();
  const auto pairs = generator_.pairs();
  const auto faces = generator_.faces();
  for (std::size_t i = 0; i < n; ++i) {
    const inspect::Viewpoint& vp = viewpoint_scratch_[i];
    TourStop s;
    s.position_enu_m = vp.position_enu_m;
    s.pose = vp.pose;
    s.key = vp.position_key;
    s.observe = vp.observe;
    s.voxel_begin = static_cast<std::int32_t>(tour_faces_.size());
    const auto gen_voxels = generator_.voxels();
    for (const std::int32_t v : vp.observed_voxels) {  // observation stops: the voxels they map
      if (v < 0 || static_cast<std::size_t>(v) >= gen_voxels.size()) continue;
      if (tour_faces_.size() < tour_faces_.capacity()) tour_faces_.push_back(inspect::FaceRef{gen_voxels[static_cast<std::size_t>(v)].index, map::Face{}});
    }
    for (const std::int32_t p : vp.pairs) {
      if (p < 0 || static_cast<std::size_t>(p) >= pairs.size()) continue;
      const std::int32_t f = pairs[static_cast<std::size_t>(p)].face;
      if (f < 0 || static_cast<std::size_t>(f) >= faces.size()) continue;
      if (tour_faces_.size() < tour_faces_.capacity()) tour_faces_.push_back(faces[static_cast<std::size_t>(f)].ref);
    }
    s.voxel_count = static_cast<std::int32_t>(tour_faces_.size()) - s.voxel_begin;
    if (tour_.size() < tour_.capacity()) tour_.push_back(s);
  }
  tour_next_ = 0;
  if (!iterations_.empty()) {
    iterations_.back().tour_viewpoints = static_cast<std::int32_t>(tour_.size());
    iterations_.back().tour_cost_m = solver_->bestCost();
  }
}

bool InspectionPlanner::stopStillUseful(const TourStop& s) const {
  for (std::int32_t i = 0; i < s.voxel_count; ++i) {
    if (map_.label(tour_faces_[static_cast<std::size_t>(s.voxel_begin + i)].voxel) == map::Label::kInfraUninspected) return true;
  }
  return false;
}

bool InspectionPlanner::planLegTo(const Eigen::Vector3d& goal, exec::Budget& budget) {
  const Eigen::Vector3d start = vehicle_.position_enu_m;
  motion::PlanStatus failure = motion::PlanStatus::kStartInCollision;  // if no attempt gets to plan
  bool fresh_made = false;
  for (int attempt = 0; attempt < 2; ++attempt) {
    const bool inside = checker_.prepared() && checker_.bounds().contains(toMotion(start)) && checker_.bounds().contains(toMotion(goal));
    const bool young = vehicle_.t_s - snapshot_t_s_ <= settings_.snapshot_max_age_s;
    if (attempt == 1 && fresh_made) break;  // the first attempt already had a fresh one
    if (attempt == 1 || !inside || !young) {
      // Around this leg only: the iteration's snapshot (round the whole tour) is too old or did
      // not hold it, and re-making that one per leg, on a large scene shrunk again each time, cost
      // most of an iteration (inspection_world: 0.87 s of legs in one).
      if (!prepareSnapshot(start, goal, false, false)) return false;
      fresh_made = true;
      ++counters_.leg_snapshots;
    }
    const std::optional<motion::Vec3> from = escapePoint(checker_, toMotion(start));
    if (!from) continue;  // boxed in by the snapshot: a fresh one may see more
    exec::Budget b = exec::Budget::work(settings_.leg_work_units);
    const motion::PlannerResult r = leg_planner_.plan(*from, toMotion(goal), b);
    budget.charge(b.workUsed());
    failure = r.status;
    if (motion::noPathFound(r.status)) {
      break;  // a fresh snapshot would not change that
    }
    if (motion::hasPath(r.status)) {
      if (r.reversed) ++counters_.reversed_legs;
      pending_leg_.point_count = 0;
      pending_leg_.push(start);
      pending_near_segments_ = 0;
      if (toEigen(*from) != start) {
        pending_leg_.push(toEigen(*from));
        pending_near_segments_ = 1;  // out of the clearance of what it stands next to
        ++counters_.escapes;
      }
      const auto path = leg_planner_.path();
      for (std::size_t i = 1; i < path.size(); ++i) {
        if (!pending_leg_.push(toEigen(path[i]))) return false;
      }
      if (pending_leg_.point_count < 2) pending_leg_.push(goal);
      stuck_count_ = 0;
      start_blocked_in_row_ = 0;
      return true;
    }
  }
  ++counters_.leg_plan_failures;
  start_blocked_in_row_ = failure == motion::PlanStatus::kStartInCollision ? start_blocked_in_row_ + 1 : 0;
  counters_.last_leg_failure = failure;
  ++counters_.leg_failures_by_status[static_cast<std::size_t>(failure) % kPlanStatusCount];
  return false;
}

void InspectionPlanner::stepTourLeg(exec::Budget& budget) {
  const bool period_over = vehicle_.t_s - iteration_start_s_ >= settings_.replan_period_s;
  if (!(period_over && tour_next_ > 0)) {
    serveTourLeg(budget);
    if (leg_ready_ || tour_next_ < tour_.size()) return;  // a leg, or more stops to try next step
  }
  stage_ = Stage::kIdle;  // replan (the next step begins an iteration)
}

bool InspectionPlanner::stopCoveredLater(std::size_t index) const {
  return coveredByLaterStops(std::span<const TourStop>(tour_), std::span<const inspect::FaceRef>(tour_faces_), index,
                             [this](const map::VoxelIndex& v) { return map_.label(v) == map::Label::kInfraUninspected; });
}

void InspectionPlanner::serveTourLeg(exec::Budget& budget) {
  while (tour_next_ < tour_.size()) {
    const TourStop& next = tour_[tour_next_];
    if (next.deferred) {
      ++tour_next_;
    } else if (!stopStillUseful(next)) {
      ++counters_.viewpoints_skipped;
      ++tour_next_;
    } else if (settings_.skip_stops_covered_later && stopCoveredLater(tour_next_)) {
      ++counters_.stops_covered_later;
      ++tour_next_;
    } else {
      break;
    }
  }
  if (tour_next_ >= tour_.size()) return;
  const TourStop& s = tour_[tour_next_++];
  if (planLegTo(s.position_enu_m, budget)) {
    served_faces_.clear();
    if (s.observe) {
      observed_.insert(s.key);
      ++counters_.observe_legs;
      pending_leg_.stop = Stop{};
      pending_leg_.stop.position_enu_m = s.position_enu_m;
      pending_leg_.stop.yaw_enu_rad = s.pose.yaw_enu_rad;
      pending_leg_.stop.capture = false;
      leg_ready_ = true;
      return;
    }
    for (std::int32_t i = 0; i < s.voxel_count; ++i) {
      const inspect::FaceRef& f = tour_faces_[static_cast<std::size_t>(s.voxel_begin + i)];
      if (map_.label(f.voxel) == map::Label::kInfraUninspected && served_faces_.size() < served_faces_.capacity()) served_faces_.push_back(f);
    }
    pending_leg_.stop.position_enu_m = s.position_enu_m;
    pending_leg_.stop.yaw_enu_rad = s.pose.yaw_enu_rad;
    pending_leg_.stop.gimbal_pitch_rad = s.pose.pitch_rad;
    pending_leg_.stop.capture = true;
    leg_ready_ = true;
    return;
  }
  if (blameGoal(s.key)) {
    blacklistPosition(s.key, s.position_enu_m, motion::noPathFound(counters_.last_leg_failure));
    ++counters_.blacklisted;
  }
  if (motion::noPathFound(counters_.last_leg_failure)) deferStopsLike(s);
  if (stuck_count_ >= settings_.stuck_failures && planRetreat()) {
    tour_next_ = tour_.size();  // replan from where the retreat ends
  }
}

void InspectionPlanner::deferStopsLike(const TourStop& failed) {
  constexpr double kSamePositionM = 1e-6;
  const bool polar = inspect::isPolarKey(failed.key);
  for (std::size_t i = tour_next_; i < tour_.size(); ++i) {
    TourStop& t = tour_[i];
    if (t.deferred) continue;
    const double d = (t.position_enu_m - failed.position_enu_m).norm();
    const bool pocket = polar && inspect::isPolarKey(t.key) && d <= settings_.pocket_radius_m;
    if (!(d <= kSamePositionM || pocket)) continue;
    t.deferred = true;
    ++counters_.stops_deferred;
    if (pocket) struck_.insert(t.key);
  }
}

void InspectionPlanner::noteMissedVoxel(map::VoxelIndex v) {
  // A voxel pictures were planned for and that stayed BN: after max_voxel_misses such pictures it
  // is given up (left out of V_BN, listed as uninspectable at the end). A surface voxel that
  // flickers between occupied and free, or whose planned face turns out covered, would otherwise
  // be chased for ever.
  if (settings_.max_voxel_misses <= 0) return;
  const inspect::PositionKey key = inspect::positionKey(v);
  if (given_up_.contains(key)) return;
  std::size_t slot = SIZE_MAX;
  for (std::size_t i = 0; i < miss_n_; ++i) {
    if (miss_key_list_[i] == key) {
      slot = i;
      break;
    }
  }
  if (slot == SIZE_MAX) {
    if (miss_n_ >= miss_key_list_.size()) return;
    slot = miss_n_++;
    miss_key_list_[slot] = key;
    miss_count_[slot] = 0;
  }
  if (++miss_count_[slot] >= settings_.max_voxel_misses) {
    given_up_.insert(key);
    ++counters_.voxels_given_up;
  }
}

void InspectionPlanner::blacklistPosition(inspect::PositionKey key, const Eigen::Vector3d& position_enu_m, bool no_path) {
  if (key == 0) return;
  blacklist_.add(key);
  // An off-centre point sits in a tight spot: its voxel's other half-lattice points, or its face's
  // other polar samples, go with it.
  if (const inspect::PositionKey block = inspect::neighbourhoodBlockKey(key); block != 0) blacklist_.add(block);
  // A polar sample's pocket: every face's samples around it.
  if (inspect::isPolarKey(key)) {
    if (const auto v = map::indexAt(position_enu_m, map_.resolutionM())) blacklist_.add(inspect::polarRegionKey(*v));
    return;
  }
  // A lattice stop no path reached: the second in its block takes the block's lattice with it (on
  // arch_bridge, scene seed 2, the space under the deck, seen through gaps too narrow to fly,
  // cost 44 failed legs one viewpoint at a time, most of them in two blocks). A goal blocked,
  // unknown or outside says nothing about its neighbours and marks nothing.
  if (!no_path || !settings_.pocket_blocks) return;
  const inspect::PositionKey region = inspect::latticeRegionKey(inspect::voxelOfKey(key));
  if (!pocket_marked_.contains(region)) {
    pocket_marked_.insert(region);  // the first in its block (a full set marks no more)
    return;
  }
  if (blacklist_.contains(region)) return;
  blacklist_.add(region);
  ++counters_.pockets_blacklisted;
}

bool InspectionPlanner::blameGoal(inspect::PositionKey key) {
  if (!startSideFailure(counters_.last_leg_failure)) return true;  // the goal itself is blocked, unknown or outside
  // A polar sample is off every lattice, in a pocket by construction: no path there is no sign
  // that the vehicle is stuck (covered_bridge: polar samples inside the roofed deck, reached only
  // through its ends, cost a retreat every third failure), so it counts nothing towards a retreat.
  // But one failure is not enough against it either: the pocket may open as the map grows round
  // it (arch_bridge, scene seed 2: sixteen samples under the deck failed from one place within
  // 0.2 s, all in a pocket of the snapshot that let their searches from the goal grow 4 or 5 nodes;
  // flown to a few seconds later they were reached, one after the other). It goes on its second.
  if (inspect::isPolarKey(key)) {
    if (struck_.contains(key)) return true;
    struck_.insert(key);
    ++counters_.budget_strikes;
    return false;
  }
  if ((vehicle_.position_enu_m - stuck_origin_).norm() > 1.0) {
    stuck_origin_ = vehicle_.position_enu_m;
    stuck_count_ = 0;
  }
  ++stuck_count_;
  if (key == 0 || struck_.contains(key)) return true;  // failed from another place before
  struck_.insert(key);
  ++counters_.budget_strikes;
  return false;
}

bool InspectionPlanner::planRetreat() {
  stuck_count_ = 0;
  const Eigen::Vector3d here = vehicle_.position_enu_m;
  const std::size_t cap = breadcrumbs_.size();
  // A start the snapshot calls blocked (a thin deck or wall, free when the vehicle came, now seen
  // within its clearance) is left the way it was reached, which was just flown: those crumbs are
  // trusted. From a free start each segment must be free (something may have been seen since).
  // The track back from here; `trusted` takes every crumb in reach, else each segment is checked.
  // The track is walked for at most kRetreatTrackFactor x retreat_m: one that folds back on
  // itself (legs to and fro in a corridor, earlier retreats) never gets retreat_m away, and walking
  // all of it flew 95 s back (covered_bridge with polar viewpoints). The leg then ends at the
  // walked crumb farthest from here. (An ordinary track took 3.0 x to get retreat_m away.)
  constexpr double kRetreatTrackFactor = 4.0;
  auto walk = [&](bool trusted) {
    pending_leg_.point_count = 0;
    pending_leg_.push(here);
    Eigen::Vector3d prev = here;
    double track_m = 0.0, far2 = 0.0;
    std::int32_t far_points = 1;
    for (std::size_t n = 1; n <= crumb_count_ && pending_leg_.point_count < kMaxLegPoints; ++n) {
      const Eigen::Vector3d& c = breadcrumbs_[(crumb_head_ + cap - n) % cap];
      if ((c - here).squaredNorm() < 1e-12) continue;  // the crumb it stands on
      if (!checker_.prepared() || !checker_.bounds().contains(toMotion(c)) ||
          (!trusted && !checker_.segmentFree(toMotion(prev), toMotion(c)))) {
        break;
      }
      track_m += (c - prev).norm();
      if (track_m > kRetreatTrackFactor * settings_.retreat_m) break;
      pending_leg_.push(c);
      prev = c;
      if ((c - here).squaredNorm() > far2) far2 = (c - here).squaredNorm(), far_points = pending_leg_.point_count;
      if ((c - here).norm() >= settings_.retreat_m) break;
    }
    pending_leg_.point_count = far_points;
    return pending_leg_.points_enu_m[static_cast<std::size_t>(far_points - 1)];
  };
  const bool start_blocked = !checker_.pointFree(toMotion(here));
  Eigen::Vector3d prev = walk(start_blocked);
  if (start_blocked) ++counters_.blocked_retreats;
  if (!start_blocked && (prev - here).norm() < 2.0) {
    // The checked track ends within 2 m: the way in passed closer to something seen since than the
    // clearance allows (a spandrel bay entered past a column). It was just flown, so it is taken
    // as flown; without this the vehicle stayed put and blacklisted every stop (arch_bridge, seed
    // 1: 2673 stops in 45 s, then the mission ended with 791 of 1386 voxels).
    prev = walk(true);
    ++counters_.blocked_retreats;
  }
  if ((prev - here).norm() < 2.0) {
    pending_leg_.point_count = 0;
    return false;  // nowhere to go back to
  }
  pending_leg_.stop = Stop{};
  pending_leg_.stop.position_enu_m = prev;
  pending_leg_.stop.yaw_enu_rad = vehicle_.yaw_enu_rad;
  pending_leg_.stop.capture = false;
  pending_near_segments_ = kMaxLegPoints;  // the flown track, maybe closer than the clearance
  served_faces_.clear();
  leg_ready_ = true;
  ++counters_.retreats;
  return true;
}

void InspectionPlanner::stepFrontier(exec::Budget& budget) {
  const double r = map_.resolutionM();
  const double clearance = settings_.candidates.clearance_m;
  // Infrastructure voxels (BN and BI) with a face whose neighbour is not occupied.
  ruleInfrastructure(false, true);
  const bool any_infrastructure = !infra_scratch_.empty();

  struct Target {
    map::VoxelIndex cell;      // the unknown cell
    map::VoxelIndex surface;   // the infrastructure voxel beside it (or the cell itself)
    int face = 0;
    double d2 = 0.0;
  };
  // Nearest targets first (bounded list).
  static constexpr std::size_t kMaxTargets = 256;
  Target targets[kMaxTargets];
  std::size_t tn = 0;
  auto offer = [&](const Target& t) {
    if (tn < kMaxTargets) {
      targets[tn++] = t;
      return;
    }
    std::size_t worst = 0;
    for (std::size_t i = 1; i < tn; ++i)
      if (targets[i].d2 > targets[worst].d2) worst = i;
    if (t.d2 < targets[worst].d2) targets[worst] = t;
  };
  std::uint64_t work = 0;
  for (const map::InfraVoxel& v : infra_scratch_) {
    for (int f = 0; f < 6; ++f) {
      if ((v.exposed_faces & (1u << f)) == 0) continue;
      const map::VoxelIndex c = map::neighbour(v.index, f);
      ++work;
      if (map_.label(c) != map::Label::kUnknown) continue;
      const Eigen::Vector3d cc = map::centerOf(c, r);
      if (!inBounds(cc) || frontier_tried_.contains(inspect::positionKey(c))) continue;
      bool touches_free = false;
      for (int g = 0; g < 6 && !touches_free; ++g) touches_free = map_.label(map::neighbour(c, g)) == map::Label::kFree;
      work += 6;
      if (!touches_free) continue;
      offer({c, v.index, f, (cc - vehicle_.position_enu_m).squaredNorm()});
    }
  }
  if (!any_infrastructure) {
    // Nothing of the structure seen yet: unknown space around the vehicle (rings, nearest first).
    for (double radius = 6.0; radius <= 24.0; radius += 6.0) {
      for (int a = 0; a < 16; ++a) {
        for (const double dz : {0.0, 3.0, -2.0}) {
          const double th = a * (2.0 * 3.14159265358979323846 / 16.0);
          const Eigen::Vector3d p = vehicle_.position_enu_m + Eigen::Vector3d(radius * std::cos(th), radius * std::sin(th), dz);
          const auto c = map::indexAt(p, r);
          if (!c || !inBounds(p) || map_.label(*c) != map::Label::kUnknown) continue;
          if (frontier_tried_.contains(inspect::positionKey(*c))) continue;
          offer({*c, *c, -1, (p - vehicle_.position_enu_m).squaredNorm()});
        }
      }
    }
  }
  if (tn == 0) {
    // No unknown space beside the structure or round the vehicle (what is seen is closed off, or a
    // tilted sensor saw only a little): classic frontiers, the first unknown cell along rays from the vehicle through known free space
    // (stopped by occupied cells), nearest first. A tilted or sparse LiDAR leaves much of the
    // space round the vehicle unknown; this keeps the vehicle turning and moving until it is seen.
    constexpr int kAzimuths = 32;
    constexpr double kElevationsDeg[] = {-60.0, -35.0, -15.0, 0.0, 15.0, 35.0, 60.0};
    const double step = 0.5 * r;
    // With structure known, only frontiers near what is left of it: free space carved by beams
    // that returned nothing ends in an unknown shell round every place flown, and chasing that
    // would never end.
    Eigen::Vector3d near_lo = Eigen::Vector3d::Constant(-1e18), near_hi = Eigen::Vector3d::Constant(1e18);
    if (any_infrastructure) {
      near_lo = Eigen::Vector3d::Constant(1e18);
      near_hi = Eigen::Vector3d::Constant(-1e18);
      for (const map::InfraVoxel& v : infra_scratch_) {
        near_lo = near_lo.cwiseMin(map::centerOf(v.index, r));
        near_hi = near_hi.cwiseMax(map::centerOf(v.index, r));
      }
      const Eigen::Vector3d pad = Eigen::Vector3d::Constant(settings_.frontier_max_m + 4.0);
      near_lo -= pad;
      near_hi += pad;
    }
    for (const double el_deg : kElevationsDeg) {
      const double el = el_deg * (3.14159265358979323846 / 180.0);
      for (int a = 0; a < kAzimuths; ++a) {
        const double th = a * (2.0 * 3.14159265358979323846 / kAzimuths);
        const Eigen::Vector3d dir(std::cos(el) * std::cos(th), std::cos(el) * std::sin(th), std::sin(el));
        for (double d = step; d <= settings_.frontier_ray_max_m; d += step) {
          const Eigen::Vector3d p = vehicle_.position_enu_m + dir * d;
          ++work;
          if (!inBounds(p)) break;
          const auto c = map::indexAt(p, r);
          if (!c) break;
          const map::Label l = map_.label(*c);
          // Close to the vehicle the sensor may see nothing (below, above a tilted mount): look past it.
          if (l == map::Label::kFree || (l == map::Label::kUnknown && d < settings_.frontier_min_m)) continue;
          if (l == map::Label::kUnknown && d >= settings_.frontier_min_m && !frontier_tried_.contains(inspect::positionKey(*c)) &&
              (p.array() >= near_lo.array()).all() && (p.array() <= near_hi.array()).all())
            offer({*c, *c, -1, (p - vehicle_.position_enu_m).squaredNorm()});
          break;
        }
      }
    }
  }
  budget.charge(work);
  std::sort(targets, targets + tn, [](const Target& a, const Target& b) {
    if (a.d2 != b.d2) return a.d2 < b.d2;
    return inspect::positionKey(a.cell) < inspect::positionKey(b.cell);
  });
  const inspect::CameraModel& camera = settings_.candidates.camera;
  const std::int32_t limit = std::min<std::int32_t>(static_cast<std::int32_t>(tn), settings_.max_frontier_targets);
  std::int32_t plans = 0;
  for (std::int32_t t = 0; t < limit && plans < kFrontierPlansPerStep; ++t) {
    const Target& tg = targets[t];
    ++counters_.frontier_targets_tried;
    const Eigen::Vector3d target = map::centerOf(tg.cell, r);
    // Look at the cell from known free space, preferring the side the surface faces.
    const Eigen::Vector3d prefer = tg.face >= 0 ? inspect::faceNormal(static_cast<map::Face>(tg.face)) : Eigen::Vector3d::UnitZ();
    FrontierLook from;
    from.min_m = settings_.frontier_min_m;
    from.max_m = settings_.frontier_max_m;
    from.clearance_m = clearance;
    from.max_elevation_rad = settings_.candidates.observe_max_elevation_rad;
    from.bounds_min_enu_m = bounds_min_enu_m_;
    from.bounds_max_enu_m = bounds_max_enu_m_;
    const std::optional<Eigen::Vector3d> vantage = frontierVantage(map_, tg.cell, prefer, vehicle_.position_enu_m, from, budget);
    if (!vantage) continue;  // not visible from mapped free space yet: maybe later
    const Eigen::Vector3d best = *vantage;
    ++plans;
    if (!planLegTo(best, budget)) {
      frontier_tried_.insert(inspect::positionKey(tg.cell));  // unreachable: do not try again
      continue;
    }
    frontier_tried_.insert(inspect::positionKey(tg.cell));  // visited: never again
    Stop& stop = pending_leg_.stop;
    stop.position_enu_m = best;
    const Eigen::Vector3d look = tg.face >= 0 ? inspect::faceCentre({tg.surface, static_cast<map::Face>(tg.face)}, r) : target;
    const inspect::CameraPose pose = inspect::aimCamera(camera, best, look);
    stop.yaw_enu_rad = pose.yaw_enu_rad;
    stop.gimbal_pitch_rad = pose.pitch_rad;
    stop.capture = settings_.mode == PlannerMode::kFrontier && tg.face >= 0;
    leg_ready_ = true;
    ++counters_.frontier_legs;
    frontier_failures_in_row_ = 0;
    stage_ = Stage::kIdle;  // after this leg: a new iteration sees what it revealed
    return;
  }
  // Nothing reachable now. The map grows while the vehicle hovers: look again a little later.
  if (tn > 0 && ++frontier_failures_in_row_ < kFrontierPatience) {
    retry_at_s_ = vehicle_.t_s + 1.0;
    stage_ = Stage::kIdle;
    return;
  }
  // Before giving up (the mission is over), look round where it is: a quarter turn at a time, so
  // that a sensor that does not see all round (a tilted mount) sweeps the space about the vehicle.
  if ((vehicle_.position_enu_m - look_origin_).norm() > 2.0 * r) {
    look_origin_ = vehicle_.position_enu_m;
    look_turns_ = 0;
  }
  if (look_turns_ < kLookTurns) {
    ++look_turns_;
    ++counters_.look_turns;
    pending_leg_.point_count = 0;
    pending_leg_.push(vehicle_.position_enu_m);
    pending_leg_.push(vehicle_.position_enu_m);
    pending_near_segments_ = 1;  // where it hovers
    Stop& stop = pending_leg_.stop;
    stop = Stop{};
    stop.position_enu_m = vehicle_.position_enu_m;
    stop.yaw_enu_rad = std::remainder(vehicle_.yaw_enu_rad + 0.5 * 3.14159265358979323846, 2.0 * 3.14159265358979323846);
    stop.capture = false;
    stop.turn = true;
    leg_ready_ = true;
    frontier_failures_in_row_ = kFrontierPatience - 2;  // after the turn: two more searches
    stage_ = Stage::kIdle;
    return;
  }
  // Every stop blacklisted because no leg could leave where the vehicle is says nothing about the
  // structure: the mission did not end, it got stuck (a start the map calls occupied or unknown
  // all round, such as the ground after a bad descent).
  if (start_blocked_in_row_ >= kStuckStartFailures) {
    finish("stuck: every leg from here starts in collision (occupied, unknown or too close)");
    return;
  }
  finish(any_infrastructure ? "no uninspected voxel with a viewpoint and no frontier left"
                            : "no infrastructure found and no frontier left");
}

void InspectionPlanner::finish(std::string_view reason) {
  finish_reason_.assign(reason.data(), reason.size());
  uninspectable_.clear();
  ruleInfrastructure(true, false);
  // Why each is left, as far as the planner knows: no face the rule could inspect (occupied all
  // round), faces only towards unmapped space (none to look at from mapped free space), given up
  // after missed pictures, or faces towards mapped free space and still no viewpoint left (none
  // within the band and cone from known free space, or those offered were refused or unreached).
  counters_.uninspectable_no_face = counters_.uninspectable_unmapped_face = 0;
  counters_.uninspectable_given_up = counters_.uninspectable_no_viewpoint = 0;
  for (const auto& v : infra_scratch_) {
    if (v.exposed_faces == 0) {
      ++counters_.uninspectable_no_face;
    } else if (given_up_.contains(inspect::positionKey(v.index))) {
      ++counters_.uninspectable_given_up;
    } else {
      bool free_face = false;
      for (int f = 0; f < 6 && !free_face; ++f) free_face = (v.exposed_faces >> f & 1u) != 0 && map_.label(map::neighbour(v.index, f)) == map::Label::kFree;
      ++(free_face ? counters_.uninspectable_no_viewpoint : counters_.uninspectable_unmapped_face);
    }
    if (uninspectable_.size() >= uninspectable_.capacity()) continue;
    uninspectable_.push_back(v.index);
  }
  tour_.clear();
  stage_ = Stage::kHome;
}

void InspectionPlanner::stepHome(exec::Budget& budget) {
  const Eigen::Vector3d home = vehicle_.takeoff_enu_m;
  stage_ = Stage::kFinished;
  if ((vehicle_.position_enu_m - home).norm() < 0.3) {
    home_reached_ = true;
    return;
  }
  if (planLegTo(home, budget)) {
    pending_leg_.stop.position_enu_m = home;
    pending_leg_.stop.yaw_enu_rad = vehicle_.yaw_enu_rad;
    pending_leg_.stop.gimbal_pitch_rad = 0.0;
    pending_leg_.stop.capture = false;
    going_home_ = true;
    leg_ready_ = true;
    return;
  }
  // No way home from here within the budget: back along the track and try again from there (a
  // few times; then the executive lands where it is, as before).
  if (startSideFailure(counters_.last_leg_failure) && home_retreats_ < 4 && planRetreat()) {
    ++home_retreats_;
    stage_ = Stage::kHome;
  }
}

std::size_t InspectionPlanner::describe(std::span<char> out) const {
  if (out.empty()) return 0;
  const int n = std::snprintf(
      out.data(), out.size(),
      "stage=%.*s iterations=%llu legs=%llu frontier_legs=%llu skipped=%llu blacklisted=%llu lazy_updates=%llu "
      "lazy_failures=%llu leg_failures=%llu stops_deferred=%llu stops_covered_later=%llu solves_time_capped=%llu retreats=%llu leg_checks=%llu legs_blocked=%llu captures=%llu booked_faces=%llu uninspectable=%zu "
      "infra_truncated=%llu finish=\"%s\"",
      static_cast<int>(toString(stage_).size()), toString(stage_).data(), static_cast<unsigned long long>(counters_.iterations),
      static_cast<unsigned long long>(counters_.legs), static_cast<unsigned long long>(counters_.frontier_legs),
      static_cast<unsigned long long>(counters_.viewpoints_skipped), static_cast<unsigned long long>(counters_.blacklisted),
      static_cast<unsigned long long>(counters_.lazy_updates), static_cast<unsigned long long>(counters_.lazy_leg_failures),
      static_cast<unsigned long long>(counters_.leg_plan_failures), static_cast<unsigned long long>(counters_.stops_deferred),
      static_cast<unsigned long long>(counters_.stops_covered_later), static_cast<unsigned long long>(counters_.solves_time_capped), static_cast<unsigned long long>(counters_.retreats), static_cast<unsigned long long>(counters_.leg_checks),
      static_cast<unsigned long long>(counters_.legs_blocked), static_cast<unsigned long long>(counters_.captures), static_cast<unsigned long long>(book_.counters().faces_inspected),
      uninspectable_.size(), static_cast<unsigned long long>(counters_.infrastructure_truncated), finish_reason_.c_str());
  return n < 0 ? 0 : std::min(static_cast<std::size_t>(n), out.size() - 1);
}

}  // namespace gatsbi::mission
