// The inspection rule on hand-made cases: each condition failing alone, the own voxel, grazing,
// and the segment walk against a brute-force closed-box intersection.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/inspect/view.hpp"
#include "test/unit/inspect/scene.hpp"

namespace gatsbi::inspect {
namespace {

using map::Face;
using map::VoxelIndex;
using test::VoxelSet;

const VoxelSet kEmpty{};

// Face +x of voxel (0,0,0) at r = 1: centre (1, 0.5, 0.5), normal +x.
const FaceRef kFace{{0, 0, 0}, Face::kPosX};
const Eigen::Vector3d kC(1.0, 0.5, 0.5);

Eigen::Vector3d dirAt(double angle_deg) { return {std::cos(degToRad(angle_deg)), std::sin(degToRad(angle_deg)), 0.0}; }

TEST(InspectFace, GeometryOfFaces) {
  EXPECT_EQ(faceCentre(kFace, 1.0), kC);
  EXPECT_EQ(faceCentre(FaceRef{{2, -3, 4}, Face::kNegZ}, 0.5), Eigen::Vector3d(1.25, -1.25, 2.0));
  EXPECT_EQ(faceNormal(Face::kNegY), Eigen::Vector3d(0, -1, 0));
  EXPECT_STREQ(faceName(Face::kPosZ), "+z");
  EXPECT_STREQ(faceName(Face::kNegX), "-x");
}

TEST(InspectRule, InspectedStraightOn) {
  const ViewModel view;
  const ViewCheck r = checkFaceView(view, 1.0, kFace, kC + 3.0 * Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), kEmpty);
  EXPECT_EQ(r.verdict, ViewVerdict::kInspected);
  EXPECT_DOUBLE_EQ(r.distance_m, 3.0);
  EXPECT_NEAR(r.cone_angle_rad, 0.0, 1e-12);
  EXPECT_NEAR(r.axis_angle_rad, 0.0, 1e-12);
}

TEST(InspectRule, DistanceBandIsInclusive) {
  const ViewModel view;
  const Eigen::Vector3d a = -Eigen::Vector3d::UnitX();
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, kC + 1.9 * Eigen::Vector3d::UnitX(), a, kEmpty).verdict, ViewVerdict::kTooClose);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, kC + 2.0 * Eigen::Vector3d::UnitX(), a, kEmpty).verdict, ViewVerdict::kInspected);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, kC + 5.0 * Eigen::Vector3d::UnitX(), a, kEmpty).verdict, ViewVerdict::kInspected);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, kC + 5.1 * Eigen::Vector3d::UnitX(), a, kEmpty).verdict, ViewVerdict::kTooFar);
}

TEST(InspectRule, ViewingCone) {
  const ViewModel view;  // 20°
  for (double deg : {19.0, -19.5}) {
    const Eigen::Vector3d p = kC + 3.0 * dirAt(deg);
    EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, kC - p, kEmpty).verdict, ViewVerdict::kInspected) << deg;
  }
  for (double deg : {21.0, -20.5, 90.0, 180.0}) {
    const Eigen::Vector3d p = kC + 3.0 * dirAt(deg);
    EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, kC - p, kEmpty).verdict, ViewVerdict::kOutsideCone) << deg;
  }
  // The cone is about the normal in 3D: elevation counts the same.
  const Eigen::Vector3d up(std::cos(degToRad(21.0)), 0.0, std::sin(degToRad(21.0)));
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, kC + 3.0 * up, -up, kEmpty).verdict, ViewVerdict::kOutsideCone);
}

TEST(InspectRule, BandAndConeAloneAgreeWithTheGeometryCheck) {
  // withinBandAndCone is false exactly where checkViewGeometry says too close, too far or outside
  // the cone, on and off the band's ends and the cone's edge, for every face.
  const ViewModel view;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  int inside = 0, outside = 0;
  for (int f = 0; f < 6; ++f) {
    const FaceRef face{{2, -1, 3}, static_cast<Face>(f)};
    const Eigen::Vector3d c = faceCentre(face, 0.5);
    for (int i = 0; i < 20000; ++i) {
      Eigen::Vector3d p = c + Eigen::Vector3d(u(rng), u(rng), u(rng));
      if (i % 4 == 0) p = c + (p - c).normalized() * (i % 8 == 0 ? view.min_m : view.max_m);  // on the band's ends
      const ViewCheck chk = checkViewGeometry(view, 0.5, face, p, c - p + Eigen::Vector3d(0.1, 0.2, -0.3) * u(rng));
      const bool fails = chk.verdict == ViewVerdict::kTooClose || chk.verdict == ViewVerdict::kTooFar || chk.verdict == ViewVerdict::kOutsideCone;
      ASSERT_EQ(withinBandAndCone(view, 0.5, face, p), !fails) << p.transpose() << " face " << f;
      (fails ? outside : inside) += 1;
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 1000);
}

TEST(InspectRule, HalfFieldOfView) {
  const ViewModel view;  // 30°
  const Eigen::Vector3d p = kC + 3.0 * Eigen::Vector3d::UnitX();
  auto axisOff = [](double deg) { return Eigen::Vector3d(-std::cos(degToRad(deg)), 0.0, std::sin(degToRad(deg))); };
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, axisOff(29.0), kEmpty).verdict, ViewVerdict::kInspected);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, axisOff(31.0), kEmpty).verdict, ViewVerdict::kOutsideFov);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, Eigen::Vector3d::UnitX(), kEmpty).verdict, ViewVerdict::kOutsideFov);
  // The axis need not be unit.
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, 7.0 * axisOff(10.0), kEmpty).verdict, ViewVerdict::kInspected);
}

