// The SITL baselines on hand-built worlds (a box on a ground plane; two plates with a wall between
// them) and on the smallest built-in scene: safety of stops and legs against the truth, coverage of
// every inspectable voxel, route shape, determinism, SIP's viewpoints and its collision count.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "tools/sitl/baselines/baselines.hpp"

namespace gatsbi::sitl::baselines {
namespace {

constexpr double kClearance = 0.6 + 0.5;  // BaselineOptions defaults

Scene makeScene(std::vector<Triangle> tris, const Vec3& home) {
  Scene s;
  s.name = "test";
  s.source = "hand-built";
  s.world.addTriangles(tris);
  s.world.addGroundPlane(0.0, 20.0);
  s.world.build();
  s.ground_z_m = 0.0;
  s.home_enu_m = home;
  return s;
}

// A 4 m x 3 m x 4 m box standing on the ground.
Scene boxScene() {
  MeshBuilder m;
  m.box(Vec3(0.5, 0.5, 2.0), Vec3(2.0, 1.5, 2.0));
  return makeScene(m.triangles(), Vec3(-9.0, -7.0, 0.0));
}

// Two horizontal plates (one quad each, facing up) 12 m apart and an obstacle wall between them.
Scene platesAndWallScene() {
  MeshBuilder m;
  for (double x : {-6.0, 6.0})
    m.quad(Vec3(x - 1, -1, 1.2), Vec3(x + 1, -1, 1.2), Vec3(x + 1, 1, 1.2), Vec3(x - 1, 1, 1.2));
  m.setTag(SurfaceTag::kObstacle);
  m.box(Vec3(0, 0, 6.0), Vec3(0.5, 12.0, 6.0));
  return makeScene(m.triangles(), Vec3(-6.0, -6.0, 0.0));
}

VoxelGrid truthOf(const Scene& s, double margin_m = 8.0) {
  auto g = VoxelGrid::build(s.world, {.resolution_m = 1.0, .margin_m = margin_m});
  EXPECT_TRUE(g.ok()) << g.error();
  return std::move(*g);
}

// Independent of the library's checker: spheres every 2 cm along the segment, clearance against the
// truth voxels' boxes (a hair less than the vehicle's, for the sampling).
bool segmentClear(const VoxelGrid& truth, const Vec3& a, const Vec3& b, double clearance) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / 0.02)));
  for (int i = 0; i <= n; ++i)
    if (!truth.positionFree(a + (b - a) * (static_cast<double>(i) / n), clearance - 0.01)) return false;
  return true;
}

std::set<VoxelKey> inspectableVoxels(const VoxelGrid& truth) {
  const auto faces = truth.exposedFaces();
  const auto insp = computeInspectable(truth, faces, {.view = ViewParams{}, .clearance_m = kClearance});
  std::set<VoxelKey> out;
  for (std::size_t i = 0; i < faces.size(); ++i)
    if (insp[i].inspectable) out.insert(faces[i].voxel);
  return out;
}

void expectRouteShape(const mission::Route& route, const Vec3& takeoff) {
  ASSERT_GE(route.legs.size(), 2u);
  EXPECT_EQ(route.legs.front().path_enu_m.front(), takeoff);
  for (std::size_t i = 0; i < route.legs.size(); ++i) {
    const auto& leg = route.legs[i];
    ASSERT_GE(leg.path_enu_m.size(), 2u) << "leg " << i;
    EXPECT_EQ(leg.path_enu_m.back(), leg.stop.position_enu_m) << "leg " << i;
    if (i > 0) {
      EXPECT_EQ(leg.path_enu_m.front(), route.legs[i - 1].stop.position_enu_m) << "leg " << i;
    }
    EXPECT_EQ(leg.stop.capture, i + 1 < route.legs.size()) << "leg " << i;
    EXPECT_GE(leg.stop.gimbal_pitch_rad, -M_PI / 2 - 1e-12);
    EXPECT_LE(leg.stop.gimbal_pitch_rad, M_PI / 2 + 1e-12);
  }
  EXPECT_EQ(route.legs.back().stop.position_enu_m, takeoff);
}

