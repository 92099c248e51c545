// The oracle baseline: ground-truth candidates, covering GTSP, RRT* legs on the truth grid.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <queue>
#include <unordered_map>
#include <unordered_set>

#include "core/gtsp/cover_solver.hpp"
#include "core/gtsp/solver.hpp"
#include "tools/sitl/baselines/detail.hpp"

namespace gatsbi::sitl::baselines {
namespace {

using detail::toMotion;
using detail::toPoint;

struct Candidate {
  Vec3 p = Vec3::Zero();
  Vec3 aim = Vec3::Zero();            // what the camera looks at
  std::vector<std::int32_t> clusters;  // inspectable voxels it inspects (sorted)
};

// Sample directions of a face's cone in its frame (normal first), computeInspectable's pattern.
struct ConeDir {
  double n, t1, t2;
};
std::vector<ConeDir> coneDirections(const BaselineOptions& o) {
  std::vector<ConeDir> dirs{{1.0, 0.0, 0.0}};
  for (int q = 1; q <= o.cone_rings; ++q) {
    const double theta = o.view.cone_rad * 0.999 * q / o.cone_rings;
    const int m = std::max(1, q * o.ring_azimuths);
    for (int s = 0; s < m; ++s) {
      const double phi = 2.0 * std::numbers::pi * s / m;
      dirs.push_back({std::cos(theta), std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi)});
    }
  }
  return dirs;
}

std::vector<double> bandDistances(const BaselineOptions& o) {
  std::vector<double> out;
  const double lo = o.view.min_m + 1e-3, hi = o.view.max_m - 1e-3;
  for (int s = 0;; ++s) {
    const double d = lo + s * o.distance_step_m;
    if (d >= hi) {
      out.push_back(hi);
      break;
    }
    out.push_back(d);
  }
  return out;
}

std::uint64_t cellKey(const Vec3& p, double cell) {
  const auto q = [&](double x) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x / cell)) + (1 << 20)) & 0x1fffff; };
  return (q(p.x()) << 42) | (q(p.y()) << 21) | q(p.z());
}

// Exposed faces bucketed on a coarse grid, for "faces near a point" queries.
class FaceIndex {
 public:
  FaceIndex(const VoxelGrid& grid, const std::vector<VoxelFace>& faces, double bucket_m) : bucket_m_(bucket_m) {
    for (std::size_t i = 0; i < faces.size(); ++i) {
      const Vec3 c = grid.faceCentre(faces[i]);
      centres_.push_back(c);
      buckets_[key(bucketOf(c))].push_back(static_cast<std::uint32_t>(i));
    }
  }
  template <class F>
  void near(const Vec3& p, double radius_m, F&& f) const {
    const auto lo = bucketOf(p - Vec3::Constant(radius_m)), hi = bucketOf(p + Vec3::Constant(radius_m));
    const double r2 = radius_m * radius_m;
    for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
          auto it = buckets_.find(key({i, j, k}));
          if (it == buckets_.end()) continue;
          for (std::uint32_t fi : it->second)
            if ((centres_[fi] - p).squaredNorm() <= r2) f(fi);
        }
  }
  const Vec3& centre(std::size_t fi) const { return centres_[fi]; }

 private:
  std::array<std::int64_t, 3> bucketOf(const Vec3& p) const {
    return {static_cast<std::int64_t>(std::floor(p.x() / bucket_m_)), static_cast<std::int64_t>(std::floor(p.y() / bucket_m_)),
            static_cast<std::int64_t>(std::floor(p.z() / bucket_m_))};
  }
  static std::uint64_t key(const std::array<std::int64_t, 3>& b) {
    const auto q = [](std::int64_t x) { return static_cast<std::uint64_t>(x + (1 << 20)) & 0x1fffff; };
    return (q(b[0]) << 42) | (q(b[1]) << 21) | q(b[2]);
  }
  double bucket_m_;
  std::vector<Vec3> centres_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> buckets_;
};

