#pragma once
// The mission planner's settings from the typed configuration. Header-only (reads plain structs).
// work_units_per_ms converts the configuration's millisecond budgets into the work units the
// planner counts (the same figure the scheduler uses for anytime tasks in lockstep);
// gtsp_units_per_work_unit is how many of the GTSP solvers' finer units make one of those.
#include <algorithm>
#include <cstdint>

#include "core/config/params.hpp"
#include "core/inspect/params_adapter.hpp"
#include "core/mission/planner.hpp"

namespace gatsbi::mission {

inline PlannerSettings plannerSettingsFromParams(const config::Params& p, std::uint64_t work_units_per_ms,
                                                 std::uint64_t gtsp_units_per_work_unit = 1) {
  PlannerSettings s;
  s.mode = p.mission.planner == config::MissionPlanner::kFrontier ? PlannerMode::kFrontier : PlannerMode::kGatsbi;
  s.candidates = inspect::candidateConfigFromParams(p);
  // Viewpoints keep the clearance the paths keep (vehicle radius + safety margin, the CONTRACT's
  // "collision-free position"): hovering up to the capture tolerance off one eats into the
  // safety margin as a path's tracking error does (a leg that starts that close escapes first).
  // They still inspect what they were planned for from anywhere inside the tolerance, the heading
  // off by up to the yaw tolerance.
  s.candidates.margin_position_m = p.mission.capture_tolerance_m;
  s.candidates.margin_fov_rad += p.mission.capture_yaw_tolerance_deg * (3.14159265358979323846 / 180.0);
  // Their clearance is a millimetre more than the leg checker's: it pads the vehicle's radii by
  // kNumericPadM, so a viewpoint the map found free by less than that (a polar sample 0.8 mm beyond
  // the clearance above the ground) was a goal in collision for every leg planned to it
  // (truss_bridge with the margins at their least: 230 legs), and one right at the checker's
  // radius falls either way by rounding.
  constexpr double kBeyondCheckerM = 2.0 * motion::CollisionChecker::kNumericPadM;
  s.candidates.clearance_m += kBeyondCheckerM;
  s.candidates.reach_clearance_m += kBeyondCheckerM;
  s.candidates.horizon_m = p.planner.horizon_m;
  s.candidates.max_voxels = p.planner.max_voxels;
  s.candidates.observe_per_voxel = static_cast<std::int32_t>(p.planner.observe_per_voxel);
  s.candidates.observe_max_voxels = static_cast<std::int32_t>(p.planner.observe_max_voxels);
  s.candidates.observe_max_elevation_rad = p.planner.observe_max_elevation_deg * (3.14159265358979323846 / 180.0);
  s.candidates.ground_z_m = p.map.ground_height_m;
  s.candidates.ground_layer_occupied = true;
  s.book = inspect::bookConfigFromParams(p);
  s.max_gtsp_vertices = static_cast<std::int32_t>(p.planner.max_gtsp_vertices);
  s.crowded_shots_per_voxel = static_cast<std::int32_t>(p.planner.crowded_shots_per_voxel);
  s.stop_cost_m = p.planner.stop_cost_s * p.vehicle.max_speed_m_s;
  s.warm_start = p.planner.warm_start;
  s.leg_check_period_s = p.planner.leg_check_period_s;
  s.solver.seed = p.planner.seed;
  s.legs.rrt.seed = p.planner.seed;
  s.legs.rrt.max_nodes = 20'000;
  s.legs.rrt.max_path_points = kMaxLegPoints;
  s.checker.vehicle.radius_m = p.vehicle.radius_m;
  s.checker.vehicle.margin_m = p.vehicle.safety_margin_m;
  s.checker.vehicle.reach_margin_m = p.vehicle.reach_margin_m;
  s.lazy.dd_ratio = p.planner.dd;
  s.replan_period_s = p.planner.replan_period_s;
  s.gtsp_units_per_work_unit = gtsp_units_per_work_unit;
  s.gtsp_work_units = static_cast<std::uint64_t>(p.planner.gtsp_budget_ms) * work_units_per_ms * gtsp_units_per_work_unit;
  s.gtsp_time_us = static_cast<exec::TimeUs>(p.planner.gtsp_budget_ms) * 1000;
  // RRT* counts an iteration (a nearest-neighbour query, a steer, collision checks: ~10 us) as
  // one unit, so its millisecond budget converts at 1/100 of the solvers' rate.
  // A search from the goal, when the one from the start finds nothing, comes on top of the
  // query's budget: the search from the start keeps all of rrt_budget_ms.
  const double reverse = std::max(p.planner.rrt_reverse_ratio, 0.0);
  const auto forward_units = static_cast<std::uint64_t>(p.planner.rrt_budget_ms) * (work_units_per_ms / 100);
  s.leg_work_units = static_cast<std::uint64_t>(static_cast<double>(forward_units) * (1.0 + reverse));
  s.legs.leg_work_cap = s.leg_work_units;
  s.legs.reverse_search_fraction = reverse / (1.0 + reverse);
  s.lazy_work_units = 4 * s.leg_work_units;
  s.lazy.resolve_work_units = s.gtsp_work_units / 10;
  s.geofence_radius_m = p.mission.geofence_radius_m;
  s.geofence_max_altitude_m = p.mission.geofence_max_altitude_m;
  s.ground_z_m = p.map.ground_height_m;
  s.max_duration_s = p.mission.max_duration_s;
  return s;
}

}  // namespace gatsbi::mission