void expectSameRoute(const BaselinePlan& a, const BaselinePlan& b) {
  ASSERT_EQ(a.route.legs.size(), b.route.legs.size());
  for (std::size_t i = 0; i < a.route.legs.size(); ++i) {
    const auto& la = a.route.legs[i];
    const auto& lb = b.route.legs[i];
    ASSERT_EQ(la.path_enu_m, lb.path_enu_m) << "leg " << i;
    EXPECT_EQ(la.stop.position_enu_m, lb.stop.position_enu_m);
    EXPECT_EQ(la.stop.yaw_enu_rad, lb.stop.yaw_enu_rad);
    EXPECT_EQ(la.stop.gimbal_pitch_rad, lb.stop.gimbal_pitch_rad);
    EXPECT_EQ(la.stop.capture, lb.stop.capture);
  }
  EXPECT_EQ(a.expected_faces, b.expected_faces);
  EXPECT_EQ(a.report.length_m, b.report.length_m);
  EXPECT_EQ(a.report.gtsp_work_used, b.report.gtsp_work_used);
  EXPECT_EQ(a.report.motion_work_used, b.report.motion_work_used);
}

class OracleOnBox : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(boxScene());
    truth_ = new VoxelGrid(truthOf(*scene_));
    plan_ = new BaselinePlan(planOracleRoute(*scene_, *truth_));
  }
  static void TearDownTestSuite() {
    delete plan_;
    delete truth_;
    delete scene_;
  }
  static Scene* scene_;
  static VoxelGrid* truth_;
  static BaselinePlan* plan_;
};
Scene* OracleOnBox::scene_ = nullptr;
VoxelGrid* OracleOnBox::truth_ = nullptr;
BaselinePlan* OracleOnBox::plan_ = nullptr;

TEST_F(OracleOnBox, PlansARoute) {
  ASSERT_TRUE(plan_->ok()) << toString(plan_->status) << ": " << plan_->detail;
  EXPECT_GT(plan_->report.stops, 0u);
  EXPECT_EQ(plan_->report.stops + 1, plan_->route.legs.size());
  EXPECT_EQ(plan_->report.skipped_stops, 0u);
  EXPECT_EQ(plan_->report.legs_failed, 0u);
  EXPECT_NEAR(plan_->report.length_m, plan_->route.lengthM(), 1e-9);
  EXPECT_GT(plan_->report.length_m, 0.0);
}

TEST_F(OracleOnBox, StartsAndEndsAtTheTakeoffPoint) {
  ASSERT_TRUE(plan_->ok());
  expectRouteShape(plan_->route, takeoffPoint(*scene_, BaselineOptions{}));
}

TEST_F(OracleOnBox, EveryStopIsCollisionFree) {
  ASSERT_TRUE(plan_->ok());
  for (const auto& leg : plan_->route.legs) EXPECT_TRUE(truth_->positionFree(leg.stop.position_enu_m, kClearance));
}

TEST_F(OracleOnBox, EveryLegSegmentIsCollisionFree) {
  ASSERT_TRUE(plan_->ok());
  const VoxelGrid wide = truthOf(*scene_, 16.0);  // holds the take-off point and the ground around it
  std::size_t segments = 0;
  for (const auto& leg : plan_->route.legs)
    for (std::size_t i = 1; i < leg.path_enu_m.size(); ++i, ++segments)
      EXPECT_TRUE(segmentClear(wide, leg.path_enu_m[i - 1], leg.path_enu_m[i], kClearance))
          << leg.path_enu_m[i - 1].transpose() << " -> " << leg.path_enu_m[i].transpose();
  EXPECT_GT(segments, plan_->route.legs.size() - 1);
  EXPECT_EQ(plan_->report.unsafe_legs, 0u);
  EXPECT_EQ(plan_->report.collisions, 0u);
}