// Greedy set cover: repeatedly the candidate covering most uncovered clusters (lowest index on ties).
std::vector<std::int32_t> greedySetCover(const std::vector<Candidate>& cands, std::int32_t clusters) {
  std::vector<std::uint8_t> covered(static_cast<std::size_t>(clusters), 0);
  std::int32_t left = clusters;
  // Lazy greedy: (gain, -index) max-heap with stale gains re-evaluated on pop.
  std::priority_queue<std::pair<std::int64_t, std::int64_t>> heap;
  for (std::size_t i = 0; i < cands.size(); ++i)
    heap.push({static_cast<std::int64_t>(cands[i].clusters.size()), -static_cast<std::int64_t>(i)});
  std::vector<std::int32_t> chosen;
  while (left > 0 && !heap.empty()) {
    const auto [gain, neg] = heap.top();
    heap.pop();
    const auto i = static_cast<std::size_t>(-neg);
    std::int64_t now = 0;
    for (std::int32_t c : cands[i].clusters) now += covered[static_cast<std::size_t>(c)] == 0 ? 1 : 0;
    if (now == 0) continue;
    if (now < gain) {
      heap.push({now, neg});
      continue;
    }
    chosen.push_back(static_cast<std::int32_t>(i));
    for (std::int32_t c : cands[i].clusters)
      if (covered[static_cast<std::size_t>(c)] == 0) {
        covered[static_cast<std::size_t>(c)] = 1;
        --left;
      }
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

}  // namespace

BaselinePlan planOracleRoute(const Scene& scene, const VoxelGrid& truth, const BaselineOptions& o) {
  using detail::failed;
  if (std::string why = detail::checkOptions(o); !why.empty()) return failed(BaselineStatus::kInvalidOptions, why);
  if (scene.world.triangles().empty()) return failed(BaselineStatus::kEmptyWorld, "the world has no triangle");
  if (truth.infrastructureVoxels().empty())
    return failed(BaselineStatus::kNoInfrastructure, "the truth grid has no infrastructure voxel");
  const std::vector<VoxelFace> faces = truth.exposedFaces();
  if (faces.empty()) return failed(BaselineStatus::kNoInfrastructure, "no exposed infrastructure face");
  const double clearance = o.clearanceM();
  const std::vector<FaceInspectability> insp =
      computeInspectable(truth, faces, {.view = o.view, .clearance_m = clearance});

  // One cluster per inspectable voxel (faces are sorted by voxel).
  std::vector<std::int32_t> face_cluster(faces.size(), -1);
  std::int32_t clusters = 0;
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i;
    bool any = false;
    for (; j < faces.size() && faces[j].voxel == faces[i].voxel; ++j) any = any || insp[j].inspectable;
    if (any) {
      for (std::size_t q = i; q < j; ++q) face_cluster[q] = clusters;
      ++clusters;
    }
    i = j;
  }
  if (clusters == 0) return failed(BaselineStatus::kNothingInspectable, "no inspectable infrastructure voxel");

  // Planning snapshot of the whole truth (obstacles included), over a region holding the take-off.
  const Vec3 takeoff = takeoffPoint(scene, o);
  const auto pgrid = detail::planningGrid(scene, truth, takeoff, clearance);
  if (!pgrid) return failed(BaselineStatus::kPlannerSetupFailed, "planning grid: " + pgrid.error());
  const double headroom = detail::freeHeadroomM(scene.world, *pgrid, o.view.max_m + 2.0 * clearance + 2.0 * truth.resolution_m());
  const motion::VoxelGrid mgrid = detail::motionGridOf(*pgrid, false, headroom);
  motion::CheckerConfig cc;
  cc.vehicle = {o.vehicle_radius_m, o.safety_margin_m};
  cc.max_cells = std::max<std::int64_t>(4'000'000, static_cast<std::int64_t>(mgrid.nx()) * mgrid.ny() * mgrid.nz() * 2);
  motion::CollisionChecker checker(cc);
  if (const auto s = checker.prepare(mgrid, detail::regionBox(*pgrid, headroom)); s != motion::CheckerStatus::kOk)
    return failed(BaselineStatus::kPlannerSetupFailed, std::string("collision checker: ") + motion::toString(s));
  if (!checker.pointFree(toMotion(takeoff)))
    return failed(BaselineStatus::kTakeoffBlocked,
                  std::string("take-off point is not free: ") + motion::toString(checker.classify(toMotion(takeoff))));

  // Only what the vehicle can get to from the take-off point (closed pockets are not).
  const detail::Reachability reach(checker, takeoff, 0.5 * truth.resolution_m());

  // Candidates: the witnesses first, then every face's cone samples; one per dedupe cell.
  const std::vector<ConeDir> dirs = coneDirections(o);
  const std::vector<double> dists = bandDistances(o);
  std::vector<Candidate> cands;
  std::unordered_set<std::uint64_t> cells;
  const auto consider = [&](const Vec3& p, const VoxelFace& f, const Vec3& c) {
    if (o.dedupe_cell_m > 0 && cells.count(cellKey(p, o.dedupe_cell_m)) != 0) return;
    if (!truth.positionFree(p, clearance) || !checker.pointFree(toMotion(p))) return;
    const detail::Aim aim = detail::aimAt(o.camera, p, c);
    if (!faceInspectedBy(truth, f, p, aim.axis, o.view)) return;
    if (!reach.reachable(p)) return;
    if (o.dedupe_cell_m > 0) cells.insert(cellKey(p, o.dedupe_cell_m));
    cands.push_back({p, c, {}});
  };
  for (std::size_t fi = 0; fi < faces.size(); ++fi)
    if (insp[fi].inspectable) consider(insp[fi].witness_enu_m, faces[fi], truth.faceCentre(faces[fi]));
  for (std::size_t fi = 0; fi < faces.size(); ++fi) {
    if (face_cluster[fi] < 0) continue;
    const VoxelFace& f = faces[fi];
    const Vec3 n = faceNormal(f.dir);
    const int axis = static_cast<int>(f.dir) / 2;
    Vec3 t1 = Vec3::Zero(), t2 = Vec3::Zero();
    t1[(axis + 1) % 3] = 1.0;
    t2[(axis + 2) % 3] = 1.0;
    const Vec3 c = truth.faceCentre(f);
    for (double d : dists)
      for (const ConeDir& u : dirs) consider(c + d * (u.n * n + u.t1 * t1 + u.t2 * t2), f, c);
  }

  // What each candidate inspects: the rule over the faces near it, the camera aimed at its own
  // face or, when that sees more and still its own face, at the middle of what is in its cone.
  const FaceIndex index(truth, faces, std::max(truth.resolution_m(), 0.5 * o.view.max_m));
  const double cos_cone = std::cos(std::min(o.view.cone_rad + 1e-6, std::numbers::pi));
  const double cos_fov = std::cos(o.view.half_fov_rad);
  std::vector<std::uint32_t> near;
  for (Candidate& cand : cands) {
    near.clear();
    Vec3 sum = Vec3::Zero();
    index.near(cand.p, o.view.max_m + 1e-6, [&](std::uint32_t fi) {
      const Vec3 pc = cand.p - index.centre(fi);
      const double d = pc.norm();
      if (d < o.view.min_m - 1e-6 || d <= 0) return;
      if (faceNormal(faces[fi].dir).dot(pc) < cos_cone * d) return;
      near.push_back(fi);
      sum += index.centre(fi);
    });
    std::sort(near.begin(), near.end());
    const auto inFov = [&](const Vec3& axis, const Vec3& c) {
      const Vec3 cp = c - cand.p;
      return axis.dot(cp) >= cos_fov * cp.norm();
    };
    Vec3 axis = detail::aimAt(o.camera, cand.p, cand.aim).axis;
    if (!near.empty()) {
      const Vec3 mid = sum / static_cast<double>(near.size());
      const Vec3 alt = detail::aimAt(o.camera, cand.p, mid).axis;
      std::size_t n_seed = 0, n_mid = 0;
      for (std::uint32_t fi : near) {
        n_seed += inFov(axis, index.centre(fi)) ? 1 : 0;
        n_mid += inFov(alt, index.centre(fi)) ? 1 : 0;
      }
      if (n_mid > n_seed && inFov(alt, cand.aim)) {
        cand.aim = mid;
        axis = alt;
      }
    }
    for (std::uint32_t fi : near) {
      if (face_cluster[fi] < 0) continue;
      if (!faceInspectedBy(truth, faces[fi], cand.p, axis, o.view)) continue;
      cand.clusters.push_back(face_cluster[fi]);
    }
    std::sort(cand.clusters.begin(), cand.clusters.end());
    cand.clusters.erase(std::unique(cand.clusters.begin(), cand.clusters.end()), cand.clusters.end());
  }
  std::erase_if(cands, [](const Candidate& c) { return c.clusters.empty(); });

  // Clusters no candidate covers (seen only from pockets the vehicle cannot get into) are dropped
  // and counted.
  std::vector<std::int32_t> renumber(static_cast<std::size_t>(clusters), -1);
  for (const Candidate& c : cands)
    for (std::int32_t k : c.clusters) renumber[static_cast<std::size_t>(k)] = 0;
  std::int32_t coverable = 0;
  for (auto& r : renumber)
    if (r == 0) r = coverable++;
  for (Candidate& c : cands)
    for (auto& k : c.clusters) k = renumber[static_cast<std::size_t>(k)];
  if (coverable == 0) return failed(BaselineStatus::kNothingInspectable, "no candidate viewpoint is reachable");

  BaselinePlan plan;
  BaselineReport& rep = plan.report;
  rep.viewpoints = cands.size();
  rep.unreachable_voxels = static_cast<std::size_t>(clusters - coverable);

  // Greedy set cover, ordered by a TSP from the take-off point.
  const std::vector<std::int32_t> cover = greedySetCover(cands, coverable);
  rep.set_cover_size = cover.size();
  const std::int32_t cap = o.max_gtsp_vertices;
  if (static_cast<std::int32_t>(cover.size()) + 1 > cap)
    return failed(BaselineStatus::kTooLarge, "set cover of " + std::to_string(cover.size()) +
                                                 " viewpoints exceeds max_gtsp_vertices");
  const std::uint64_t tsp_work = o.gtsp_work_units;
  gtsp::SolverConfig tsp_cfg;
  tsp_cfg.capacity = {static_cast<std::int32_t>(cover.size()) + 1, static_cast<std::int32_t>(cover.size()) + 1, 0};
  tsp_cfg.seed = o.seed;
  gtsp::Instance tsp(tsp_cfg.capacity);
  for (std::size_t i = 0; i < cover.size(); ++i)
    tsp.addVertex(static_cast<gtsp::ClusterId>(i), toPoint(cands[static_cast<std::size_t>(cover[i])].p));
  gtsp::VertexId tsp_start = gtsp::kNoVertex;
  tsp.addStartVertex(toPoint(takeoff), &tsp_start);
  gtsp::Solver tsp_solver(tsp_cfg);
  if (const auto s = tsp_solver.load(tsp); s != gtsp::Status::kOk)
    return failed(BaselineStatus::kSolverFailed, std::string("TSP load: ") + gtsp::toString(s));
  {
    exec::Budget b = exec::Budget::work(tsp_work);
    const auto r = tsp_solver.solve(b);
    rep.gtsp_work_used += r.work_used;
    if (!tsp_solver.hasTour()) return failed(BaselineStatus::kSolverFailed, std::string("TSP: ") + gtsp::toString(r.status));
    rep.set_cover_tour_m = r.cost;
  }

  std::vector<Vec3> positions, aims;
  if (o.oracle_solve == OracleSolve::kSetCoverTsp) {
    for (std::int32_t i : cover) {
      positions.push_back(cands[static_cast<std::size_t>(i)].p);
      aims.push_back(cands[static_cast<std::size_t>(i)].aim);
    }
    positions.push_back(takeoff);
    aims.push_back(takeoff);
    rep.gtsp_vertices = positions.size();
    rep.gtsp_clusters = positions.size();
    rep.first_tour_m = tsp_solver.bestCost();
    detail::LegPlanning legs(checker, o, positions, &reach);
    const std::vector<gtsp::VertexId> tour = detail::lazyRefine(tsp, tsp_solver, legs, o, rep);
    detail::assembleRoute(tour, aims, legs, o, plan);
    const BaselineReport& lc = legs.counters();
    rep.legs_planned = lc.legs_planned, rep.legs_direct = lc.legs_direct, rep.legs_failed = lc.legs_failed;
    rep.legs_fallback = lc.legs_fallback;
    rep.motion_work_used = lc.motion_work_used;
  } else {
    // Pool: the set cover, then for every cluster its candidates by coverage size (largest first),
    // one rank at a time, while the pool has room.
    std::vector<std::vector<std::int32_t>> by_cluster(static_cast<std::size_t>(coverable));
    for (std::size_t i = 0; i < cands.size(); ++i)
      for (std::int32_t k : cands[i].clusters) by_cluster[static_cast<std::size_t>(k)].push_back(static_cast<std::int32_t>(i));
    for (auto& list : by_cluster)
      std::stable_sort(list.begin(), list.end(), [&](std::int32_t a, std::int32_t b) {
        return cands[static_cast<std::size_t>(a)].clusters.size() > cands[static_cast<std::size_t>(b)].clusters.size();
      });
    std::vector<std::uint8_t> in_pool(cands.size(), 0);
    std::size_t pool_size = 0;
    for (std::int32_t i : cover) in_pool[static_cast<std::size_t>(i)] = 1, ++pool_size;
    const std::size_t room = static_cast<std::size_t>(cap - 1);
    for (std::size_t rank = 0; pool_size < room; ++rank) {
      bool any = false;
      for (const auto& list : by_cluster) {
        if (rank >= list.size()) continue;
        any = true;
        const auto i = static_cast<std::size_t>(list[rank]);
        if (in_pool[i] == 0 && pool_size < room) in_pool[i] = 1, ++pool_size;
      }
      if (!any) break;
    }
    std::vector<std::int32_t> pool;
    std::vector<gtsp::VertexId> vertex_of(cands.size(), gtsp::kNoVertex);
    std::int64_t memberships = 0;
    for (std::size_t i = 0; i < cands.size(); ++i)
      if (in_pool[i] != 0) {
        vertex_of[i] = static_cast<gtsp::VertexId>(pool.size());
        pool.push_back(static_cast<std::int32_t>(i));
        memberships += static_cast<std::int64_t>(cands[i].clusters.size());
      }
    gtsp::SolverConfig cfg;
    cfg.capacity = {static_cast<std::int32_t>(pool.size()) + 1, coverable + 1,
                    static_cast<std::int32_t>(memberships + 1)};
    cfg.seed = o.seed;
    gtsp::Instance inst(cfg.capacity);
    inst.reset(gtsp::ClusterModel::kCovering);
    inst.setClusterCount(coverable);
    for (std::int32_t i : pool) {
      const Candidate& c = cands[static_cast<std::size_t>(i)];
      if (const auto s = inst.addCoveringVertex(c.clusters, toPoint(c.p)); s != gtsp::Status::kOk)
        return failed(BaselineStatus::kSolverFailed, std::string("covering instance: ") + gtsp::toString(s));
      positions.push_back(c.p);
      aims.push_back(c.aim);
    }
    gtsp::VertexId start = gtsp::kNoVertex;
    inst.addStartVertex(toPoint(takeoff), &start);
    positions.push_back(takeoff);
    aims.push_back(takeoff);
    rep.gtsp_vertices = static_cast<std::size_t>(inst.vertexCount());
    rep.gtsp_clusters = static_cast<std::size_t>(inst.clusterCount());
    gtsp::CoverSolver solver(cfg);
    if (const auto s = solver.load(inst); s != gtsp::Status::kOk)
      return failed(BaselineStatus::kSolverFailed, std::string("covering load: ") + gtsp::toString(s));
    // Warm start: the set-cover TSP tour in pool ids.
    std::vector<gtsp::VertexId> warm;
    for (gtsp::VertexId v : tsp_solver.bestTour())
      warm.push_back(v == tsp_start ? start : vertex_of[static_cast<std::size_t>(cover[static_cast<std::size_t>(v)])]);
    if (const auto s = solver.warmStart(warm); s != gtsp::Status::kOk)
      return failed(BaselineStatus::kSolverFailed, std::string("covering warm start: ") + gtsp::toString(s));
    exec::Budget b = exec::Budget::work(o.gtsp_work_units);
    const auto r = solver.solve(b);
    rep.gtsp_work_used += r.work_used;
    if (!solver.hasTour()) return failed(BaselineStatus::kSolverFailed, std::string("covering: ") + gtsp::toString(r.status));
    rep.first_tour_m = solver.bestCost();
    detail::LegPlanning legs(checker, o, positions, &reach);
    // The set-cover tour competes too: the shorter planned route wins.
    const std::vector<gtsp::VertexId> tour = detail::lazyRefine(inst, solver, legs, o, rep, warm);
    detail::assembleRoute(tour, aims, legs, o, plan);
    const BaselineReport& lc = legs.counters();
    rep.legs_planned = lc.legs_planned, rep.legs_direct = lc.legs_direct, rep.legs_failed = lc.legs_failed;
    rep.legs_fallback = lc.legs_fallback;
    rep.motion_work_used = lc.motion_work_used;
  }
  detail::finishPlan(truth, *pgrid, faces, insp, checker, o, true, plan);
  plan.status = BaselineStatus::kOk;
  return plan;
}

}  // namespace gatsbi::sitl::baselines