TEST(InspectRule, OccludedByAnotherVoxelButNotByItsOwn) {
  const ViewModel view;
  const Eigen::Vector3d p = kC + 3.0 * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d a = -Eigen::Vector3d::UnitX();
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, a, VoxelSet{{{2, 0, 0}}}).verdict, ViewVerdict::kOccluded);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, a, VoxelSet{{{0, 0, 0}}}).verdict, ViewVerdict::kInspected);
  // Beside the line, not on it.
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, a, VoxelSet{{{0, 0, 0}, {2, 1, 0}, {3, 0, 1}}}).verdict, ViewVerdict::kInspected);
  // The neighbour across the face occupied (face not exposed): never inspected.
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, a, VoxelSet{{{1, 0, 0}}}).verdict, ViewVerdict::kOccluded);
  // The -x face (its centre lies in the own voxel's half-open span): the own voxel still does not block.
  const FaceRef neg{{0, 0, 0}, Face::kNegX};
  const Eigen::Vector3d pn(-3.0, 0.5, 0.5);
  EXPECT_EQ(checkFaceView(view, 1.0, neg, pn, Eigen::Vector3d::UnitX(), VoxelSet{{{0, 0, 0}}}).verdict, ViewVerdict::kInspected);
  EXPECT_EQ(checkFaceView(view, 1.0, neg, pn, Eigen::Vector3d::UnitX(), VoxelSet{{{-2, 0, 0}}}).verdict, ViewVerdict::kOccluded);
  // A camera inside an occupied voxel sees nothing.
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, a, VoxelSet{{{4, 0, 0}}}).verdict, ViewVerdict::kOccluded);
}

TEST(InspectRule, GrazingAnEdgeOrACornerBlocks) {
  ViewModel view;
  view.cone_rad = degToRad(40.0);
  // From (3.5, 1.5, 1.5) the segment to (1, 0.5, 0.5) passes exactly through the x-parallel grid
  // edge at (2.25, 1, 1), shared by voxels (2,0,0) (2,1,0) (2,0,1) (2,1,1).
  const Eigen::Vector3d p(3.5, 1.5, 1.5);
  const Eigen::Vector3d a = kC - p;
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, a, kEmpty).verdict, ViewVerdict::kInspected);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, a, VoxelSet{{{2, 1, 0}}}).verdict, ViewVerdict::kOccluded);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, a, VoxelSet{{{2, 0, 1}}}).verdict, ViewVerdict::kOccluded);
  // Off the edge by 2 cm the segment goes (2,0,0) -> (2,0,1) -> (2,1,1): (2,1,0) no longer blocks.
  const Eigen::Vector3d q(3.5, 1.48, 1.5);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, q, kC - q, VoxelSet{{{2, 1, 0}}}).verdict, ViewVerdict::kInspected);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, q, kC - q, VoxelSet{{{2, 0, 1}}}).verdict, ViewVerdict::kOccluded);
  // The same edge at r = 0.5 with metres that are not exact multiples (rounding within tolerance).
  const double r = 0.1;
  const Eigen::Vector3d pr = p * r, cr = faceCentre(kFace, r);
  ViewModel small = view;
  small.min_m = 0.1;
  EXPECT_EQ(checkFaceView(small, r, kFace, pr, cr - pr, VoxelSet{{{2, 1, 0}}}).verdict, ViewVerdict::kOccluded);
  // Through a grid corner (2, 1, 1): every voxel sharing it blocks.
  const Eigen::Vector3d pc(3.0, 1.5, 1.5);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, pc, kC - pc, kEmpty).verdict, ViewVerdict::kInspected);
  for (const VoxelIndex v : {VoxelIndex{1, 1, 1}, VoxelIndex{2, 0, 0}, VoxelIndex{1, 0, 1}, VoxelIndex{2, 1, 0}}) {
    EXPECT_EQ(checkFaceView(view, 1.0, kFace, pc, kC - pc, VoxelSet{{v}}).verdict, ViewVerdict::kOccluded) << v.i << v.j << v.k;
  }
}