TEST_F(OracleOnBox, ExpectsEveryInspectableVoxel) {
  ASSERT_TRUE(plan_->ok());
  const std::set<VoxelKey> insp = inspectableVoxels(*truth_);
  ASSERT_FALSE(insp.empty());
  const std::set<VoxelKey> seen(plan_->expected_voxels.begin(), plan_->expected_voxels.end());
  for (const VoxelKey& v : insp) EXPECT_TRUE(seen.count(v) != 0) << v.i << " " << v.j << " " << v.k;
  EXPECT_EQ(plan_->report.inspectable_voxels, insp.size());
  EXPECT_EQ(plan_->report.expected_inspectable_voxels, insp.size());
  EXPECT_EQ(plan_->report.unreachable_voxels, 0u);
  // The expected faces are the rule at the stops, as anyone can recompute them.
  EXPECT_EQ(expectedFaces(*truth_, plan_->route, ViewParams{}), plan_->expected_faces);
}

TEST_F(OracleOnBox, IsDeterministic) {
  ASSERT_TRUE(plan_->ok());
  const BaselinePlan again = planOracleRoute(*scene_, *truth_);
  ASSERT_TRUE(again.ok());
  expectSameRoute(*plan_, again);
}

TEST_F(OracleOnBox, SetCoverTspAlsoCoversEverything) {
  BaselineOptions o;
  o.oracle_solve = OracleSolve::kSetCoverTsp;
  const BaselinePlan p = planOracleRoute(*scene_, *truth_, o);
  ASSERT_TRUE(p.ok()) << p.detail;
  expectRouteShape(p.route, takeoffPoint(*scene_, o));
  EXPECT_EQ(p.report.expected_inspectable_voxels, inspectableVoxels(*truth_).size());
}

