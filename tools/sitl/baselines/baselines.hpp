#pragma once
// The two SITL baselines of issue #7, planned before take-off as a whole mission::Route:
//
//  - planOracleRoute: knows the ground truth. Candidate camera positions in the viewing cone and
//    distance band of every inspectable exposed infrastructure face (the sampling pattern of
//    computeInspectable(), whose witnesses are always candidates), kept when collision-free with
//    clearance and when the CONTRACT's rule holds for their face with the camera aimed at it. A
//    candidate covers every inspectable voxel it inspects (the rule over all nearby faces, camera
//    aimed at its face or at the middle of what it sees). Covering GTSP (one cluster per
//    inspectable voxel, one vertex per candidate covering all the voxels it inspects, a start
//    vertex at the take-off point), warm-started with a greedy set cover ordered by a TSP, then
//    connections planned with RRT* + shortening against the full truth grid, with lazy edge
//    updates (DD) and a re-solve.
//  - planSipRoute: after Bircher et al.'s structural inspection planner: one viewpoint per
//    infrastructure triangle at the middle of the band from its centroid, camera aimed at the
//    centroid: on its normal, or (SipViewpoints::kAdmissible) inside the incidence cone on either
//    side of the triangle when the normal point is unusable; a TSP tour over all of them (capacity
//    = viewpoints + 1), connections planned against the infrastructure voxels only (obstacles
//    unknown to it), so its legs may cross obstacles: counted.
//
// Determinism: seeded generators and work budgets only (no clock is read); the same inputs give
// the same Route bit for bit. Errors are values (BaselineStatus), never exceptions.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/inspect/camera.hpp"
#include "core/mission/route.hpp"
#include "tools/sitl/world/scenes.hpp"
#include "tools/sitl/world/voxels.hpp"
#include "tools/sitl/world/world.hpp"

namespace gatsbi::sitl::baselines {

enum class BaselineStatus : std::uint8_t {
  kOk = 0,
  kInvalidOptions,      // non-finite or out-of-range options (band, clearance, budgets, capacity)
  kEmptyWorld,          // the world has no triangle
  kNoInfrastructure,    // no infrastructure triangle (SIP), voxel or exposed face (oracle)
  kNothingInspectable,  // oracle: no inspectable voxel; SIP: every viewpoint was skipped
  kTakeoffBlocked,      // the take-off point is not a free vehicle position for the planner
  kPlannerSetupFailed,  // the collision checker could not take its snapshot (see detail)
  kTooLarge,            // more candidates than max_gtsp_vertices (oracle), viewpoints than sip_max_viewpoints (SIP)
  kSolverFailed,        // the GTSP instance or solver failed (see detail)
};
const char* toString(BaselineStatus s);

// How the oracle orders its viewpoints (the default gave the shorter flown route on every built-in
// scene, see README.md).
enum class OracleSolve : std::uint8_t {
  kCovering = 0,  // covering GTSP over the candidate pool, warm-started with kSetCoverTsp's tour
  kSetCoverTsp,   // greedy set cover of the inspectable voxels, then a TSP over the chosen set
};

// Where SIP puts a triangle's viewpoint (always at the middle of the distance band, camera aimed at
// the centroid).
enum class SipViewpoints : std::uint8_t {
  // On the front normal (the winding's side) only; a triangle whose point is unusable is skipped.
  kNormal = 0,
  // The front normal first; when that point is unusable, directions inside the incidence cone
  // around the front normal, then the same on the back side (a mesh's winding need not face the
  // outside: meshFlat's faces all face into its rooms). A point off the front normal is taken only
  // when the triangle is in view from it (the segment to the centroid meets no other
  // infrastructure triangle), which keeps viewpoints out of the inside of closed solids.
  kAdmissible,
};

// A gimbal camera that can look from straight down to straight up.
inline inspect::CameraModel gimbalCamera() {
  inspect::CameraModel c;
  c.mount = inspect::Mount::kGimbal;
  c.pitch_min_rad = -1.5707963267948966;
  c.pitch_max_rad = 1.5707963267948966;
  return c;
}

struct BaselineOptions {
  ViewParams view;                 // the CONTRACT's rule (band, cone, half FOV)
  double vehicle_radius_m = 0.6;   // vehicle.radius_m
  double safety_margin_m = 0.5;    // vehicle.safety_margin_m; clearance = radius + margin
  double takeoff_altitude_m = 3.0; // take-off point = scene.home_enu_m + (0, 0, this) ...
  std::optional<Vec3> takeoff_enu_m;  // ... unless given here
  inspect::CameraModel camera = gimbalCamera();
  std::uint64_t seed = 1;

  // GTSP: work units (edge-cost evaluations) of the first solve and of each lazy re-solve. The
  // baselines plan once, before take-off, so they get a near-converged solve (30 M, ~0.1 s):
  // arch_bridge's oracle tour is 587.3 m at 3 M, 565.0 m at 30 M, 559.2 m at 100 M.
  std::uint64_t gtsp_work_units = 30'000'000;
  std::uint64_t resolve_work_units = 300'000;
  std::int32_t max_gtsp_vertices = 2500;  // oracle: candidate pool cap
  // Legs: RRT* + shortening work units per connection (a free straight line costs ~1).
  std::uint64_t leg_work_units = 20'000;
  // Lazy edge evaluation: every leg of the tour is planned; legs longer than dd_ratio x Euclidean
  // (1: all of them; the paper's DD is 1.25) get their planned cost and the tour is re-solved, at
  // most lazy_rounds times; the tour with the shortest planned length is flown. 0 rounds: plan the
  // first tour as it is.
  std::int32_t lazy_rounds = 6;
  double dd_ratio = 1.0;

