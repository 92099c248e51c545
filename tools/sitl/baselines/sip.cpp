// The SIP-style baseline (after Bircher et al., "Structural inspection path planning via iterative
// viewpoint resampling with application to aerial robotics", ICRA 2015, as issue #7 reduces it):
// one viewpoint per infrastructure triangle, a TSP tour, legs planned against the mesh only.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "core/gtsp/solver.hpp"
#include "tools/sitl/baselines/detail.hpp"

namespace gatsbi::sitl::baselines {

BaselinePlan planSipRoute(const Scene& scene, const VoxelGrid& truth, const BaselineOptions& o) {
  using detail::failed;
  using detail::toMotion;
  using detail::toPoint;
  if (std::string why = detail::checkOptions(o); !why.empty()) return failed(BaselineStatus::kInvalidOptions, why);
  if (scene.world.triangles().empty()) return failed(BaselineStatus::kEmptyWorld, "the world has no triangle");
  if (scene.world.countTagged(SurfaceTag::kInfrastructure) == 0)
    return failed(BaselineStatus::kNoInfrastructure, "the world has no infrastructure triangle");
  const double clearance = o.clearanceM();

  // What SIP knows: the infrastructure voxels and the ground height (it stays above it). The grid
  // spans the take-off point too.
  const Vec3 takeoff = takeoffPoint(scene, o);
  const auto pgrid = detail::planningGrid(scene, truth, takeoff, clearance);
  if (!pgrid) return failed(BaselineStatus::kPlannerSetupFailed, "planning grid: " + pgrid.error());
  const double headroom = detail::freeHeadroomM(scene.world, *pgrid, o.view.max_m + 2.0 * clearance + 2.0 * truth.resolution_m());
  const motion::VoxelGrid mesh_grid = detail::motionGridOf(*pgrid, true, headroom);
  motion::CheckerConfig cc;
  cc.vehicle = {o.vehicle_radius_m, o.safety_margin_m};
  const std::int64_t cells = static_cast<std::int64_t>(mesh_grid.nx()) * mesh_grid.ny() * mesh_grid.nz();
  cc.max_cells = std::max<std::int64_t>(4'000'000, cells * 2);
  motion::CollisionChecker mesh_checker(cc);
  motion::Aabb bounds = detail::regionBox(*pgrid, headroom);
  // The ground plane occupies its voxel layer: keep the clearance above that layer's top.
  const double ground_top = (std::floor(scene.ground_z_m / truth.resolution_m()) + 1.0) * truth.resolution_m();
  bounds.min_m.z = std::max(bounds.min_m.z, ground_top + clearance);
  if (const auto s = mesh_checker.prepare(mesh_grid, bounds); s != motion::CheckerStatus::kOk)
    return failed(BaselineStatus::kPlannerSetupFailed, std::string("mesh collision checker: ") + motion::toString(s));
  // The full truth only judges the result (unsafe legs, collisions).
  const motion::VoxelGrid truth_grid = detail::motionGridOf(*pgrid, false, headroom);
  motion::CollisionChecker truth_checker(cc);
  if (const auto s = truth_checker.prepare(truth_grid, detail::regionBox(*pgrid, headroom)); s != motion::CheckerStatus::kOk)
    return failed(BaselineStatus::kPlannerSetupFailed, std::string("truth collision checker: ") + motion::toString(s));
  if (!mesh_checker.pointFree(toMotion(takeoff)))
    return failed(BaselineStatus::kTakeoffBlocked, std::string("take-off point is not free: ") +
                                                       motion::toString(mesh_checker.classify(toMotion(takeoff))));

  BaselinePlan plan;
  BaselineReport& rep = plan.report;
  // One viewpoint per infrastructure triangle, in the middle of the distance band, looking at the
  // centroid: on the front normal through the centroid (incidence 0) when SIP's planner can stand
  // there; else (kAdmissible) the first usable point in the incidence cone around the front
  // normal, then around the back normal, from which the centroid is in view.
  const double standoff = 0.5 * (o.view.min_m + o.view.max_m);
  const bool admissible = o.sip_viewpoints == SipViewpoints::kAdmissible;
  const detail::MeshInside mesh_inside(*pgrid, scene.ground_z_m);
  enum class Reject : std::uint8_t { kNone, kInsideOrBelow, kNoClearance };
  const auto check = [&](const Vec3& p) {
    if (truth.state(truth.keyOf(p)) == VoxelState::kInfrastructure || mesh_inside.inside(p) ||
        p.z() < scene.ground_z_m)
      return Reject::kInsideOrBelow;
    if (!mesh_checker.pointFree(toMotion(p))) return Reject::kNoClearance;
    return Reject::kNone;
  };
  std::vector<Vec3> positions, aims;
  const std::span<const Triangle> tris = scene.world.triangles();
  for (std::size_t ti = 0; ti < tris.size(); ++ti) {
    const Triangle& t = tris[ti];
    if (t.tag != SurfaceTag::kInfrastructure) continue;
    const Vec3 n = t.normal();
    if (!(n.squaredNorm() > 0.5)) {
      ++rep.skipped_degenerate;
      continue;
    }
    const Vec3 c = (t.a_enu_m + t.b_enu_m + t.c_enu_m) / 3.0;
    const Vec3 front = c + standoff * n;
    const Reject front_reject = check(front);
    std::optional<Vec3> chosen;
    if (front_reject == Reject::kNone) chosen = front;
    for (int side = 0; admissible && !chosen && side < 2; ++side) {
      const std::vector<Vec3> dirs = detail::coneDirections(side == 0 ? n : Vec3(-n), o.view.cone_rad);
      for (std::size_t d = side == 0 ? 1 : 0; d < dirs.size(); ++d) {  // the front normal is tried
        const Vec3 p = c + standoff * dirs[d];
        if (check(p) == Reject::kNone && detail::centroidInView(scene.world, ti, c, p)) {
          chosen = p;
          ++(d == 0 ? rep.sip_back_normal : rep.sip_tilted);
          break;
        }
      }
    }
    if (!chosen) {
      ++(front_reject == Reject::kInsideOrBelow ? rep.skipped_inside_or_below : rep.skipped_no_clearance);
      continue;
    }
    positions.push_back(*chosen);
    aims.push_back(c);
  }
  rep.skipped_viewpoints = rep.skipped_degenerate + rep.skipped_inside_or_below + rep.skipped_no_clearance;
  rep.viewpoints = positions.size();
  const auto refuse = [&](BaselineStatus s, const std::string& why) {
    BaselinePlan f = failed(s, why);
    f.report = rep;
    return f;
  };
  if (positions.empty())
    return refuse(BaselineStatus::kNothingInspectable,
                  "every SIP viewpoint was skipped (" + std::to_string(rep.skipped_inside_or_below) +
                      " inside the mesh or below the ground, " + std::to_string(rep.skipped_no_clearance) +
                      " without clearance, " + std::to_string(rep.skipped_degenerate) + " degenerate)");
  if (static_cast<std::int64_t>(positions.size()) > o.sip_max_viewpoints)
    return refuse(BaselineStatus::kTooLarge, std::to_string(positions.size()) + " SIP viewpoints exceed sip_max_viewpoints " +
                                                 std::to_string(o.sip_max_viewpoints));

  // TSP: singleton clusters and a start vertex at the take-off point.
  gtsp::SolverConfig cfg;
  cfg.capacity = {static_cast<std::int32_t>(positions.size()) + 1, static_cast<std::int32_t>(positions.size()) + 1, 0};
  cfg.seed = o.seed;
  gtsp::Instance inst(cfg.capacity);
  for (std::size_t i = 0; i < positions.size(); ++i) inst.addVertex(static_cast<gtsp::ClusterId>(i), toPoint(positions[i]));
  inst.addStartVertex(toPoint(takeoff));
  positions.push_back(takeoff);
  aims.push_back(takeoff);
  rep.gtsp_vertices = static_cast<std::size_t>(inst.vertexCount());
  rep.gtsp_clusters = static_cast<std::size_t>(inst.clusterCount());
  gtsp::Solver solver(cfg);
  if (const auto s = solver.load(inst); s != gtsp::Status::kOk)
    return failed(BaselineStatus::kSolverFailed, std::string("TSP load: ") + gtsp::toString(s));
  exec::Budget b = exec::Budget::work(o.gtsp_work_units);
  const auto r = solver.solve(b);
  rep.gtsp_work_used += r.work_used;
  if (!solver.hasTour()) return failed(BaselineStatus::kSolverFailed, std::string("TSP: ") + gtsp::toString(r.status));
  rep.first_tour_m = solver.bestCost();

  // SIP's own map (the mesh) may hold a way where the RRT* runs short of budget.
  const detail::Reachability reach(mesh_checker, takeoff, 0.5 * truth.resolution_m());
  detail::LegPlanning legs(mesh_checker, o, positions, &reach);
  const std::vector<gtsp::VertexId> tour = detail::lazyRefine(inst, solver, legs, o, rep);
  detail::assembleRoute(tour, aims, legs, o, plan);
  const BaselineReport& lc = legs.counters();
  rep.legs_planned = lc.legs_planned, rep.legs_direct = lc.legs_direct, rep.legs_failed = lc.legs_failed;
  rep.legs_fallback = lc.legs_fallback;
  rep.motion_work_used = lc.motion_work_used;

  const std::vector<VoxelFace> faces = truth.exposedFaces();
  const std::vector<FaceInspectability> insp =
      computeInspectable(truth, faces, {.view = o.view, .clearance_m = clearance});
  detail::finishPlan(truth, *pgrid, faces, insp, truth_checker, o, true, plan);
  plan.status = BaselineStatus::kOk;
  return plan;
}

}  // namespace gatsbi::sitl::baselines