// Capture stop positions, sorted.
std::vector<Vec3> stopPositions(const BaselinePlan& p) {
  std::vector<Vec3> out;
  for (std::size_t i = 0; i + 1 < p.route.legs.size(); ++i) out.push_back(p.route.legs[i].stop.position_enu_m);
  std::sort(out.begin(), out.end(), [](const Vec3& a, const Vec3& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  return out;
}

// Front normals only (SipViewpoints::kNormal): each stop on its triangle's normal.
TEST(SipBaseline, OneViewpointPerKeptTriangleAimedAtItsCentroid) {
  const Scene scene = boxScene();
  const VoxelGrid truth = truthOf(scene);
  BaselineOptions o;
  o.sip_viewpoints = SipViewpoints::kNormal;
  const BaselinePlan p = planSipRoute(scene, truth, o);
  ASSERT_TRUE(p.ok()) << p.detail;
  expectRouteShape(p.route, takeoffPoint(scene, o));
  const std::size_t tris = scene.world.countTagged(SurfaceTag::kInfrastructure);
  EXPECT_EQ(tris, 12u);
  EXPECT_EQ(p.report.viewpoints + p.report.skipped_viewpoints, tris);
  EXPECT_EQ(p.report.skipped_inside_or_below, 2u);  // the bottom face's two triangles look into the ground
  EXPECT_EQ(p.report.stops + p.report.skipped_stops, p.report.viewpoints);
  EXPECT_EQ(p.report.stops, p.report.viewpoints);
  // Every stop is the viewpoint of exactly one triangle, each triangle at most once.
  std::vector<int> used(scene.world.triangles().size(), 0);
  const double standoff = 0.5 * (o.view.min_m + o.view.max_m);
  for (std::size_t li = 0; li + 1 < p.route.legs.size(); ++li) {
    const auto& stop = p.route.legs[li].stop;
    int match = -1;
    for (std::size_t t = 0; t < scene.world.triangles().size(); ++t) {
      const Triangle& tri = scene.world.triangles()[t];
      if (tri.tag != SurfaceTag::kInfrastructure) continue;
      const Vec3 c = (tri.a_enu_m + tri.b_enu_m + tri.c_enu_m) / 3.0;
      if ((c + standoff * tri.normal() - stop.position_enu_m).norm() < 1e-9) {
        match = static_cast<int>(t);
        // Aimed at the centroid.
        const Vec3 axis = inspect::opticalAxis(stop.yaw_enu_rad, stop.gimbal_pitch_rad);
        EXPECT_GT(axis.dot((c - stop.position_enu_m).normalized()), std::cos(1e-6));
      }
    }
    ASSERT_GE(match, 0) << "stop " << li << " is no triangle's viewpoint";
    EXPECT_EQ(++used[static_cast<std::size_t>(match)], 1);
  }
  // Nothing but the box and the ground: SIP's legs are safe here.
  EXPECT_EQ(p.report.collisions, 0u);
  const BaselinePlan again = planSipRoute(scene, truth, o);
  expectSameRoute(p, again);
  // The default also looks inside the cone: the side walls' lower triangles, too low for their
  // normal point (ground layer + clearance), get raised points; the rest stay where they were.
  const BaselinePlan wide = planSipRoute(scene, truth);
  ASSERT_TRUE(wide.ok()) << wide.detail;
  EXPECT_GT(wide.report.viewpoints, p.report.viewpoints);
  EXPECT_EQ(wide.report.viewpoints, p.report.viewpoints + wide.report.sip_tilted + wide.report.sip_back_normal);
  EXPECT_GE(wide.report.expected_inspectable_voxels, p.report.expected_inspectable_voxels);
  const std::vector<Vec3> narrow_stops = stopPositions(p), wide_stops = stopPositions(wide);
  EXPECT_TRUE(std::includes(wide_stops.begin(), wide_stops.end(), narrow_stops.begin(), narrow_stops.end(),
                            [](const Vec3& a, const Vec3& b) {
                              return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
                            }));
  expectSameRoute(wide, planSipRoute(scene, truth));
}

// meshFlat (the shared apartment mesh) in miniature: a 6 m x 6 m x 3 m shell whose triangles are
// wound to face its inside, as an indoor model's are. Inside there is no room for the vehicle
// (ground layer + clearance reaches the ceiling's voxels), so SIP's front-normal points are all
// unusable; the outside of the walls, at the centroids' height, is below the lowest altitude.
std::vector<Triangle> shellTriangles(bool wound_inward) {
  MeshBuilder m;
  m.box(Vec3(0.5, 0.5, 1.7), Vec3(3.0, 3.0, 1.5));
  std::vector<Triangle> tris = m.triangles();
  if (wound_inward)
    for (Triangle& t : tris) std::swap(t.b_enu_m, t.c_enu_m);
  return tris;
}


TEST(SipBaseline, InwardWoundMeshIsViewedFromItsOpenSide) {
  const Scene inward = makeScene(shellTriangles(true), Vec3(-9.0, -7.0, 0.0));
  const VoxelGrid truth = truthOf(inward);
  ASSERT_FALSE(inspectableVoxels(truth).empty());
  const BaselineOptions o;
  const double standoff = 0.5 * (o.view.min_m + o.view.max_m);

  // SIP on the front normals only: what meshFlat got.
  BaselineOptions normal_only;
  normal_only.sip_viewpoints = SipViewpoints::kNormal;
  const BaselinePlan refused = planSipRoute(inward, truth, normal_only);
  EXPECT_EQ(refused.status, BaselineStatus::kNothingInspectable);
  EXPECT_NE(refused.detail.find("every SIP viewpoint was skipped"), std::string::npos) << refused.detail;
  EXPECT_EQ(refused.report.skipped_viewpoints, 12u);
  EXPECT_EQ(refused.report.viewpoints, 0u);

  // Within the incidence cone, either side: the roof from above, the walls from outside.
  const BaselinePlan p = planSipRoute(inward, truth, o);
  ASSERT_TRUE(p.ok()) << toString(p.status) << ": " << p.detail;
  expectRouteShape(p.route, takeoffPoint(inward, o));
  EXPECT_EQ(p.report.viewpoints, 10u);  // all but the floor, whose far side is the ground
  EXPECT_EQ(p.report.skipped_inside_or_below, 2u);
  EXPECT_EQ(p.report.sip_back_normal + p.report.sip_tilted, p.report.viewpoints);
  EXPECT_GT(p.report.sip_tilted, 0u);  // the walls' lower triangles: raised inside the cone
  EXPECT_EQ(p.report.skipped_stops, 0u);
  EXPECT_GT(p.report.expected_inspectable_voxels, 0u);
  // Each stop: the band's middle from one triangle's centroid, on its open (outer) side, inside
  // the cone around that side's normal, aimed at the centroid, and free against the truth.
  const std::vector<Triangle>& outward = shellTriangles(false);
  for (std::size_t li = 0; li + 1 < p.route.legs.size(); ++li) {
    const auto& stop = p.route.legs[li].stop;
    EXPECT_TRUE(truth.positionFree(stop.position_enu_m, kClearance)) << stop.position_enu_m.transpose();
    const Vec3 axis = inspect::opticalAxis(stop.yaw_enu_rad, stop.gimbal_pitch_rad);
    bool matched = false;
    for (const Triangle& t : outward) {
      const Vec3 c = (t.a_enu_m + t.b_enu_m + t.c_enu_m) / 3.0;
      const Vec3 d = stop.position_enu_m - c;
      if (std::abs(d.norm() - standoff) > 1e-9 || d.normalized().dot(t.normal()) < std::cos(o.view.cone_rad) - 1e-12)
        continue;
      if (axis.dot(-d.normalized()) < std::cos(1e-6)) continue;
      matched = true;
    }
    EXPECT_TRUE(matched) << "stop " << li << " at " << stop.position_enu_m.transpose();
  }
  // The winding does not matter: the same shell wound outward gets the same viewpoints.
  const Scene out_scene = makeScene(shellTriangles(false), Vec3(-9.0, -7.0, 0.0));
  const BaselinePlan out_plan = planSipRoute(out_scene, truthOf(out_scene), o);
  ASSERT_TRUE(out_plan.ok()) << out_plan.detail;
  EXPECT_EQ(stopPositions(out_plan), stopPositions(p));
  EXPECT_EQ(out_plan.report.sip_back_normal, 0u);
}

// A closed hollow box (8 m cube, outward): the floor's far side is the inside, free air for the
// planner's infrastructure-only map, but inside the mesh: no viewpoint there. A 1 m slab 3 m up:
// its underside's normal point is below the ground, its far side above the slab, where the
// underside is out of view: no viewpoint there either.
TEST(SipBaseline, NoViewpointInsideOrThroughTheMesh) {
  MeshBuilder m;
  m.box(Vec3(0.5, 0.5, 4.0), Vec3(4.0, 4.0, 4.0));
  const Scene scene = makeScene(m.triangles(), Vec3(-12.0, -9.0, 0.0));
  const VoxelGrid truth = truthOf(scene);
  const BaselinePlan p = planSipRoute(scene, truth);
  ASSERT_TRUE(p.ok()) << p.detail;
  EXPECT_EQ(p.report.viewpoints, 10u);
  EXPECT_EQ(p.report.skipped_inside_or_below, 2u);
  EXPECT_EQ(p.report.sip_back_normal + p.report.sip_tilted, 0u);
  for (const auto& leg : p.route.legs) {
    const Vec3& q = leg.stop.position_enu_m;
    EXPECT_FALSE(q.x() > -3.5 && q.x() < 4.5 && q.y() > -3.5 && q.y() < 4.5 && q.z() < 8.0) << q.transpose();
  }

  MeshBuilder slab;
  slab.box(Vec3(0.5, 0.5, 3.5), Vec3(4.0, 4.0, 0.5));
  const Scene slab_scene = makeScene(slab.triangles(), Vec3(-12.0, -9.0, 0.0));
  const BaselinePlan sp = planSipRoute(slab_scene, truthOf(slab_scene));
  ASSERT_TRUE(sp.ok()) << sp.detail;
  EXPECT_EQ(sp.report.viewpoints, 10u);
  EXPECT_EQ(sp.report.skipped_inside_or_below, 2u);
  EXPECT_EQ(sp.report.sip_back_normal + sp.report.sip_tilted, 0u);
}

// The TSP takes every viewpoint (its capacity follows their number, not max_gtsp_vertices, the
// oracle's pool cap); sip_max_viewpoints bounds its memory, with a reason.
TEST(SipBaseline, TspCapacityFollowsTheViewpoints) {
  const Scene scene = boxScene();
  const VoxelGrid truth = truthOf(scene);
  BaselineOptions o;
  o.max_gtsp_vertices = 2;
  const BaselinePlan p = planSipRoute(scene, truth, o);
  ASSERT_TRUE(p.ok()) << p.detail;
  EXPECT_EQ(p.report.viewpoints, 10u);
  EXPECT_EQ(p.report.gtsp_vertices, 11u);
  EXPECT_EQ(p.report.stops, 10u);
  o.sip_max_viewpoints = 9;
  const BaselinePlan capped = planSipRoute(scene, truth, o);
  EXPECT_EQ(capped.status, BaselineStatus::kTooLarge);
  EXPECT_NE(capped.detail.find("10 SIP viewpoints exceed sip_max_viewpoints 9"), std::string::npos) << capped.detail;
  o.sip_max_viewpoints = 0;
  EXPECT_EQ(planSipRoute(scene, truth, o).status, BaselineStatus::kInvalidOptions);
}

TEST(SipBaseline, CountsLegsThroughObstaclesItDoesNotKnow) {
  const Scene scene = platesAndWallScene();
  const VoxelGrid truth = truthOf(scene);
  const BaselinePlan sip = planSipRoute(scene, truth);
  ASSERT_TRUE(sip.ok()) << sip.detail;
  EXPECT_EQ(sip.report.viewpoints, 4u);
  EXPECT_EQ(sip.report.stops, 4u);
  // Out over the wall to the far plate and back: at least the crossing leg and the way home.
  EXPECT_GE(sip.report.collisions, 2u);
  EXPECT_GE(sip.report.unsafe_legs, sip.report.collisions);
  std::size_t crossing = 0;
  for (const auto& leg : sip.route.legs)
    for (std::size_t i = 1; i < leg.path_enu_m.size(); ++i)
      if (segmentTouchesState(truth, leg.path_enu_m[i - 1], leg.path_enu_m[i], VoxelState::kObstacle)) ++crossing;
  EXPECT_GE(crossing, 2u);
  // The oracle knows the wall: it flies over it, and sees both plates.
  const BaselinePlan oracle = planOracleRoute(scene, truth);
  ASSERT_TRUE(oracle.ok()) << oracle.detail;
  EXPECT_EQ(oracle.report.collisions, 0u);
  EXPECT_EQ(oracle.report.unsafe_legs, 0u);
  EXPECT_EQ(oracle.report.expected_inspectable_voxels, inspectableVoxels(truth).size());
  EXPECT_LT(sip.report.expected_inspectable_voxels, oracle.report.expected_inspectable_voxels);
}

TEST(SegmentTouchesState, FindsTheVoxelsOnTheLine) {
  const Scene scene = platesAndWallScene();
  const VoxelGrid truth = truthOf(scene);
  EXPECT_TRUE(segmentTouchesState(truth, Vec3(-5, 0.3, 4), Vec3(5, 0.3, 4), VoxelState::kObstacle));
  EXPECT_FALSE(segmentTouchesState(truth, Vec3(-5, 0.3, 4), Vec3(-2, 0.3, 4), VoxelState::kObstacle));
  EXPECT_TRUE(segmentTouchesState(truth, Vec3(-6, 0.3, 4), Vec3(-6, 0.3, 0.5), VoxelState::kInfrastructure));
}

TEST(Baselines, ErrorsAreValues) {
  const Scene box = boxScene();
  const VoxelGrid truth = truthOf(box);
  Scene empty;
  EXPECT_EQ(planOracleRoute(empty, truth).status, BaselineStatus::kEmptyWorld);
  EXPECT_EQ(planSipRoute(empty, truth).status, BaselineStatus::kEmptyWorld);

  // Only the ground: nothing to inspect.
  MeshBuilder none(SurfaceTag::kObstacle);
  none.box(Vec3(0, 0, 1), Vec3(1, 1, 1));
  const Scene ground_only = makeScene(none.triangles(), Vec3(-8, -8, 0));
  const VoxelGrid ground_truth = truthOf(ground_only);
  EXPECT_EQ(planOracleRoute(ground_only, ground_truth).status, BaselineStatus::kNoInfrastructure);
  EXPECT_EQ(planSipRoute(ground_only, ground_truth).status, BaselineStatus::kNoInfrastructure);

  BaselineOptions bad;
  bad.view.min_m = 6.0;  // above max_m
  EXPECT_EQ(planOracleRoute(box, truth, bad).status, BaselineStatus::kInvalidOptions);
  EXPECT_EQ(planSipRoute(box, truth, bad).status, BaselineStatus::kInvalidOptions);
  bad = {};
  bad.gtsp_work_units = 0;
  EXPECT_EQ(planOracleRoute(box, truth, bad).status, BaselineStatus::kInvalidOptions);

  BaselineOptions inside;
  inside.takeoff_enu_m = Vec3(0.5, 0.5, 2.0);  // in the box
  const BaselinePlan blocked = planOracleRoute(box, truth, inside);
  EXPECT_EQ(blocked.status, BaselineStatus::kTakeoffBlocked);
  EXPECT_FALSE(blocked.detail.empty());
  EXPECT_TRUE(blocked.route.legs.empty());
  EXPECT_EQ(planSipRoute(box, truth, inside).status, BaselineStatus::kTakeoffBlocked);
  EXPECT_STREQ(toString(BaselineStatus::kTakeoffBlocked), "take-off point blocked");
}

// The smallest built-in scene, end to end with a smaller GTSP budget.
TEST(Baselines, SiloOracleIsSafeAndCoversWhatIsReachable) {
  auto scene = buildScene("silo", {.seed = 1});
  ASSERT_TRUE(scene.ok()) << scene.error();
  const VoxelGrid truth = truthOf(*scene);
  BaselineOptions o;
  o.gtsp_work_units = 1'000'000;
  const BaselinePlan p = planOracleRoute(*scene, truth, o);
  ASSERT_TRUE(p.ok()) << p.detail;
  expectRouteShape(p.route, takeoffPoint(*scene, o));
  EXPECT_EQ(p.report.unsafe_legs, 0u);
  EXPECT_EQ(p.report.collisions, 0u);
  EXPECT_EQ(p.report.skipped_stops, 0u);
  // Everything inspectable is expected except what only closed pockets see.
  EXPECT_EQ(p.report.expected_inspectable_voxels + p.report.unreachable_voxels, inspectableVoxels(truth).size());
  const VoxelGrid wide = truthOf(*scene, 22.0);
  for (const auto& leg : p.route.legs)
    for (std::size_t i = 1; i < leg.path_enu_m.size(); ++i)
      ASSERT_TRUE(segmentClear(wide, leg.path_enu_m[i - 1], leg.path_enu_m[i], kClearance));
}

}  // namespace
}  // namespace gatsbi::sitl::baselines