  // Oracle candidates per face: computeInspectable()'s pattern (distances min..max every
  // distance_step_m, the normal and cone_rings rings of q * ring_azimuths directions), then one
  // candidate per dedupe_cell_m cell (first come; the computeInspectable witnesses come first).
  double distance_step_m = 0.5;
  std::int32_t cone_rings = 2;
  std::int32_t ring_azimuths = 6;
  double dedupe_cell_m = 0.5;
  OracleSolve oracle_solve = OracleSolve::kCovering;

  // SIP: where a triangle's viewpoint may be (see SipViewpoints) and the most viewpoints its TSP
  // takes. The TSP's capacity is the number of viewpoints + 1 (the start); the solver and the
  // instance each keep a dense n x n matrix of 8-byte costs, 2 x 8 B x n^2: 1 GiB at 8192.
  SipViewpoints sip_viewpoints = SipViewpoints::kAdmissible;
  std::int32_t sip_max_viewpoints = 8192;

  double clearanceM() const { return vehicle_radius_m + safety_margin_m; }
};

struct BaselineReport {
  // Problem.
  std::size_t exposed_faces = 0;
  std::size_t inspectable_voxels = 0;    // computeInspectable() with the vehicle clearance
  std::size_t unreachable_voxels = 0;    // oracle: inspectable voxels no reachable candidate inspects
                                         // (seen only from pockets closed to the vehicle)
  std::size_t viewpoints = 0;            // oracle: candidates after filtering and de-duplication;
                                         // SIP: viewpoints kept (one per kept triangle)
  std::size_t skipped_viewpoints = 0;    // SIP: triangles without a usable viewpoint (all reasons)
  std::size_t skipped_inside_or_below = 0;  // SIP: in an infrastructure voxel, inside the mesh or below the ground
  std::size_t skipped_no_clearance = 0;     // SIP: too close to the mesh (or outside the bounds)
  std::size_t skipped_degenerate = 0;       // SIP: triangle without a normal
  std::size_t sip_back_normal = 0;          // SIP (kAdmissible): kept viewpoints on the back normal
  std::size_t sip_tilted = 0;               //   and inside the cone off either normal (the rest: front normal)
  std::size_t gtsp_vertices = 0;         // including the start
  std::size_t gtsp_clusters = 0;         // including the start's
  std::size_t set_cover_size = 0;        // oracle: greedy set cover size
  // Tours (Euclidean GTSP costs).
  double set_cover_tour_m = 0.0;         // oracle: TSP over the greedy set cover
  double first_tour_m = 0.0;             // the tour of the first solve
  double final_tour_m = 0.0;             // planned length of the tour chosen after the lazy rounds
  std::uint64_t gtsp_work_used = 0;
  // Legs.
  std::size_t stops = 0;                 // capture stops in the route
  std::size_t skipped_stops = 0;         // tour vertices dropped because no path reached them
  std::size_t legs = 0;                  // route legs (stops + the way back)
  std::size_t legs_planned = 0;          // point-to-point plans made
  std::size_t legs_direct = 0;           // of which the straight line was free
  std::size_t legs_fallback = 0;         // of which the RRT* found none in its budget and the
                                         // reachability lattice gave one (then shortened)
  std::size_t legs_failed = 0;           // of which no path was found at all
  std::size_t lazy_updates = 0;          // edges whose cost became the planned length (or infinite)
  std::size_t lazy_rounds = 0;           // re-solves
  std::uint64_t motion_work_used = 0;
  double length_m = 0.0;                 // flown route length (Route::lengthM())
  // SIP: legs whose polyline passes through a truth obstacle voxel (the centre line), and legs
  // that are not free for the vehicle (clearance) against the full truth grid.
  std::size_t collisions = 0;
  std::size_t unsafe_legs = 0;
  // Expected inspection: the rule at every capture stop over all exposed faces.
  std::size_t expected_faces = 0;
  std::size_t expected_inspected_voxels = 0;
  std::size_t expected_inspectable_voxels = 0;  // of those, inspectable ones
};

struct BaselinePlan {
  BaselineStatus status = BaselineStatus::kInvalidOptions;
  std::string detail;  // one line when status != kOk
  mission::Route route;
  std::vector<Vec3> aim_points_enu_m;      // per leg: what the camera looks at (take-off point for the last)
  std::vector<VoxelFace> expected_faces;   // sorted by voxel, then face
  std::vector<VoxelKey> expected_voxels;   // sorted
  BaselineReport report;
  bool ok() const { return status == BaselineStatus::kOk; }
};

// options.takeoff_enu_m, else scene.home_enu_m raised by options.takeoff_altitude_m.
Vec3 takeoffPoint(const Scene& scene, const BaselineOptions& options);

// `truth` is the ground truth grid of scene.world (VoxelGrid::build); the oracle uses only it and
// the take-off point, SIP the world's infrastructure triangles, the ground height and (to count
// collisions) the truth grid.
BaselinePlan planOracleRoute(const Scene& scene, const VoxelGrid& truth, const BaselineOptions& options = {});
BaselinePlan planSipRoute(const Scene& scene, const VoxelGrid& truth, const BaselineOptions& options = {});

// Helpers (public for tests and tools).
// True when the straight segment a -> b passes through a voxel of state `s` (voxel walk).
bool segmentTouchesState(const VoxelGrid& grid, const Vec3& a_enu_m, const Vec3& b_enu_m, VoxelState s);
// Faces the route's capture stops inspect under the rule (camera axis from each stop's yaw and pitch).
std::vector<VoxelFace> expectedFaces(const VoxelGrid& truth, const mission::Route& route, const ViewParams& view);

}  // namespace gatsbi::sitl::baselines
