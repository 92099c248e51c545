// core/mission pieces that do not need a flight: the route source, the flown-space set, the map
// seen by the motion module and the escape from a blocked start.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/map/semantic_map.hpp"
#include "core/mission/leg_source.hpp"
#include "core/mission/map_occupancy.hpp"
#include "core/mission/planner.hpp"
#include "core/mission/settings.hpp"
#include "core/motion/collision_checker.hpp"
#include "test/unit/inspect/scene.hpp"

namespace gatsbi::mission {
namespace {

RouteLeg leg(std::initializer_list<Eigen::Vector3d> pts, const Eigen::Vector3d& stop, bool capture) {
  RouteLeg l;
  l.path_enu_m.assign(pts.begin(), pts.end());
  l.stop.position_enu_m = stop;
  l.stop.capture = capture;
  l.stop.yaw_enu_rad = 0.5;
  return l;
}

TEST(Settings, TheSearchFromTheGoalComesOnTopOfTheLegBudget) {
  const config::LoadResult defaults = config::loadConfig("", "defaults");
  ASSERT_TRUE(defaults.ok());
  EXPECT_DOUBLE_EQ(defaults.params.planner.rrt_reverse_ratio, 0.5);
  config::Params one = defaults.params;
  one.planner.rrt_reverse_ratio = 0.0;
  const PlannerSettings two_trees = plannerSettingsFromParams(defaults.params, 32'000);
  const PlannerSettings one_tree = plannerSettingsFromParams(one, 32'000);
  EXPECT_EQ(one_tree.leg_work_units, 200u * 320u);  // rrt_budget_ms at 1/100 of the solvers' rate
  EXPECT_DOUBLE_EQ(one_tree.legs.reverse_search_fraction, 0.0);
  // Half as much again for the second search, so the first keeps all of rrt_budget_ms.
  EXPECT_EQ(two_trees.leg_work_units, 3 * one_tree.leg_work_units / 2);
  EXPECT_EQ(two_trees.legs.leg_work_cap, two_trees.leg_work_units);
  EXPECT_DOUBLE_EQ(two_trees.legs.reverse_search_fraction, 0.5 / 1.5);
}

TEST(RouteSource, ServesLegsInOrderFromWhereTheVehicleIsThenFinishes) {
  Route r;
  const Eigen::Vector3d takeoff(0, 0, 3);
  r.legs.push_back(leg({takeoff, {2, 0, 3}, {4, 0, 3}}, {4, 0, 3}, true));
  r.legs.push_back(leg({{4, 0, 3}, takeoff}, takeoff, false));
  EXPECT_DOUBLE_EQ(r.lengthM(), 8.0);
  RouteSource src(r);
  VehicleView v;
  v.takeoff_enu_m = takeoff;
  v.position_enu_m = Eigen::Vector3d(0.05, 0, 3);  // hovering a little off
  Leg out;
  ASSERT_EQ(src.nextLeg(v, out), LegRequest::kLeg);
  ASSERT_EQ(out.point_count, 3);
  EXPECT_EQ(out.points_enu_m[0], v.position_enu_m);  // from where it is, not where the plan began
  EXPECT_EQ(out.points_enu_m[2], Eigen::Vector3d(4, 0, 3));
  EXPECT_TRUE(out.stop.capture);
  EXPECT_DOUBLE_EQ(out.stop.yaw_enu_rad, 0.5);
  EXPECT_FALSE(src.homeReached());
  v.position_enu_m = Eigen::Vector3d(4, 0, 3);
  ASSERT_EQ(src.nextLeg(v, out), LegRequest::kLeg);
  EXPECT_FALSE(out.stop.capture);
  EXPECT_TRUE(src.homeReached());
  EXPECT_EQ(src.nextLeg(v, out), LegRequest::kFinished);
  EXPECT_EQ(src.legsServed(), 2u);
}

TEST(RouteSource, KeepsTheEndOfAPathLongerThanALeg) {
  Route r;
  RouteLeg l;
  for (int i = 0; i < kMaxLegPoints + 40; ++i) l.path_enu_m.emplace_back(i * 0.1, 0, 3);
  l.stop.position_enu_m = l.path_enu_m.back();
  r.legs.push_back(l);
  RouteSource src(r);
  VehicleView v;
  Leg out;
  ASSERT_EQ(src.nextLeg(v, out), LegRequest::kLeg);
  EXPECT_EQ(out.point_count, kMaxLegPoints);
  EXPECT_EQ(out.points_enu_m[out.point_count - 1], l.path_enu_m.back());
  EXPECT_EQ(src.truncatedLegs(), 1u);
}

TEST(FlownSpace, MarksTheVoxelsTheBodyPassedThrough) {
  FlownSpace f(1024, 1.0, 0.6);
  f.add(Eigen::Vector3d(0.5, 0.5, 3.5));  // centre of voxel (0, 0, 3)
  EXPECT_TRUE(f.contains({0, 0, 3}));
  EXPECT_TRUE(f.contains({1, 0, 3}));   // face neighbour: 0.5 m away
  EXPECT_FALSE(f.contains({1, 1, 4}));  // corner neighbour: 0.87 m away
  EXPECT_FALSE(f.contains({2, 0, 3}));
  const std::size_t n = f.size();
  f.add(Eigen::Vector3d(0.55, 0.5, 3.5));  // moved 5 cm: nothing new is looked at
  EXPECT_EQ(f.size(), n);
}

TEST(MapOccupancy, UnknownIsUnknownUnlessFlownThrough) {
  map::MapConfig mc;
  mc.resolution_m = 1.0;
  mc.memory_mib = 16;
  map::SemanticMap m(mc);
  FlownSpace f(256, 1.0, 0.6);
  MapOccupancy view(m, &f);
  EXPECT_EQ(view.at({0, 0, 3}), motion::Occupancy::kUnknown);
  f.add(Eigen::Vector3d(0.5, 0.5, 3.5));
  EXPECT_EQ(view.at({0, 0, 3}), motion::Occupancy::kFree);
  EXPECT_EQ(view.at({5, 5, 5}), motion::Occupancy::kUnknown);
  EXPECT_DOUBLE_EQ(view.resolutionM(), 1.0);
}

TEST(MapOccupancy, ARunOfARowReadsAsItsVoxelsOneByOne) {
  // The collision snapshot copies its box with atRun (the map's labelRun: each lookup from the last
  // path): the same states as at(), flown-through unknown voxels and the map's edge included.
  const auto m = inspect::test::mapWallScene(1.0);
  FlownSpace f(1024, 1.0, 0.6);
  for (double x = -6.0; x < 2.0; x += 0.5) f.add(Eigen::Vector3d(x, 0.3, 7.5));  // above the wall, unmapped up there
  MapOccupancy view(*m, &f);
  std::int64_t compared = 0, free_n = 0, occupied_n = 0, unknown_n = 0;
  const auto edge = map::kMaxIndex - 40;
  for (std::int32_t k = -2; k < 12; ++k)
    for (std::int32_t j = -8; j < 8; ++j)
      for (const std::int32_t i0 : {-20, edge}) {
        motion::Occupancy run[97];
        view.atRun({i0, j, k}, 97, run);
        for (std::int32_t d = 0; d < 97; ++d) {
          const motion::Occupancy one = view.at({i0 + d, j, k});
          ASSERT_EQ(run[d], one) << i0 + d << " " << j << " " << k;
          ++compared;
          (one == motion::Occupancy::kFree ? free_n : one == motion::Occupancy::kOccupied ? occupied_n : unknown_n) += 1;
        }
      }
  EXPECT_GT(free_n, 100);
  EXPECT_GT(occupied_n, 10);
  EXPECT_GT(unknown_n, 100);
  EXPECT_EQ(compared, 14 * 16 * 2 * 97);
}

TEST(MapOccupancy, CarriesTheFacesASurfaceRunsThroughToTheCollisionSnapshot) {
  // A wall leaning from x = 5.02 to 5.17 in every metre of height: it runs up to voxel 4's side.
  map::MapConfig mc;
  mc.resolution_m = 1.0;
  mc.memory_mib = 16;
  mc.pin_infrastructure_hits = 1;
  mc.surface_face_band = 0.125;
  map::SemanticMap m(mc);
  std::vector<Eigen::Vector3f> pts;
  for (int a = -60; a < 70; ++a)
    for (int b = -60; b < 70; ++b) {
      const float z = 0.05f + 0.1f * static_cast<float>(b);
      pts.emplace_back(5.02f + 0.15f * (z - std::floor(z)), 0.05f + 0.1f * static_cast<float>(a), z);
    }
  m.integrateScan({Eigen::Vector3d(0.5, 0.5, 0.5), pts, std::vector<map::PointClass>(pts.size(), map::PointClass::kInfrastructure)});
  MapOccupancy view(m, nullptr);
  EXPECT_EQ(view.at({4, 0, 0}), motion::Occupancy::kFree);
  EXPECT_EQ(view.surfaceFaces({5, 0, 0}) & 0x03, 0x02);  // -x, not +x
  EXPECT_EQ(view.surfaceFaces({4, 0, 0}), 0);
  motion::CheckerConfig cc;
  cc.vehicle = {0.4, 0.3, 0.1};  // 0.7 m from what is there, 0.5 m from where a surface may go on
  motion::CollisionChecker checker(cc);
  ASSERT_EQ(checker.prepare(view, {{1, -2, -2}, {3.9, 2, 2}}), motion::CheckerStatus::kOk);
  EXPECT_GT(checker.reachedVoxels(), 0);
  EXPECT_EQ(checker.classify({3.6, 0.5, 0.5}), motion::PointClass::kTooClose);  // 0.4 m from voxel 4
  EXPECT_EQ(checker.classify({3.45, 0.5, 0.5}), motion::PointClass::kFree);    // 0.55 m
}

TEST(Settings, AViewpointTheMapFindsFreeIsAGoalTheLegCheckerAccepts) {
  // A floor (voxel layer k = 0, its top at z = 1) seen from 5 m up. The generator keeps a viewpoint
  // when the map finds the ball of the clearance round it free; the leg checker pads the vehicle's
  // radius by kNumericPadM. A polar sample 0.8 mm beyond the clearance above the ground was free for
  // one and a goal in collision for the other on every leg planned to it.
  const config::LoadResult defaults = config::loadConfig("", "defaults");
  ASSERT_TRUE(defaults.ok());
  const PlannerSettings s = plannerSettingsFromParams(defaults.params, 32'000);
  map::MapConfig mc;
  mc.resolution_m = 1.0;
  mc.memory_mib = 16;
  mc.pin_infrastructure_hits = 1;
  mc.surface_face_band = defaults.params.map.surface_face_band;
  map::SemanticMap m(mc);
  std::vector<Eigen::Vector3f> pts;
  for (int a = -80; a <= 80; ++a)
    for (int b = -80; b <= 80; ++b) pts.emplace_back(0.1f * static_cast<float>(a) + 0.05f, 0.1f * static_cast<float>(b) + 0.05f, 0.95f);
  m.integrateScan({Eigen::Vector3d(0.5, 0.5, 5.0), pts, std::vector<map::PointClass>(pts.size(), map::PointClass::kObstacle)});
  MapOccupancy view(m, nullptr);
  motion::CollisionChecker checker(s.checker);
  ASSERT_EQ(checker.prepare(view, {{-2, -2, 1}, {3, 3, 4}}), motion::CheckerStatus::kOk);
  const double contract_m = defaults.params.vehicle.radius_m + defaults.params.vehicle.safety_margin_m;
  int map_free = 0, between = 0;
  for (int step = -50; step <= 50; ++step) {
    const Eigen::Vector3d p(0.5, 0.5, 1.0 + contract_m + 1e-4 * step);
    const bool gen_free = m.isKnownFree(p, s.candidates.clearance_m, s.candidates.reach_clearance_m);
    const bool leg_free = checker.classify({p.x(), p.y(), p.z()}) == motion::PointClass::kFree;
    if (gen_free) ++map_free;
    EXPECT_FALSE(gen_free && !leg_free) << "free for the viewpoints, in collision for the legs at " << p.z() - 1.0 << " m";
    // The band the old clearance let through: free in the map at the contract's clearance alone.
    if (m.isKnownFree(p, contract_m, defaults.params.vehicle.radius_m + defaults.params.vehicle.reach_margin_m) && !leg_free) ++between;
  }
  EXPECT_GT(map_free, 0);   // the sweep reaches the free side
  EXPECT_GT(between, 0);    // and crosses the millimetre where the two used to disagree
}

TEST(EscapePoint, LeavesABlockedStartForTheNearestFreePoint) {
  motion::VoxelGrid g(1.0, {-10, -10, -10}, 20, 20, 20, motion::Occupancy::kFree);
  g.set({0, 0, 0}, motion::Occupancy::kOccupied);
  motion::CheckerConfig cc;
  cc.vehicle.radius_m = 0.4;
  cc.vehicle.margin_m = 0.3;
  motion::CollisionChecker checker(cc);
  ASSERT_EQ(checker.prepare(g, {{-5, -5, -5}, {5, 5, 5}}), motion::CheckerStatus::kOk);
  const motion::Vec3 free_p{3.5, 3.5, 3.5};
  const auto same = escapePoint(checker, free_p);
  ASSERT_TRUE(same);
  EXPECT_EQ(same->x, free_p.x);
  const motion::Vec3 near{1.3, 0.5, 0.5};  // 0.3 m from the occupied voxel: inside the 0.7 m radius
  ASSERT_FALSE(checker.pointFree(near));
  const auto out = escapePoint(checker, near);
  ASSERT_TRUE(out);
  EXPECT_TRUE(checker.pointFree(*out));
  EXPECT_LE(motion::distance(*out, near), 0.5 + 1e-9);
  // Deep inside an obstacle block: nothing free within reach.
  motion::VoxelGrid solid(1.0, {-10, -10, -10}, 20, 20, 20, motion::Occupancy::kOccupied);
  ASSERT_EQ(checker.prepare(solid, {{-5, -5, -5}, {5, 5, 5}}), motion::CheckerStatus::kOk);
  EXPECT_FALSE(escapePoint(checker, {0.5, 0.5, 0.5}));
}

TEST(InspectionPlanner, LooksRoundBeforeItGivesUpOnAnUnseenWorld) {
  // Nothing mapped: no structure, no free space to look from. The planner turns on the spot a
  // quarter at a time (a tilted LiDAR would sweep the space round it) and only then gives up.
  map::MapConfig mc;
  mc.resolution_m = 1.0;
  mc.memory_mib = 32;
  map::SemanticMap m(mc);
  PlannerSettings s;
  InspectionPlanner p(s, m);
  VehicleView v;
  v.position_enu_m = Eigen::Vector3d(0.3, 0.2, 3.0);
  v.takeoff_enu_m = v.position_enu_m;
  v.yaw_enu_rad = 0.25;
  int turns = 0, other_legs = 0;
  Leg leg;
  for (int frame = 0; frame < 20'000 && p.stage() != Stage::kFinished; ++frame) {
    v.t_s = frame * 0.01;
    p.observe(v);
    exec::Budget b = exec::Budget::work(200'000);
    p.step(b);
    if (p.nextLeg(v, leg) != LegRequest::kLeg) continue;
    if (leg.stop.turn) {
      ++turns;
      EXPECT_FALSE(leg.stop.capture);
      EXPECT_NEAR(std::remainder(leg.stop.yaw_enu_rad - v.yaw_enu_rad, 2 * M_PI), M_PI / 2, 1e-9);
      EXPECT_NEAR((leg.stop.position_enu_m - v.position_enu_m).norm(), 0.0, 1e-12);
      v.yaw_enu_rad = leg.stop.yaw_enu_rad;  // the executive turns, then asks again
    } else {
      ++other_legs;
    }
  }
  EXPECT_EQ(turns, 4);
  EXPECT_EQ(p.counters().look_turns, 4u);
  EXPECT_EQ(p.stage(), Stage::kFinished);
  EXPECT_EQ(p.finishReason(), "no infrastructure found and no frontier left");
}

// Armed at (-3, 0, 0) in the wall scene's room, hovering at the take-off altitude (3 m).
VehicleView wallSceneVehicle() {
  VehicleView v;
  v.home_enu_m = Eigen::Vector3d(-3.0, 0.0, 0.0);
  v.takeoff_enu_m = Eigen::Vector3d(-3.0, 0.0, 3.0);
  v.position_enu_m = v.takeoff_enu_m;
  return v;
}

// The planner over inspect::test::mapWallScene(1.0): a gimbal, room for the whole scene.
PlannerSettings wallSceneSettings() {
  PlannerSettings s;
  s.candidates.resolution_m = 1.0;
  s.candidates.camera.mount = inspect::Mount::kGimbal;
  s.candidates.max_voxels = 1024;
  s.max_gtsp_vertices = 1000;
  return s;
}

// A mapped room with an infrastructure wall. Leg plans get one work unit (and no straight-line
// shortcut), so leg plans run out of budget (a few near ones still succeed, and the lazy
// evaluation plans with its own budget): as if the vehicle sat in a pocket the sampler cannot
// leave. After stuck_failures of them it flies back along its own track.
struct RetreatRig {
  // from_ground: it arms at home and climbs to the take-off altitude, observed all the way.
  explicit RetreatRig(void (*tweak)(PlannerSettings&) = nullptr, bool from_ground = false)
      : m(inspect::test::mapWallScene(1.0)), s(wallSceneSettings()) {
    s.gtsp_work_units = 200'000;
    s.legs.rrt.try_direct = false;
    s.leg_work_units = 1;
    s.stuck_failures = 3;
    s.retreat_m = 4.0;
    // Lattice stops only: a polar stop whose leg fails is blamed at once and never counts towards
    // being stuck (InspectionPlanner.BlamesAPolarStopAtOnce...).
    s.candidates.polar_fallback = false;
    if (tweak != nullptr) tweak(s);
    p = std::make_unique<InspectionPlanner>(s, *m);
    v.home_enu_m = Eigen::Vector3d(-3.0, 0.0, 0.0);
    v.takeoff_enu_m = Eigen::Vector3d(-3.0, 0.0, 3.0);
    v.position_enu_m = from_ground ? v.home_enu_m : v.takeoff_enu_m;
    p->observe(v);
    flown.push_back(v.position_enu_m);
    if (from_ground) fly(v.takeoff_enu_m);
  }
  void fly(const Eigen::Vector3d& to) {
    const Eigen::Vector3d from = v.position_enu_m;
    const int n = std::max(1, static_cast<int>(std::ceil((to - from).norm() / 0.1)));
    for (int i = 1; i <= n; ++i) {
      v.t_s += 0.1;
      v.position_enu_m = from + (to - from) * (static_cast<double>(i) / n);
      flown.push_back(v.position_enu_m);
      p->observe(v);
    }
  }
  // Steps the planner and flies its legs until it retreats; the retreat leg.
  Leg untilRetreat() {
    Leg leg;
    for (int frame = 0; frame < 20'000 && p->counters().retreats == 0; ++frame) {
      v.t_s += 0.01;
      exec::Budget b = exec::Budget::work(2'000'000);
      p->step(b);
      if (p->nextLeg(v, leg) != LegRequest::kLeg || p->counters().retreats > 0) continue;
      for (std::int32_t i = 1; i < leg.point_count; ++i) fly(leg.points_enu_m[i]);
    }
    return leg;
  }
  // Every point of the leg after its start is a place flown through, in reverse order of flight.
  void expectOnTrackReversed(const Leg& leg) const {
    std::size_t at = flown.size();
    for (std::int32_t i = 1; i < leg.point_count; ++i) {
      std::size_t k = at;
      while (k > 0 && (flown[k - 1] - leg.points_enu_m[i]).norm() > 1e-9) --k;
      ASSERT_GT(k, 0u) << "retreat point " << i << " is not on the track (or not in reverse order)";
      at = k - 1;
    }
  }
  std::unique_ptr<map::SemanticMap> m;
  PlannerSettings s;
  std::unique_ptr<InspectionPlanner> p;
  VehicleView v;
  std::vector<Eigen::Vector3d> flown;
};

TEST(InspectionPlanner, BacksOutAlongItsTrackWhenLegPlansKeepRunningOutOfBudget) {
  // The vehicle flew in along y = 0, z = 3; the stops that failed are struck, not blacklisted.
  RetreatRig r;
  r.fly(Eigen::Vector3d(2.0, 0.0, 3.0));
  const Leg leg = r.untilRetreat();
  ASSERT_EQ(r.p->counters().retreats, 1u);
  EXPECT_EQ(r.p->counters().blocked_retreats, 0u) << "the track back is free: checked";
  EXPECT_GE(r.p->counters().leg_plan_failures, 3u);
  EXPECT_GE(r.p->counters().budget_strikes, 2u) << "a first failure for lack of budget only strikes the stop";
  EXPECT_LT(r.p->counters().blacklisted, r.p->counters().leg_plan_failures);
  // Every failure is counted under its reason; here the sampler ran out of budget.
  std::uint64_t by_reason = 0;
  for (const std::uint64_t n : r.p->counters().leg_failures_by_status) by_reason += n;
  EXPECT_EQ(by_reason, r.p->counters().leg_plan_failures);
  EXPECT_GE(r.p->counters().leg_failures_by_status[static_cast<std::size_t>(motion::PlanStatus::kNoPathWithinBudget)], 2u);
  EXPECT_FALSE(leg.stop.capture);
  ASSERT_GE(leg.point_count, 3);
  EXPECT_EQ(leg.points_enu_m[0], r.v.position_enu_m);
  r.expectOnTrackReversed(leg);
  EXPECT_GE((leg.stop.position_enu_m - r.v.position_enu_m).norm(), r.s.retreat_m);
  EXPECT_EQ(leg.stop.position_enu_m, leg.points_enu_m[leg.point_count - 1]);
}

TEST(InspectionPlanner, CountsTheLazyEvaluationsFirstLegsWithNoPathApart) {
  // The lazy evaluation of the tour's first edge plans with its own budget; with a pool of two
  // nodes no search finds a path, the lazy evaluation's included. Its failures (which strike or
  // blacklist the stop like a leg's) are counted as lazy failures, apart from the legs planned to
  // be flown.
  RetreatRig r([](PlannerSettings& s) { s.legs.rrt.max_nodes = 2; });
  Leg leg;
  for (int frame = 0; frame < 5'000 && r.p->counters().lazy_leg_failures < 2; ++frame) {
    r.v.t_s += 0.01;
    exec::Budget b = exec::Budget::work(2'000'000);
    const std::uint64_t lazy_before = r.p->counters().lazy_leg_failures;
    r.p->step(b);
    if (r.p->counters().lazy_leg_failures > lazy_before) {
      EXPECT_TRUE(motion::noPathFound(r.p->counters().last_leg_failure));
    }
    ASSERT_NE(r.p->nextLeg(r.v, leg), LegRequest::kLeg) << "no leg can be planned with two nodes";
  }
  ASSERT_GE(r.p->counters().lazy_leg_failures, 2u);
  std::uint64_t by_reason = 0;
  for (const std::uint64_t n : r.p->counters().leg_failures_by_status) by_reason += n;
  EXPECT_EQ(by_reason, r.p->counters().leg_plan_failures) << "the legs' failures by reason are the legs' alone";
  EXPECT_GE(r.p->counters().budget_strikes + r.p->counters().blacklisted, 1u) << "the stop is struck or blacklisted as for a leg";
  char text[512];
  const std::size_t n = r.p->describe(text);
  const std::string want = "lazy_failures=" + std::to_string(r.p->counters().lazy_leg_failures) + " ";
  EXPECT_NE(std::string_view(text, n).find(want), std::string_view::npos) << std::string_view(text, n);
}

TEST(InspectionPlanner, NeverBacksOutDownTheTakeOffClimb) {
  // Stuck where the climb ended (no leg is flown): the only track behind it is the take-off
  // column, down to the ground, and a retreat along it would set the vehicle down beside the
  // structure. No crumb is kept below the take-off altitude, so there is nowhere to back out to.
  RetreatRig r(nullptr, /*from_ground=*/true);
  Leg leg;
  std::uint64_t failures = 0;
  for (int frame = 0; frame < 5'000 && failures < 12; ++frame) {
    r.v.t_s += 0.01;
    exec::Budget b = exec::Budget::work(2'000'000);
    r.p->step(b);
    failures = r.p->counters().leg_plan_failures;
    if (r.p->nextLeg(r.v, leg) != LegRequest::kLeg) continue;
    for (std::int32_t i = 0; i < leg.point_count; ++i) {
      ASSERT_GE(leg.points_enu_m[i].z(), r.v.takeoff_enu_m.z() - 0.5) << "leg point " << i << " is down the climb";
    }
  }
  ASSERT_GE(failures, 12u) << "legs keep failing from the take-off point (stuck_failures is 3)";
  EXPECT_EQ(r.p->counters().retreats, 0u);
}

TEST(InspectionPlanner, BacksOutNoFurtherThanFourRetreatsAlongATrackThatFoldsBack) {
  // To and fro along x = 3.5 between y = -2.5 and 2.5, then to where the planner gets stuck
  // (3.5, -0.5, 3.5): no crumb of the last 40 m is retreat_m (4 m) away, so walking the track
  // until one is flew 39 m back. The walk stops after 4 x retreat_m of track and the leg ends at
  // the farthest crumb walked (a crumb near y = 2.5: crumbs are a metre apart).
  RetreatRig r;
  r.fly(Eigen::Vector3d(3.5, -2.5, 3.5));
  for (int lap = 0; lap < 4; ++lap) {
    r.fly(Eigen::Vector3d(3.5, 2.5, 3.5));
    r.fly(Eigen::Vector3d(3.5, -2.5, 3.5));
  }
  r.fly(Eigen::Vector3d(3.5, -0.5, 3.5));
  const Leg leg = r.untilRetreat();
  ASSERT_EQ(r.p->counters().retreats, 1u);
  ASSERT_GE(leg.point_count, 3);
  r.expectOnTrackReversed(leg);
  EXPECT_LE(leg.lengthM(), 4.0 * r.s.retreat_m);
  double farthest = 0.0;
  for (std::int32_t i = 0; i < leg.point_count; ++i) farthest = std::max(farthest, (leg.points_enu_m[i] - r.v.position_enu_m).norm());
  EXPECT_EQ(leg.stop.position_enu_m, leg.points_enu_m[leg.point_count - 1]);
  EXPECT_DOUBLE_EQ((leg.stop.position_enu_m - r.v.position_enu_m).norm(), farthest);
  EXPECT_GE(farthest, 2.0);
}

// Steps the rig's planner, flying every leg it hands out, until done() (or 20 000 frames).
template <class Done>
void flyUntil(RetreatRig& r, Done done) {
  Leg leg;
  for (int frame = 0; frame < 20'000 && !done(); ++frame) {
    r.v.t_s += 0.01;
    exec::Budget b = exec::Budget::work(2'000'000);
    r.p->step(b);
    if (r.p->nextLeg(r.v, leg) != LegRequest::kLeg) continue;
    for (std::int32_t i = 1; i < leg.point_count; ++i) r.fly(leg.points_enu_m[i]);
  }
}

TEST(InspectionPlanner, SaysItIsStuckWhenNoLegCanLeaveWhereItIs) {
  // The vehicle sits on the room's floor, as if set down there: every leg starts in collision
  // (the ground's voxels, 1 m high) and no escape is free within 1.5 m. Its stops all go and
  // it turns round where it is; then the mission ends, and it says it is stuck, not that nothing
  // was left to inspect.
  const auto m = inspect::test::mapWallScene(1.0);
  PlannerSettings s = wallSceneSettings();
  s.gtsp_work_units = 200'000;
  InspectionPlanner p(s, *m);
  VehicleView v;
  v.home_enu_m = Eigen::Vector3d(0.0, 0.0, 0.0);
  v.takeoff_enu_m = Eigen::Vector3d(0.0, 0.0, 3.0);
  v.position_enu_m = Eigen::Vector3d(0.0, 0.0, 0.02);
  Leg leg;
  LegRequest req = LegRequest::kWait;
  for (int frame = 0; frame < 20'000 && req != LegRequest::kFinished; ++frame) {
    v.t_s += 0.01;
    p.observe(v);
    exec::Budget b = exec::Budget::work(2'000'000);
    p.step(b);
    req = p.nextLeg(v, leg);
    if (req == LegRequest::kLeg) v.yaw_enu_rad = leg.stop.yaw_enu_rad;  // a turn where it is: nothing else leaves
  }
  ASSERT_EQ(req, LegRequest::kFinished);
  const PlannerCounters& c = p.counters();
  EXPECT_GE(c.leg_failures_by_status[static_cast<std::size_t>(motion::PlanStatus::kStartInCollision)], 8u);
  EXPECT_EQ(c.look_turns, 4u);
  EXPECT_EQ(p.finishReason().substr(0, 6), "stuck:") << p.finishReason();
  // Every voxel left is counted under one reason; the wall's faces towards the mapped room had
  // viewpoints, none reachable from the floor: no viewpoint left. None was given up (no picture).
  EXPECT_EQ(c.uninspectable_no_face + c.uninspectable_unmapped_face + c.uninspectable_given_up + c.uninspectable_no_viewpoint,
            p.uninspectable().size());
  EXPECT_GT(c.uninspectable_no_viewpoint, 0u);
  EXPECT_EQ(c.uninspectable_given_up, 0u);
}

// Frames of 10 ms with the wall scene's vehicle hovering at its take-off point, until the planner
// has begun its first iteration (at most 2 s).
void stepUntilFirstIteration(InspectionPlanner& p) {
  VehicleView v = wallSceneVehicle();
  Leg leg;
  for (int frame = 0; frame < 200 && p.counters().iterations == 0; ++frame) {
    v.t_s += 0.01;
    p.observe(v);
    exec::Budget b = exec::Budget::work(2'000'000);
    p.step(b);
    (void)p.nextLeg(v, leg);
  }
}

TEST(InspectionPlanner, ReopensAVoxelWhoseOnlyInspectedFaceIsCovered) {
  // The wall is one voxel thick (x = 8): (8, 0, 3)'s +y face meets (8, 1, 3), also wall. Marked
  // inspected on that face alone (as when the face was pictured before its neighbour was mapped),
  // the voxel is BI by the map yet inspected by no exposed face: the next iteration makes it BN
  // again. (8, 0, 2), marked on its exposed -x face (towards the room), stays BI.
  const auto m = inspect::test::mapWallScene(1.0);
  const map::VoxelIndex covered{8, 0, 3}, seen{8, 0, 2};
  ASSERT_EQ(m->label(covered), map::Label::kInfraUninspected);
  ASSERT_EQ(m->label(map::neighbour(covered, static_cast<int>(map::Face::kPosY))), map::Label::kInfraUninspected);
  ASSERT_EQ(m->label(map::neighbour(seen, static_cast<int>(map::Face::kNegX))), map::Label::kFree);
  ASSERT_EQ(m->markFacesInspected(covered, 1u << static_cast<int>(map::Face::kPosY)), map::MarkResult::kMarked);
  ASSERT_EQ(m->markFacesInspected(seen, 1u << static_cast<int>(map::Face::kNegX)), map::MarkResult::kMarked);
  PlannerSettings s = wallSceneSettings();
  s.gtsp_work_units = 200'000;
  InspectionPlanner p(s, *m);
  stepUntilFirstIteration(p);
  ASSERT_GE(p.counters().iterations, 1u);
  EXPECT_EQ(p.counters().reopened_voxels, 1u);
  EXPECT_EQ(m->label(covered), map::Label::kInfraUninspected);
  EXPECT_EQ(m->label(seen), map::Label::kInfraInspected);
  EXPECT_EQ(m->recountLabels(), m->counts());
}

TEST(InspectionPlanner, CountsTheInfrastructureQueriesThatFilledTheirScratch) {
  // The scratch holds 4 x planner.max_voxels: at 4 it cannot hold the wall's 24 voxels,
  // and reopening, frontier targets and the finish list would see part of the structure. Counted
  // (result.json, the planner's log line), not silent; at the default it holds them all.
  const auto count = [](std::int32_t max_voxels) {
    const auto m = inspect::test::mapWallScene(1.0);
    std::vector<map::InfraVoxel> all;
    map::InfraQuery q;
    q.uninspected_only = false;
    q.require_exposed = false;
    m->infrastructureVoxels(q, all);
    EXPECT_GT(all.size(), 16u);
    PlannerSettings s = wallSceneSettings();
    s.candidates.max_voxels = max_voxels;
    s.gtsp_work_units = 200'000;
    InspectionPlanner p(s, *m);
    stepUntilFirstIteration(p);
    EXPECT_GE(p.counters().iterations, 1u);
    char text[640];
    const std::size_t n = p.describe({text, sizeof text});
    EXPECT_NE(std::string_view(text, n).find("infra_truncated=" + std::to_string(p.counters().infrastructure_truncated)), std::string_view::npos);
    return p.counters().infrastructure_truncated;
  };
  EXPECT_GE(count(4), 1u);
  EXPECT_EQ(count(4096), 0u);
}

// A band of 2.1-2.4 m with no margins: the wall's front faces are inspectable only from their
// polar samples (core/inspect's CandidatesSpecial test), offered from the first iteration.
void polarStopsOnly(PlannerSettings& s) {
  s.candidates.view = inspect::ViewModel::fromDegrees(20.0, 2.1, 2.4, 30.0);
  s.candidates.margin_distance_m = s.candidates.margin_cone_rad = s.candidates.margin_fov_rad = 0.0;
  s.candidates.polar_fallback = true;
  s.defer_polar = false;
}
// The same, each stop tried on its own (no pocket deferral: only stops at the failed one's very
// position wait).
void polarStopsOneByOne(PlannerSettings& s) {
  polarStopsOnly(s);
  s.pocket_radius_m = 0.0;
}

TEST(InspectionPlanner, BlamesAPolarStopOnItsSecondLegWithNoPath) {
  // Every leg runs out of budget; each stop is tried (no pocket deferral: the next test).
  RetreatRig r(polarStopsOneByOne);
  r.fly(Eigen::Vector3d(2.0, 0.0, 3.0));
  flyUntil(r, [&] { return r.p->counters().blacklisted >= 4 || r.p->counters().retreats > 0; });
  const PlannerCounters& c = r.p->counters();
  ASSERT_GE(c.blacklisted, 4u);
  // Each failure strikes a polar stop or blacklists one struck before: never at once.
  EXPECT_EQ(c.blacklisted + c.budget_strikes, c.leg_plan_failures);
  EXPECT_LE(c.blacklisted, c.budget_strikes) << "a polar stop is struck before it is blacklisted";
  EXPECT_EQ(c.retreats, 0u) << "polar failures do not count towards being stuck";
}

TEST(InspectionPlanner, DefersAFailedPolarStopsNeighboursInsteadOfTryingThemOneByOne) {
  // Only polar stops, and every leg runs out of budget. A failure defers the tour's later
  // polar stops within pocket_radius_m (struck, as if each had failed once), so blacklisting the
  // same number of stops takes fewer failed legs than trying each: once struck, a stop goes on its
  // first failure.
  RetreatRig r(polarStopsOnly);
  r.fly(Eigen::Vector3d(2.0, 0.0, 3.0));
  flyUntil(r, [&] { return r.p->counters().blacklisted >= 6 || r.p->counters().retreats > 0; });
  const PlannerCounters& c = r.p->counters();
  ASSERT_GE(c.blacklisted, 6u);
  EXPECT_GT(c.stops_deferred, 0u);
  EXPECT_EQ(c.retreats, 0u);
  char text[640];
  const std::size_t n = r.p->describe({text, sizeof text});
  EXPECT_NE(std::string_view(text, n).find("stops_deferred=" + std::to_string(c.stops_deferred) + " "), std::string_view::npos)
      << "the planner's log line carries it";
  RetreatRig each(polarStopsOneByOne);
  each.fly(Eigen::Vector3d(2.0, 0.0, 3.0));
  flyUntil(each, [&] { return each.p->counters().blacklisted >= 6 || each.p->counters().retreats > 0; });
  ASSERT_GE(each.p->counters().blacklisted, 6u);
  EXPECT_LT(c.leg_plan_failures, each.p->counters().leg_plan_failures);
}

TEST(InspectionPlanner, BlacklistsABlocksLatticeWhenTwoOfItsStopsFindNoPath) {
  // Every leg runs out of budget: a lattice stop is struck the first time and blacklisted when it
  // fails again from elsewhere (after a retreat); the second such stop in a 4 x 4 x 4-voxel block
  // takes the block's lattice with it, and no stop in that block is tried afterwards.
  RetreatRig r;
  r.fly(Eigen::Vector3d(2.0, 0.0, 3.0));
  flyUntil(r, [&] { return r.p->counters().pockets_blacklisted >= 1; });
  const PlannerCounters& c = r.p->counters();
  ASSERT_GE(c.pockets_blacklisted, 1u);
  EXPECT_GE(c.blacklisted, 2 * c.pockets_blacklisted) << "a block goes on its second blacklisted stop";
  EXPECT_GT(c.budget_strikes, 0u) << "each stop is struck before it is blacklisted";
  // Without the block rule, as many failures blacklist stops one at a time only. (Flown to the end,
  // the wall's stops, which lie in few blocks, were all out after 9 failures with the rule and 86
  // without.)
  const std::uint64_t failures_with = c.leg_plan_failures;
  RetreatRig plain([](PlannerSettings& s) { s.pocket_blocks = false; });
  plain.fly(Eigen::Vector3d(2.0, 0.0, 3.0));
  flyUntil(plain, [&] { return plain.p->counters().leg_plan_failures >= failures_with; });
  EXPECT_EQ(plain.p->counters().leg_plan_failures, failures_with);
  EXPECT_EQ(plain.p->counters().blacklisted, c.blacklisted) << "the same stops fail in the same order";
  EXPECT_EQ(plain.p->counters().pockets_blacklisted, 0u);
}

TEST(InspectionPlanner, DefersPolarViewpointsUntilNothingElseIsLeft) {
  // The wall's usual band (2-5 m): voxel centres inspect it, and polar viewpoints stay off.
  RetreatRig wide([](PlannerSettings& s) {
    s.candidates.polar_fallback = true;
    s.leg_work_units = 200'000;
  });
  EXPECT_TRUE(wide.s.defer_polar) << "the default";
  EXPECT_FALSE(wide.p->polarViewpointsOn());
  flyUntil(wide, [&] { return wide.p->counters().legs >= 2; });
  ASSERT_GE(wide.p->counters().legs, 2u);
  EXPECT_FALSE(wide.p->polarViewpointsOn());
  EXPECT_EQ(wide.p->counters().polar_joined_iteration, 0u);
  // 2.1-2.4 m with no margins: only polar samples inspect the front faces. The first iteration has
  // nothing else; the second offers them, and the vehicle flies to them.
  RetreatRig narrow([](PlannerSettings& s) {
    s.candidates.view = inspect::ViewModel::fromDegrees(20.0, 2.1, 2.4, 30.0);
    s.candidates.margin_distance_m = s.candidates.margin_cone_rad = s.candidates.margin_fov_rad = 0.0;
    s.candidates.polar_fallback = true;
    s.leg_work_units = 200'000;
  });
  flyUntil(narrow, [&] { return narrow.p->counters().legs >= 1; });
  EXPECT_TRUE(narrow.p->polarViewpointsOn());
  EXPECT_EQ(narrow.p->counters().polar_joined_iteration, 2u);
  EXPECT_GE(narrow.p->counters().legs, 1u);
  EXPECT_EQ(narrow.p->counters().frontier_legs, 0u) << "no exploring before the polar viewpoints are tried";
}

TEST(InspectionPlanner, BacksOutAlongTheFlownTrackWhenItPassedCloserThanTheClearance) {
  // The way in passed 0.5 m from the corner of the pillar's voxel (x 5-6, y -3 to -2), inside
  // the 0.7 m clearance; the vehicle now sits where it is free. The checked track back ends 1 m
  // from it, so it takes the track as flown (counted in blocked_retreats) instead of staying put.
  RetreatRig r;
  r.fly(Eigen::Vector3d(4.7, -1.6, 3.0));
  r.fly(Eigen::Vector3d(4.5, 0.5, 3.0));
  const Leg leg = r.untilRetreat();
  ASSERT_EQ(r.p->counters().retreats, 1u);
  EXPECT_EQ(r.p->counters().blocked_retreats, 1u);
  ASSERT_GE(leg.point_count, 3);
  r.expectOnTrackReversed(leg);
  EXPECT_GE((leg.stop.position_enu_m - r.v.position_enu_m).norm(), r.s.retreat_m);
}

// A cell under an overhang, next to the ground (meshFlat: a wall's lower row no beam had hit, under
// the row above): the 26 lattice directions see it level (the clearance meets the ground) or from
// 35-45 degrees up (the overhang is in the way). Shallow looks inside the LiDAR's vertical field
// see it.
TEST(FrontierVantage, LooksUnderAnOverhangFromAShallowAngle) {
  map::MapConfig mc;
  mc.resolution_m = 1.0;
  mc.memory_mib = 32;
  map::SemanticMap m(mc);
  // A slab 2-2.9 m up whose front edge (y = -7.6) overhangs a recess; the body behind from y = -6.
  const std::vector<map::test::SceneBox> scene = {{{-3.0, -7.6, 2.0}, {3.0, -3.0, 2.9}, true},
                                                  {{-3.0, -6.0, 0.0}, {3.0, -3.0, 2.0}, true}};
  std::mt19937 rng(5);
  // Seen from just in front of the edge and above: no beam gets under the overhang.
  for (const Eigen::Vector3d& o : {Eigen::Vector3d(0.0, -8.7, 7.0), Eigen::Vector3d(-2.0, -8.7, 7.0), Eigen::Vector3d(2.0, -8.7, 7.0),
                                  Eigen::Vector3d(0.0, -8.7, 5.0)}) {
    for (int scan = 0; scan < 2; ++scan) m.integrateScan(map::test::randomScan(scene, true, o, 60000, 40.0, rng).input());
  }
  const map::VoxelIndex cell{0, -7, 1};
  ASSERT_EQ(m.label(cell), map::Label::kUnknown);
  ASSERT_EQ(m.label(map::VoxelIndex{0, -8, 1}), map::Label::kFree);
  ASSERT_TRUE(map::test::occupiedLabel(m.label(map::VoxelIndex{0, -8, 2}))) << "the overhang";
  FrontierLook look;
  look.clearance_m = 1.1;
  look.bounds_min_enu_m = Eigen::Vector3d(-30.0, -30.0, 0.0);
  look.bounds_max_enu_m = Eigen::Vector3d(30.0, 30.0, 20.0);
  const Eigen::Vector3d prefer(0.0, -1.0, 0.0), vehicle(0.0, -12.0, 3.0);
  exec::Budget b = exec::Budget::work(1'000'000);
  look.max_elevation_rad = 0.0;  // the lattice directions only
  EXPECT_FALSE(frontierVantage(m, cell, prefer, vehicle, look, b).has_value());
  look.max_elevation_rad = 10.0 * M_PI / 180.0;
  const std::optional<Eigen::Vector3d> p = frontierVantage(m, cell, prefer, vehicle, look, b);
  ASSERT_TRUE(p.has_value());
  const Eigen::Vector3d target = map::centerOf(cell, 1.0), d = *p - target;
  EXPECT_LE(std::atan2(d.z(), std::hypot(d.x(), d.y())), look.max_elevation_rad + 1e-9) << "inside the LiDAR's field";
  EXPECT_GT(d.z(), 0.0);
  EXPECT_TRUE(m.isKnownFree(*p, look.clearance_m));
  EXPECT_TRUE(m.lineOfSight(*p, target, cell));
  EXPECT_GT(b.workUsed(), 0u);
}

// A wall appears across the room after the first leg (the LiDAR sees it as the vehicle flies
// on). Legs are planned against the map as it is when they are served: none crosses it. With an
// unlimited snapshot age (the old rule: the iteration's snapshot serves every leg of its tour) the
// same flight crosses it, which shows the test can fail.
int legsThroughANewWall(double snapshot_max_age_s) {
  RetreatRig r;
  r.s.leg_work_units = 50'000;
  r.s.legs.rrt.try_direct = true;
  r.s.replan_period_s = 1000.0;  // one iteration: its tour is served leg by leg
  r.s.snapshot_max_age_s = snapshot_max_age_s;
  r.p = std::make_unique<InspectionPlanner>(r.s, *r.m);
  r.p->observe(r.v);
  Leg leg;
  bool wall = false;
  double lo_y = 0.0, hi_y = 0.0, side = 1.0;
  int crossing = 0, after = 0;
  for (int frame = 0; frame < 20'000 && after < 12 && r.p->stage() != Stage::kFinished; ++frame) {
    r.v.t_s += 0.01;
    exec::Budget b = exec::Budget::work(2'000'000);
    r.p->step(b);
    if (r.p->nextLeg(r.v, leg) != LegRequest::kLeg) continue;
    if (wall) {
      ++after;
      for (std::int32_t i = 0; i < leg.point_count; ++i) {
        const double y = leg.points_enu_m[i].y();
        if (side > 0.0 ? y > lo_y : y < hi_y) {
          ++crossing;
          break;
        }
      }
    }
    for (std::int32_t i = 1; i < leg.point_count; ++i) r.fly(leg.points_enu_m[i]);
    if (!wall && leg.stop.capture) {
      // Across the room, 2.2 m to the side of the vehicle that has more of the wall to inspect, 1 m thick.
      const double y = r.v.position_enu_m.y();
      side = y <= 0.0 ? 1.0 : -1.0;
      lo_y = side > 0 ? y + 2.2 : y - 3.2;
      hi_y = lo_y + 1.0;
      const std::vector<map::test::SceneBox> scene = {{{-4.1, lo_y, 0.0}, {14.1, hi_y, 10.1}, false}};
      std::mt19937 rng(3);
      for (int scan = 0; scan < 4; ++scan) {  // space seen free before takes a few scans to turn
        r.m->integrateScan(map::test::randomScan(scene, true, r.v.position_enu_m, 60000, 60.0, rng).input());
      }
      for (double x = -3.5; x < 14.0; x += 1.0) {
        for (double z = 0.5; z < 10.0; z += 1.0) {
          const auto v = map::indexAt(Eigen::Vector3d(x, side > 0 ? lo_y + 0.05 : hi_y - 0.05, z), 1.0);
          const map::Label l = v ? r.m->label(*v) : map::Label::kUnknown;
          EXPECT_TRUE(l != map::Label::kFree && l != map::Label::kUnknown) << "the new wall is mapped at " << x << " " << z;
        }
      }
      r.v.t_s += 1.0;  // older than any snapshot age below
      r.p->observe(r.v);
      wall = true;
    }
  }
  EXPECT_TRUE(wall);
  return crossing;
}

TEST(InspectionPlanner, PlansEachLegAgainstTheMapAsItIsWhenServed) {
  EXPECT_GT(legsThroughANewWall(1e9), 0) << "the stale snapshot lets legs through the new wall";
  EXPECT_EQ(legsThroughANewWall(0.5), 0);
}

// A leg checked in flight (leg_check_period_s) against the map as it grows: a box mapped on the
// rest of the leg while it is flown blocks it (legBlocked()) before the vehicle is within its
// clearance of the box; without the box the same flight is never blocked; unchecked (period 0)
// the box goes unnoticed.
struct InFlightCheck {
  bool blocked = false;
  bool blocked_before_box = false;
  double box_distance_at_block_m = 0.0;
  std::uint64_t checks = 0;
};

InFlightCheck flyALegWhileABoxIsMappedOnIt(bool box, double period_s) {
  RetreatRig r;
  r.s.leg_work_units = 50'000;
  r.s.legs.rrt.try_direct = true;
  r.s.replan_period_s = 1000.0;
  r.s.leg_check_period_s = period_s;
  r.p = std::make_unique<InspectionPlanner>(r.s, *r.m);
  r.p->observe(r.v);
  InFlightCheck out;
  Leg leg;
  for (int frame = 0; frame < 20'000 && r.p->stage() != Stage::kFinished; ++frame) {
    r.v.t_s += 0.01;
    exec::Budget b = exec::Budget::work(2'000'000);
    r.p->step(b);
    if (r.p->nextLeg(r.v, leg) != LegRequest::kLeg) continue;
    if (leg.lengthM() < 5.0) {
      for (std::int32_t i = 1; i < leg.point_count; ++i) r.fly(leg.points_enu_m[i]);
      continue;
    }
    // Along the leg 0.1 m a tenth of a second, the planner stepped between; the box 3 m on.
    std::vector<Eigen::Vector3d> track;
    for (std::int32_t i = 1; i < leg.point_count; ++i) {
      const Eigen::Vector3d a = leg.points_enu_m[i - 1], d = leg.points_enu_m[i] - a;
      const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / 0.1)));
      for (int k = 1; k <= n; ++k) track.push_back(a + d * (static_cast<double>(k) / n));
    }
    const Eigen::Vector3d centre = track[std::min<std::size_t>(30, track.size() - 1)];
    const Eigen::Vector3d lo = centre - Eigen::Vector3d::Constant(1.0), hi = centre + Eigen::Vector3d::Constant(1.0);
    auto box_distance = [&](const Eigen::Vector3d& p) { return (p - p.cwiseMax(lo).cwiseMin(hi)).norm(); };
    for (std::size_t k = 0; k < track.size(); ++k) {
      if (box && k == 5) {
        std::mt19937 rng(5);
        const std::vector<map::test::SceneBox> scene = {{lo, hi, false}};
        for (int scan = 0; scan < 4; ++scan) r.m->integrateScan(map::test::randomScan(scene, true, r.v.position_enu_m, 60000, 60.0, rng).input());
        EXPECT_LT(occupiedClearanceM(MapOccupancy(*r.m, nullptr), centre, centre, 2.0), 1.0) << "the box is mapped";
      }
      r.v.t_s += 0.1;
      r.v.position_enu_m = track[k];
      r.p->observe(r.v);
      exec::Budget b2 = exec::Budget::work(2'000'000);
      r.p->step(b2);
      if (r.p->legBlocked()) {
        out.blocked = true;
        out.blocked_before_box = !box || k < 5;
        out.box_distance_at_block_m = box_distance(r.v.position_enu_m);
        break;
      }
    }
    out.checks = r.p->counters().leg_checks;
    break;
  }
  return out;
}

TEST(InspectionPlanner, ChecksTheLegInFlightAgainstWhatIsMappedMeanwhile) {
  const InFlightCheck with_box = flyALegWhileABoxIsMappedOnIt(true, 0.5);
  EXPECT_TRUE(with_box.blocked);
  EXPECT_FALSE(with_box.blocked_before_box);
  EXPECT_GT(with_box.box_distance_at_block_m, 1.1) << "stopped before the clearance was broken";
  EXPECT_GT(with_box.checks, 0u);
  const InFlightCheck without = flyALegWhileABoxIsMappedOnIt(false, 0.5);
  EXPECT_FALSE(without.blocked) << "no false alarm on a leg planned clear";
  EXPECT_GT(without.checks, 5u);
  const InFlightCheck unchecked = flyALegWhileABoxIsMappedOnIt(true, 0.0);
  EXPECT_FALSE(unchecked.blocked);
  EXPECT_EQ(unchecked.checks, 0u);
}

TEST(OccupiedClearance, IsTheExactDistanceToTheNearestOccupiedBoxCapped) {
  const auto m = inspect::test::mapWallScene(1.0);
  const MapOccupancy view(*m, nullptr);
  // The infrastructure wall's voxels span x in [8, 9): a segment along x = 6.5 is 1.5 m off.
  const Eigen::Vector3d a(6.5, -0.5, 3.5), b(6.5, 1.5, 3.5);  // clear of the pillar
  EXPECT_NEAR(occupiedClearanceM(view, a, b, 3.0), 1.5, 1e-9);
  EXPECT_NEAR(occupiedClearanceM(view, a, b, 1.0), 1.0, 1e-9) << "capped";
  std::uint64_t lookups = 0;
  EXPECT_NEAR(occupiedClearanceM(view, Eigen::Vector3d(7.0, 0.0, 3.5), Eigen::Vector3d(9.5, 0.0, 3.5), 2.0, &lookups), 0.0, 1e-9) << "through the wall";
  EXPECT_GT(lookups, 0u);
}

// A leg in flight when the replanning period ends: the next iteration's solve starts from what is
// left of the tour (TourSolver::warmStartPartial), counted in warm_starts; with the setting off it
// is built from scratch.
std::uint64_t warmStartsOverTwoIterations(bool warm_start, std::int32_t& iterations) {
  const auto m = inspect::test::mapWallScene(1.0);
  PlannerSettings s = wallSceneSettings();
  s.gtsp_work_units = 200'000;
  s.replan_period_s = 1.0;
  s.warm_start = warm_start;
  InspectionPlanner p(s, *m);
  VehicleView v = wallSceneVehicle();
  Leg leg;
  bool in_flight = false;
  for (int frame = 0; frame < 5'000 && p.iterations().size() < 3; ++frame) {
    v.t_s = frame * 0.01;
    p.observe(v);
    // The first leg is taken and never finished: the vehicle is on its way when the period ends.
    if (!in_flight && p.nextLeg(v, leg) == LegRequest::kLeg) in_flight = true;
    exec::Budget b = exec::Budget::work(200'000);
    p.step(b);
    if (p.iterations().size() == 2 && p.stage() == Stage::kTour) break;
  }
  iterations = static_cast<std::int32_t>(p.iterations().size());
  EXPECT_TRUE(in_flight);
  return p.counters().warm_starts;
}

TEST(CoveredByLaterStops, PassesOverAStopOnlyWhenALaterPictureStopPlansAllItHasLeft) {
  struct S {
    std::int32_t voxel_begin, voxel_count;
    bool observe, deferred;
  };
  const auto f = [](int i) { return inspect::FaceRef{map::VoxelIndex{i, 0, 0}, map::Face{}}; };
  // Stop 0 plans voxels 1, 2, 3; stop 1 plans 2; stop 2 (an observation stop) plans 3; stop 3
  // (deferred) plans 3; stop 4 plans 1 and 3.
  const std::vector<inspect::FaceRef> faces = {f(1), f(2), f(3), f(2), f(3), f(3), f(1), f(3)};
  std::vector<S> stops = {{0, 3, false, false}, {3, 1, false, false}, {4, 1, true, false}, {5, 1, false, true}, {6, 2, false, false}};
  std::vector<int> left = {1, 2, 3};
  const auto pending = [&](const map::VoxelIndex& v) { return std::find(left.begin(), left.end(), v.i) != left.end(); };
  const auto covered = [&](std::size_t i) { return coveredByLaterStops(std::span<const S>(stops), std::span<const inspect::FaceRef>(faces), i, pending); };
  EXPECT_TRUE(covered(0));   // 1 and 3 at stop 4, 2 at stop 1
  stops[4].voxel_count = 1;  // stop 4 plans only 1: 3 is planned later only by the observation and the deferred stop
  EXPECT_FALSE(covered(0));
  left = {1, 2};             // a picture took 3
  EXPECT_TRUE(covered(0));
  EXPECT_FALSE(covered(1));  // 2: nothing later plans it
  left = {};
  EXPECT_FALSE(covered(0));  // nothing left: not this rule's to skip
  left = {3};
  EXPECT_FALSE(covered(2));  // an observation stop is never passed over
  EXPECT_FALSE(covered(4));  // the last stop
}

TEST(InspectionPlanner, ReplansFromWhatIsLeftOfTheTourItIsFlying) {
  std::int32_t iterations = 0;
  EXPECT_EQ(warmStartsOverTwoIterations(true, iterations), 1u);
  EXPECT_EQ(iterations, 2);
  EXPECT_EQ(warmStartsOverTwoIterations(false, iterations), 0u);
  EXPECT_EQ(iterations, 2);
}

// The GTSP solve counts edge evaluations; the executive's budget counts coarser units. With
// gtsp_units_per_work_unit = 32 a frame's budget buys 32 times as many evaluations, so the same
// solve spans a 32nd of the frames, and each frame is charged about its budget, not 32 times it.
// step_us > 0: flight's budgets, with a deadline on a clock that advances step_us a reading, and
// the solve's time capped at gtsp_time_us = cap_us.
struct TickingClock final : exec::Clock {
  exec::TimeUs step_us = 0;
  mutable exec::TimeUs now_us = 0;
  exec::TimeUs nowUs() const override { return now_us += step_us; }
  void waitUntilUs(exec::TimeUs t_us) override { now_us = std::max(now_us, t_us); }
};

std::uint64_t solveFrames(std::uint64_t per, std::uint64_t& most_charged, exec::TimeUs step_us = 0,
                          exec::TimeUs cap_us = 0, std::uint64_t* time_capped = nullptr) {
  const auto m = inspect::test::mapWallScene(1.0);
  PlannerSettings s = wallSceneSettings();
  s.gtsp_units_per_work_unit = per;
  s.gtsp_work_units = 640'000;
  TickingClock clock;
  clock.step_us = step_us;
  if (step_us > 0) s.gtsp_time_us = cap_us;
  InspectionPlanner p(s, *m);
  VehicleView v = wallSceneVehicle();
  p.observe(v);
  Leg leg;
  std::uint64_t frames = 0;
  most_charged = 0;
  for (int frame = 0; frame < 5'000 && p.stage() != Stage::kSnapshot && p.stage() != Stage::kLazy &&
                      p.stage() != Stage::kTour && p.stage() != Stage::kFinished;
       ++frame) {
    v.t_s += 0.01;
    (void)p.nextLeg(v, leg);  // asks for a leg: starts the first iteration
    exec::Budget b = step_us > 0 ? exec::Budget(&clock, clock.nowUs() + 1'000'000'000, 20'000) : exec::Budget::work(20'000);
    const bool solving = p.stage() == Stage::kSolve;
    p.step(b);
    if (solving) {
      ++frames;
      most_charged = std::max(most_charged, b.workUsed());
    }
  }
  if (time_capped != nullptr) *time_capped = p.counters().solves_time_capped;
  return frames;
}

TEST(InspectionPlanner, TheSolveChargesTheExecutiveInItsOwnUnits) {
  std::uint64_t charged_1 = 0, charged_32 = 0;
  const std::uint64_t frames_1 = solveFrames(1, charged_1);
  const std::uint64_t frames_32 = solveFrames(32, charged_32);
  // 640 000 evaluations at 20 000 a frame, give or take the solver's overshoot of one poll
  // interval (2048 evaluations) per call; at 32 x 20 000 a frame, one frame.
  EXPECT_GE(frames_1, 30u);
  EXPECT_LE(frames_1, 33u);
  EXPECT_EQ(frames_32, 1u);
  EXPECT_LT(charged_1, 20'000u + 2'048u);
  EXPECT_LE(charged_32, 20'000u + 2'048u / 32 + 1);  // rounded up
  EXPECT_GT(charged_32, 20'000u / 2) << "the solve's evaluations are charged, scaled";
}

TEST(InspectionPlanner, InFlightTheSolveAlsoStopsAtItsTime) {
  // Flight's budgets carry a deadline: the solve ends when its calls have taken gtsp_time_us on
  // the budget's clock, even with work left (the matrix out of cache makes evaluations slow), and
  // says so in a counter; in lockstep (no deadline) only the work counts.
  std::uint64_t charged = 0, capped = 0;
  const std::uint64_t frames_work = solveFrames(1, charged, 0, 0, &capped);
  EXPECT_EQ(capped, 0u);
  // 1 ms a clock reading, 40 ms: about 20 of the solver's polls (it reads the clock twice in one).
  const std::uint64_t frames_timed = solveFrames(1, charged, 1'000, 40'000, &capped);
  EXPECT_EQ(capped, 1u);
  EXPECT_GE(frames_work, 30u);
  EXPECT_GE(frames_timed, 1u);
  EXPECT_LT(frames_timed, frames_work / 2);
  // A time cap longer than the work takes (1 us a reading, 1 s) leaves the solve to its work budget.
  const std::uint64_t frames_slow_clock = solveFrames(1, charged, 1, 1'000'000, &capped);
  EXPECT_EQ(capped, 0u);
  EXPECT_EQ(frames_slow_clock, frames_work);
}

}  // namespace
}  // namespace gatsbi::mission