TEST(InspectRule, SegmentInsideAGridPlaneIsBlockedFromBothSides) {
  const Eigen::Vector3d a(0.5, 1.0, 0.5), b(4.5, 1.0, 0.5);
  EXPECT_TRUE(segmentClear(1.0, a, b, nullptr, kEmpty));
  EXPECT_FALSE(segmentClear(1.0, a, b, nullptr, VoxelSet{{{2, 0, 0}}}));
  EXPECT_FALSE(segmentClear(1.0, a, b, nullptr, VoxelSet{{{2, 1, 0}}}));
  EXPECT_TRUE(segmentClear(1.0, a, b, nullptr, VoxelSet{{{2, 2, 0}}}));
  const VoxelIndex skip{2, 0, 0};
  EXPECT_TRUE(segmentClear(1.0, a, b, &skip, VoxelSet{{{2, 0, 0}}}));
}

TEST(InspectRule, BadInput) {
  const ViewModel view;
  const Eigen::Vector3d p = kC + 3.0 * Eigen::Vector3d::UnitX();
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, p, Eigen::Vector3d::Zero(), kEmpty).verdict, ViewVerdict::kBadInput);
  EXPECT_EQ(checkFaceView(view, 1.0, kFace, Eigen::Vector3d(NAN, 0, 0), -Eigen::Vector3d::UnitX(), kEmpty).verdict, ViewVerdict::kBadInput);
  EXPECT_EQ(checkFaceView(view, 0.0, kFace, p, -Eigen::Vector3d::UnitX(), kEmpty).verdict, ViewVerdict::kBadInput);
  ViewModel bad = view;
  bad.max_m = NAN;
  EXPECT_EQ(checkFaceView(bad, 1.0, kFace, p, -Eigen::Vector3d::UnitX(), kEmpty).verdict, ViewVerdict::kBadInput);
  EXPECT_FALSE(segmentClear(1.0, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1e9, 0, 0), nullptr, kEmpty));
}

TEST(InspectRule, ExposedFacesOfAVoxel) {
  const VoxelSet occ{{{0, 0, 0}, {1, 0, 0}, {0, 0, -1}}};
  EXPECT_EQ(exposedFaces(VoxelIndex{0, 0, 0}, occ), static_cast<std::uint8_t>(map::kAllFaces & ~map::faceBit(Face::kPosX) & ~map::faceBit(Face::kNegZ)));
}

// Brute force: the closed segment meets the closed box (inflated by the tolerance) of the voxel.
bool touchesBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const VoxelIndex& v) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector3d d = b - a;
  const double lo[3] = {v.i - kGrazeTolVox, v.j - kGrazeTolVox, v.k - kGrazeTolVox};
  for (int ax = 0; ax < 3; ++ax) {
    const double l = lo[ax], h = lo[ax] + 1.0 + 2 * kGrazeTolVox;
    if (d[ax] == 0.0) {
      if (a[ax] < l || a[ax] > h) return false;
      continue;
    }
    double ta = (l - a[ax]) / d[ax], tb = (h - a[ax]) / d[ax];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

TEST(InspectRule, SegmentWalkEqualsClosedBoxIntersectionBothWays) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> coord(-16, 16);  // quarter-voxel lattice: many exact ties
  std::uniform_real_distribution<double> real(-4.0, 4.0);
  int blocked = 0, clear = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    Eigen::Vector3d a, b;
    if (trial % 2 == 0) {
      a = Eigen::Vector3d(coord(rng), coord(rng), coord(rng)) * 0.25;
      b = Eigen::Vector3d(coord(rng), coord(rng), coord(rng)) * 0.25;
    } else {
      a = Eigen::Vector3d(real(rng), real(rng), real(rng));
      b = Eigen::Vector3d(real(rng), real(rng), real(rng));
    }
    // One occupied voxel near the segment.
    const Eigen::Vector3d m = a + (b - a) * std::uniform_real_distribution<double>(0, 1)(rng);
    const VoxelIndex v{static_cast<std::int32_t>(std::floor(m.x())) + coord(rng) % 2, static_cast<std::int32_t>(std::floor(m.y())) + coord(rng) % 2,
                       static_cast<std::int32_t>(std::floor(m.z())) + coord(rng) % 2};
    const VoxelSet occ{{v}};
    const bool expect = !touchesBox(a, b, v);
    ASSERT_EQ(segmentClear(1.0, a, b, nullptr, occ), expect) << trial;
    ASSERT_EQ(segmentClear(1.0, b, a, nullptr, occ), expect) << trial;
    (expect ? clear : blocked)++;
  }
  EXPECT_GT(blocked, 500);
  EXPECT_GT(clear, 500);
}

TEST(InspectRule, MapOccupancyTreatsUnknownAsConfigured) {
  map::MapConfig c;
  c.resolution_m = 1.0;
  map::SemanticMap m(c);
  const VoxelIndex v{3, 3, 3};
  EXPECT_TRUE(MapOccupancy(m)(v));
  EXPECT_FALSE(MapOccupancy(m, UnknownSpace::kClear)(v));
}

}  // namespace
}  // namespace gatsbi::inspect
