// Candidate generation on a mapped wall scene: every candidate satisfies the rule from its own
// pose, respects clearance, cap and blacklist; farthest-point spread; determinism and resumability.
#include <algorithm>
#include <cstdio>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "core/inspect/viewpoints.hpp"
#include "test/unit/inspect/planning_fixture.hpp"

namespace gatsbi::inspect {
namespace {

using test::kVehicle;
using test::runToDone;
using test::sharedWallMap;
using test::wallConfig;

class Candidates : public ::testing::TestWithParam<double> {};

TEST_P(Candidates, EveryCandidateSatisfiesTheRuleClearanceAndCap) {
  const double r = GetParam();
  const map::SemanticMap& m = sharedWallMap(r);
  const CandidateConfig cfg = wallConfig(r, 6);
  ViewpointGenerator g(cfg);
  runToDone(g, m);
  ASSERT_GT(g.voxels().size(), 10u);
  ASSERT_GT(g.keptPairCount(), 50u);
  const MapOccupancy occ(m);
  std::size_t with = 0;
  for (const FaceCandidates& f : g.faces()) {
    EXPECT_LE(f.pair_count, cfg.max_per_face);
    std::set<PositionKey> seen;
    for (std::int32_t k = f.pair_begin; k < f.pair_begin + f.pair_count; ++k) {
      const ViewPair& p = g.pairs()[static_cast<std::size_t>(k)];
      const CandidatePosition& pos = g.positions()[static_cast<std::size_t>(p.position)];
      const Eigen::Vector3d q = g.positionEnuM(p.position);
      EXPECT_EQ(m.label(pos.index), map::Label::kFree);
      EXPECT_TRUE(m.isKnownFree(q, cfg.clearance_m));
      EXPECT_TRUE(pos.kept);
      if (isPolarKey(pos.key)) {
        // A polar sample's key names its face's voxel; the position lies in some free voxel.
        EXPECT_EQ(voxelOfKey(pos.key), f.ref.voxel);
        EXPECT_EQ(map::indexAt(q, r), std::optional<map::VoxelIndex>(pos.index));
      } else {
        EXPECT_EQ(pos.key, positionKey(pos.index, halfStepsOfKey(pos.key)));
        EXPECT_EQ(voxelOfKey(pos.key), pos.index);
      }
      EXPECT_TRUE(seen.insert(pos.key).second) << "a position twice for one face";
      // The exact rule, from the pose rebuilt from the stored yaw and pitch.
      const Eigen::Vector3d axis = opticalAxis(p.pose.yaw_enu_rad, p.pose.pitch_rad);
      const ViewCheck chk = checkFaceView(cfg.view, r, f.ref, q, axis, occ);
      EXPECT_EQ(chk.verdict, ViewVerdict::kInspected) << toString(chk.verdict);
      // And with the planning margin.
      EXPECT_TRUE(checkViewGeometry(cfg.view.shrunk(cfg.margin_distance_m, cfg.margin_cone_rad, cfg.margin_fov_rad), r, f.ref, q, axis).inspected());
      EXPECT_NEAR(p.distance_m, chk.distance_m, 1e-5);
    }
    if (f.pair_count > 0) ++with;
  }
  EXPECT_GT(with, g.faces().size() / 3);
  // Uninspectable voxels are exactly those with no candidate.
  std::size_t none = 0;
  for (const VoxelCandidates& v : g.voxels()) {
    EXPECT_TRUE(v.processed);
    none += v.candidates == 0;
  }
  EXPECT_EQ(none, g.uninspectableCount());
}

TEST_P(Candidates, CapKeepsAFarthestPointPrefix) {
  const double r = GetParam();
  const map::SemanticMap& m = sharedWallMap(r);
  ViewpointGenerator big(wallConfig(r, 12));
  ViewpointGenerator small(wallConfig(r, 3));
  runToDone(big, m);
  runToDone(small, m);
  ASSERT_EQ(big.faces().size(), small.faces().size());
  for (std::size_t f = 0; f < big.faces().size(); ++f) {
    const FaceCandidates& fb = big.faces()[f];
    const FaceCandidates& fs = small.faces()[f];
    ASSERT_EQ(fs.pair_count, std::min(fb.pair_count, 3));
    for (std::int32_t k = 0; k < fs.pair_count; ++k) {
      const auto& pb = big.pairs()[static_cast<std::size_t>(fb.pair_begin + k)];
      const auto& ps = small.pairs()[static_cast<std::size_t>(fs.pair_begin + k)];
      EXPECT_EQ(big.positions()[static_cast<std::size_t>(pb.position)].key, small.positions()[static_cast<std::size_t>(ps.position)].key);
    }
    // Spread: each pick after the first is at least as far from the earlier ones as any later pick.
    for (std::int32_t k = 2; k < fb.pair_count; ++k) {
      auto q = [&](std::int32_t i) { return big.positionEnuM(big.pairs()[static_cast<std::size_t>(fb.pair_begin + i)].position); };
      auto minDist = [&](std::int32_t i, std::int32_t upto) {
        double d = 1e9;
        for (std::int32_t j = 0; j < upto; ++j) d = std::min(d, (q(i) - q(j)).norm());
        return d;
      };
      EXPECT_GE(minDist(k - 1, k - 1) + 1e-9, minDist(k, k - 1));
    }
  }
}

TEST_P(Candidates, BlacklistedPositionsAreNeverOffered) {
  const double r = GetParam();
  const map::SemanticMap& m = sharedWallMap(r);
  ViewpointGenerator g(wallConfig(r, 6));
  runToDone(g, m);
  ViewpointBlacklist bl(256);
  for (std::size_t k = 0; k < g.keptPairCount() && bl.size() < 40; k += 3) {
    EXPECT_TRUE(bl.add(g.positions()[static_cast<std::size_t>(g.pairs()[k].position)].key));
  }
  ViewpointGenerator h(wallConfig(r, 6));
  runToDone(h, m, &bl);
  EXPECT_GT(h.counters().blacklisted, 0u);
  for (std::size_t k = 0; k < h.pairs().size(); ++k) {
    EXPECT_FALSE(bl.contains(h.positions()[static_cast<std::size_t>(h.pairs()[k].position)].key));
  }
  EXPECT_GT(h.keptPairCount(), 0u);
}

TEST_P(Candidates, ABlocksLatticeEntryTakesEveryLatticePositionInItsBlockOut) {
  // latticeRegionKey: all voxel centres (and half-lattice points) in one 4 x 4 x 4-voxel block go;
  // positions in other blocks stay.
  const double r = GetParam();
  const map::SemanticMap& m = sharedWallMap(r);
  ViewpointGenerator g(wallConfig(r, 6));
  runToDone(g, m);
  ASSERT_GT(g.keptPairCount(), 0u);
  const PositionKey first = g.positions()[static_cast<std::size_t>(g.pairs()[0].position)].key;
  const map::VoxelIndex block = regionOf(voxelOfKey(first));
  std::size_t inside = 0, outside = 0;
  for (const CandidatePosition& pos : g.positions()) {
    if (!pos.kept) continue;
    (regionOf(voxelOfKey(pos.key)) == block ? inside : outside) += 1;
  }
  ASSERT_GT(inside, 0u);
  ASSERT_GT(outside, 0u) << "the wall's candidates span more than one block";
  ViewpointBlacklist bl(16);
  ASSERT_TRUE(bl.add(latticeRegionKey(voxelOfKey(first))));
  ViewpointGenerator h(wallConfig(r, 6));
  runToDone(h, m, &bl);
  EXPECT_GE(h.counters().blacklisted, inside);
  std::size_t kept = 0;
  for (const CandidatePosition& pos : h.positions()) {
    if (!pos.kept) continue;
    ++kept;
    EXPECT_NE(regionOf(voxelOfKey(pos.key)), block) << "a position in the blacklisted block was offered";
  }
  EXPECT_GT(kept, 0u);
  // The entry is no position's own key, nor a half-lattice block's or a polar region's.
  EXPECT_NE(latticeRegionKey(voxelOfKey(first)), first);
  EXPECT_NE(latticeRegionKey(voxelOfKey(first)), halfLatticeBlockKey(first));
  EXPECT_NE(latticeRegionKey(voxelOfKey(first)), polarRegionKey(voxelOfKey(first)));
  EXPECT_FALSE(isPolarKey(latticeRegionKey(voxelOfKey(first))));
}

TEST_P(Candidates, DeterministicAndResumableUnderAnyBudget) {
  const double r = GetParam();
  const map::SemanticMap& m = sharedWallMap(r);
  ViewpointGenerator a(wallConfig(r, 5));
  runToDone(a, m);
  ViewpointGenerator b(wallConfig(r, 5));
  ASSERT_EQ(b.begin(m, kVehicle), BeginStatus::kOk);
  int calls = 0;
  std::size_t processed_before = 0;
  while (!b.done() && calls < 1000000) {
    exec::Budget tiny = exec::Budget::work(1);
    b.step(tiny);
    ++calls;
    // Anytime: the processed part only grows, one unit per call.
    std::size_t processed = 0;
    for (const auto& v : b.voxels()) processed += v.processed;
    EXPECT_GE(processed, processed_before);
    processed_before = processed;
  }
  ASSERT_TRUE(b.done());
  EXPECT_GT(calls, static_cast<int>(a.voxels().size()));
  auto sig = [](const ViewpointGenerator& g) {
    std::vector<std::tuple<PositionKey, std::int32_t, double, double>> s;
    for (const auto& p : g.pairs()) s.emplace_back(g.positions()[static_cast<std::size_t>(p.position)].key, p.face, p.pose.yaw_enu_rad, p.pose.pitch_rad);
    for (const auto& sh : g.shots()) s.emplace_back(g.positions()[static_cast<std::size_t>(sh.position)].key, -sh.member_count, sh.pose.yaw_enu_rad, sh.pose.pitch_rad);
    return s;
  };
  EXPECT_EQ(sig(a), sig(b));
}

TEST_P(Candidates, ShotsInspectEveryFaceTheyClaim) {
  const double r = GetParam();
  const map::SemanticMap& m = sharedWallMap(r);
  const CandidateConfig cfg = wallConfig(r, 4);
  ViewpointGenerator g(cfg);
  runToDone(g, m);
  ASSERT_GT(g.shots().size(), 0u);
  EXPECT_GT(g.counters().cover_pairs, 0u);
  const MapOccupancy occ(m);
  std::size_t multi = 0;
  for (const Shot& s : g.shots()) {
    const Eigen::Vector3d q = g.positionEnuM(s.position);
    ASSERT_GT(s.member_count, 0);
    for (std::int32_t pi : g.shotMembers(s)) {
      const ViewPair& p = g.pairs()[static_cast<std::size_t>(pi)];
      EXPECT_EQ(p.position, s.position);
      EXPECT_TRUE(checkFaceView(cfg.view, r, g.faces()[static_cast<std::size_t>(p.face)].ref, q, s.pose.axis_enu, occ).inspected());
    }
    multi += s.voxel_count > 1;
  }
  EXPECT_GT(multi, g.shots().size() / 4) << "shared viewpoints should see several voxels";
  // Every kept pair has a home shot; every voxel with candidates is covered by some shot.
  for (std::size_t k = 0; k < g.keptPairCount(); ++k) EXPECT_GE(g.homeShot(static_cast<std::int32_t>(k)), 0);
  for (const VoxelCandidates& v : g.voxels()) EXPECT_EQ(v.candidates > 0, v.shot_count > 0);
}

TEST_P(Candidates, APositionMarginKeepsEveryShotValidFromAnywhereInItsBall) {
  // The executive captures within mission.capture_tolerance_m of the viewpoint: with that margin,
  // every face a shot claims passes the geometric rule from any point of the ball (sampled on its
  // surface and at its centre), with the same optical axis.
  const double r = GetParam();
  const map::SemanticMap& m = sharedWallMap(r);
  CandidateConfig cfg = wallConfig(r, 4);
  cfg.margin_distance_m = 0.0;
  cfg.margin_cone_rad = 0.0;
  cfg.margin_fov_rad = 0.0;
  cfg.margin_position_m = 0.15;
  ViewpointGenerator g(cfg);
  runToDone(g, m);
  ASSERT_GT(g.shots().size(), 0u);
  std::size_t faces_checked = 0;
  for (const Shot& s : g.shots()) {
    const Eigen::Vector3d q = g.positionEnuM(s.position);
    for (std::int32_t pi : g.shotMembers(s)) {
      const ViewPair& p = g.pairs()[static_cast<std::size_t>(pi)];
      const FaceRef& face = g.faces()[static_cast<std::size_t>(p.face)].ref;
      for (int k = 0; k < 27; ++k) {
        Eigen::Vector3d d((k % 3) - 1.0, ((k / 3) % 3) - 1.0, (k / 9) - 1.0);
        if (k == 13) d = Eigen::Vector3d::UnitX();  // the centre is checked below
        const Eigen::Vector3d off = q + d.normalized() * cfg.margin_position_m;
        EXPECT_TRUE(checkViewGeometry(cfg.view, r, face, off, s.pose.axis_enu).inspected()) << k;
      }
      EXPECT_TRUE(checkViewGeometry(cfg.view, r, face, q, s.pose.axis_enu).inspected());
      ++faces_checked;
    }
  }
  EXPECT_GT(faces_checked, 20u);
  // And a margin costs candidate cells: a wider one lets fewer pass the geometry.
  CandidateConfig wide = cfg;
  wide.margin_position_m = 0.5;
  ViewpointGenerator h(wide);
  runToDone(h, m);
  EXPECT_LT(h.counters().cells_geometric, g.counters().cells_geometric);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, Candidates, ::testing::Values(1.0, 0.5));

TEST(CandidatesSpecial, TheGroundsVoxelLayerKeepsItsClearanceBeforeItIsMapped) {
  // A ground plane at z = 1.2 (the wall scene maps none) lies in voxel layer 1. With the layer
  // counted occupied, no kept position is within the clearance of its top (z = 2); without it the
  // map alone decides and some are.
  const map::SemanticMap& m = sharedWallMap(1.0);
  const auto lowest = [&](bool ground_layer) {
    CandidateConfig cfg = wallConfig(1.0, 6);
    cfg.ground_z_m = 1.2;
    cfg.ground_layer_occupied = ground_layer;
    ViewpointGenerator g(cfg);
    runToDone(g, m);
    EXPECT_GT(g.keptPairCount(), 0u);
    double z_min = 1e9;
    for (const ViewPair& p : g.pairs()) z_min = std::min(z_min, g.positionEnuM(p.position).z());
    return z_min;
  };
  const double clearance = wallConfig(1.0, 6).clearance_m;
  EXPECT_GE(lowest(true), 2.0 + clearance);
  EXPECT_LT(lowest(false), 2.0 + clearance);
}

TEST(CandidatesSpecial, UpFacingCameraCannotSeeAWallAboveTheGround) {
  const map::SemanticMap& m = sharedWallMap(1.0);
  CandidateConfig cfg = wallConfig(1.0, 4);
  cfg.camera.mount = Mount::kUp;
  ViewpointGenerator g(cfg);
  runToDone(g, m);
  EXPECT_GT(g.voxels().size(), 0u);
  EXPECT_EQ(g.uninspectableCount(), g.voxels().size());
  EXPECT_EQ(g.keptPairCount(), 0u);
}

TEST(CandidatesSpecial, ForwardCameraSeesTheWallsFrontNotItsTop) {
  const map::SemanticMap& m = sharedWallMap(1.0);
  CandidateConfig cfg = wallConfig(1.0, 4);
  cfg.camera.mount = Mount::kForward;
  ViewpointGenerator g(cfg);
  runToDone(g, m);
  std::size_t front = 0, top = 0;
  for (const FaceCandidates& f : g.faces()) {
    if (f.ref.face == map::Face::kNegX) front += f.pair_count;
    if (f.ref.face == map::Face::kPosZ) top += f.pair_count;
  }
  EXPECT_GT(front, 0u);
  EXPECT_EQ(top, 0u);
}

// The wall with a band of 2.1-2.4 m and no margins, both fallbacks off: voxel centres alone.
CandidateConfig narrowBandWallConfig() {
  CandidateConfig cfg = wallConfig(1.0, 4);
  cfg.view = ViewModel::fromDegrees(20.0, 2.1, 2.4, 30.0);
  cfg.margin_distance_m = cfg.margin_cone_rad = cfg.margin_fov_rad = 0.0;
  cfg.half_voxel_fallback = false;
  cfg.polar_fallback = false;
  return cfg;
}

TEST(CandidatesSpecial, AFaceNoVoxelCentreCanInspectFallsBackToTheHalfVoxelLattice) {
  // A band of 2.1-2.4 m (no margins): in front of a wall face the voxel centres sit 1.5 and 2.5 m
  // out along the normal and a whole voxel aside, so none is in the band and the cone. The point
  // 2.0 m out and half a voxel aside in both lateral axes (a corner of the grid) is: 2.12 m, 19.5 deg.
  const map::SemanticMap& m = sharedWallMap(1.0);
  CandidateConfig cfg = narrowBandWallConfig();
  ViewpointGenerator centres(cfg);
  runToDone(centres, m);
  cfg.half_voxel_fallback = true;
  ViewpointGenerator half(cfg);
  runToDone(half, m);
  ASSERT_EQ(centres.faces().size(), half.faces().size());
  const MapOccupancy occ(m);
  std::size_t rescued = 0, front_faces = 0;
  for (std::size_t f = 0; f < half.faces().size(); ++f) {
    const FaceCandidates& fc = centres.faces()[f];
    const FaceCandidates& fh = half.faces()[f];
    if (fh.ref.face == map::Face::kNegX) ++front_faces;
    if (fc.pair_count > 0) {
      // A face with a centre keeps exactly the centres' candidates.
      ASSERT_EQ(fh.pair_count, fc.pair_count);
      for (std::int32_t k = 0; k < fh.pair_count; ++k)
        EXPECT_EQ(half.positions()[static_cast<std::size_t>(half.pairs()[static_cast<std::size_t>(fh.pair_begin + k)].position)].key,
                  centres.positions()[static_cast<std::size_t>(centres.pairs()[static_cast<std::size_t>(fc.pair_begin + k)].position)].key);
      continue;
    }
    if (fh.pair_count > 0) ++rescued;
    for (std::int32_t k = fh.pair_begin; k < fh.pair_begin + fh.pair_count; ++k) {
      const ViewPair& p = half.pairs()[static_cast<std::size_t>(k)];
      const CandidatePosition& pos = half.positions()[static_cast<std::size_t>(p.position)];
      const Eigen::Vector3d q = half.positionEnuM(p.position);
      EXPECT_NE(halfStepsOfKey(pos.key), 0) << "a voxel centre the first pass did not find";
      EXPECT_EQ(voxelOfKey(pos.key), pos.index);
      EXPECT_TRUE(q.isApprox(positionOf(pos.index, halfStepsOfKey(pos.key), 1.0)));
      EXPECT_TRUE(m.isKnownFree(q, cfg.clearance_m));
      EXPECT_EQ(checkFaceView(cfg.view, 1.0, fh.ref, q, opticalAxis(p.pose.yaw_enu_rad, p.pose.pitch_rad), occ).verdict, ViewVerdict::kInspected);
    }
  }
  ASSERT_GT(front_faces, 10u);
  EXPECT_GT(rescued, front_faces / 2) << "the wall's front faces have a grid corner in the band";
  EXPECT_GT(half.counters().half_voxel_kept, 0u);
  EXPECT_EQ(half.counters().half_voxel_faces, static_cast<std::uint64_t>(std::count_if(
                                                  centres.faces().begin(), centres.faces().end(), [](const FaceCandidates& f) { return f.pair_count == 0; })));
  EXPECT_LT(half.uninspectableCount(), centres.uninspectableCount());
  EXPECT_EQ(centres.counters().half_voxel_faces, 0u);
  // The coverage pass finds the other faces an off-centre position inspects: shots hold several.
  std::size_t off_centre_multi = 0;
  for (const Shot& s : half.shots()) {
    if (halfStepsOfKey(half.positions()[static_cast<std::size_t>(s.position)].key) == 0) continue;
    for (std::int32_t pi : half.shotMembers(s)) {
      const ViewPair& p = half.pairs()[static_cast<std::size_t>(pi)];
      EXPECT_TRUE(checkFaceView(cfg.view, 1.0, half.faces()[static_cast<std::size_t>(p.face)].ref, half.positionEnuM(s.position), s.pose.axis_enu, occ).inspected());
    }
    off_centre_multi += s.member_count > 1;
  }
  EXPECT_GT(off_centre_multi, 0u);
  // Blacklisting one off-centre point's block key takes its voxel's seven half-lattice points out;
  // blacklisting a voxel's centre takes them out too.
  PositionKey off = 0, other = 0;
  for (const CandidatePosition& pos : half.positions()) {
    if (!pos.kept || halfStepsOfKey(pos.key) == 0) continue;
    if (off == 0) off = pos.key;
    else if (voxelOfKey(pos.key) != voxelOfKey(off)) other = pos.key;
  }
  ASSERT_NE(off, 0u);
  ASSERT_NE(other, 0u);
  ViewpointBlacklist bl(16);
  ASSERT_TRUE(bl.add(halfLatticeBlockKey(off)));
  ASSERT_TRUE(bl.add(positionKey(voxelOfKey(other))));
  ViewpointGenerator again(cfg);
  runToDone(again, m, &bl);
  EXPECT_GT(again.counters().blacklisted, 0u);
  std::size_t kept_off = 0;
  for (const CandidatePosition& pos : again.positions()) {
    if (!pos.kept || halfStepsOfKey(pos.key) == 0) continue;
    ++kept_off;
    EXPECT_NE(voxelOfKey(pos.key), voxelOfKey(off));
    EXPECT_NE(voxelOfKey(pos.key), voxelOfKey(other));
  }
  EXPECT_GT(kept_off, 0u);
}

TEST(CandidatesSpecial, AFaceNoLatticePointCanInspectFallsBackToItsPolarSamples) {
  // The band of the half-lattice test (2.1-2.4 m, no margins), the half-voxel lattice off: no
  // voxel centre is in the band and the cone of a wall face, but the face's own samples are (the
  // normal at 2.101 m first). Each is aimed at the face and passes the exact rule from where it is.
  const map::SemanticMap& m = sharedWallMap(1.0);
  CandidateConfig cfg = narrowBandWallConfig();
  ViewpointGenerator centres(cfg);
  runToDone(centres, m);
  cfg.polar_fallback = true;
  ViewpointGenerator polar(cfg);
  runToDone(polar, m);
  ASSERT_EQ(centres.faces().size(), polar.faces().size());
  const MapOccupancy occ(m);
  std::size_t rescued = 0, front_faces = 0, empty = 0;
  for (std::size_t f = 0; f < polar.faces().size(); ++f) {
    const FaceCandidates& fc = centres.faces()[f];
    const FaceCandidates& fp = polar.faces()[f];
    if (fp.ref.face == map::Face::kNegX) ++front_faces;
    if (fc.pair_count > 0) {
      ASSERT_EQ(fp.pair_count, fc.pair_count) << "a face with a centre keeps the centres' candidates";
      continue;
    }
    ++empty;
    if (fp.pair_count > 0) ++rescued;
    for (std::int32_t k = fp.pair_begin; k < fp.pair_begin + fp.pair_count; ++k) {
      const ViewPair& p = polar.pairs()[static_cast<std::size_t>(k)];
      const CandidatePosition& pos = polar.positions()[static_cast<std::size_t>(p.position)];
      const Eigen::Vector3d q = polar.positionEnuM(p.position);
      ASSERT_TRUE(isPolarKey(pos.key));
      EXPECT_EQ(halfStepsOfKey(pos.key), 0);
      EXPECT_EQ(voxelOfKey(pos.key), fp.ref.voxel) << "a polar key names its face's voxel";
      EXPECT_EQ(static_cast<int>((pos.key >> 53) & 7u), static_cast<int>(fp.ref.face));
      EXPECT_TRUE(m.isKnownFree(q, cfg.clearance_m));
      const ViewCheck chk = checkFaceView(cfg.view, 1.0, fp.ref, q, opticalAxis(p.pose.yaw_enu_rad, p.pose.pitch_rad), occ);
      EXPECT_EQ(chk.verdict, ViewVerdict::kInspected) << toString(chk.verdict);
      EXPECT_GE(chk.distance_m, 2.1);
      EXPECT_LE(chk.distance_m, 2.4);
    }
  }
  ASSERT_GT(front_faces, 10u);
  EXPECT_GT(rescued, front_faces / 2) << "the wall's front faces have their normal in the band";
  EXPECT_EQ(polar.counters().polar_faces, empty);
  EXPECT_GT(polar.counters().polar_kept, 0u);
  EXPECT_EQ(centres.counters().polar_faces, 0u);
  EXPECT_LT(polar.uninspectableCount(), centres.uninspectableCount());
  // One face's block entry takes all its samples out; the other faces keep theirs.
  PositionKey off = 0;
  std::int32_t off_face = -1;
  for (const FaceCandidates& fp : polar.faces()) {
    if (fp.pair_count == 0) continue;
    const PositionKey key = polar.positions()[static_cast<std::size_t>(polar.pairs()[static_cast<std::size_t>(fp.pair_begin)].position)].key;
    if (!isPolarKey(key)) continue;
    off = key;
    off_face = static_cast<std::int32_t>(&fp - polar.faces().data());
    break;
  }
  ASSERT_NE(off, 0u);
  ASSERT_NE(neighbourhoodBlockKey(off), off);
  ViewpointBlacklist bl(16);
  ASSERT_TRUE(bl.add(neighbourhoodBlockKey(off)));
  ViewpointGenerator again(cfg);
  runToDone(again, m, &bl);
  ASSERT_EQ(again.faces().size(), polar.faces().size());
  EXPECT_EQ(again.faces()[static_cast<std::size_t>(off_face)].pair_count, 0);
  EXPECT_GT(again.counters().blacklisted, 0u);
  EXPECT_EQ(again.counters().polar_kept + static_cast<std::uint64_t>(polar.faces()[static_cast<std::size_t>(off_face)].pair_count),
            polar.counters().polar_kept);
  // max_polar_per_face caps a face's polar candidates (the lattice's keep max_per_face): each
  // face keeps a prefix of the farthest-point order, so the same faces are rescued.
  CandidateConfig one = cfg;
  one.max_polar_per_face = 1;
  ViewpointGenerator capped(one);
  runToDone(capped, m);
  std::size_t capped_rescued = 0;
  for (std::size_t f = 0; f < capped.faces().size(); ++f) {
    const FaceCandidates& fk = capped.faces()[f];
    if (centres.faces()[f].pair_count > 0) continue;
    EXPECT_LE(fk.pair_count, 1);
    capped_rescued += fk.pair_count > 0;
    if (fk.pair_count == 1 && polar.faces()[f].pair_count > 0) {
      EXPECT_EQ(capped.positions()[static_cast<std::size_t>(capped.pairs()[static_cast<std::size_t>(fk.pair_begin)].position)].key,
                polar.positions()[static_cast<std::size_t>(polar.pairs()[static_cast<std::size_t>(polar.faces()[f].pair_begin)].position)].key);
    }
  }
  EXPECT_EQ(capped_rescued, rescued);
  EXPECT_LT(capped.counters().polar_kept, polar.counters().polar_kept);
  // Deterministic: the same map gives the same positions.
  ViewpointGenerator twice(cfg);
  runToDone(twice, m);
  ASSERT_EQ(twice.positions().size(), polar.positions().size());
  for (std::size_t p = 0; p < polar.positions().size(); ++p) {
    EXPECT_EQ(twice.positions()[p].key, polar.positions()[p].key);
    EXPECT_EQ(twice.positions()[p].q_m, polar.positions()[p].q_m);
  }
}

TEST(CandidatesSpecial, FacesInFrontOfUnmappedSpaceDoNotFallBack) {
  // One sparse scan: the wall's faces are exposed (a ray reached the voxel in front) but much of the
  // space in front is unmapped. A finer lattice cannot help there, so the fallback stays off for
  // those faces: it runs only where a centre failed on mapped surfaces alone, or none passed the
  // geometry.
  map::MapConfig mc;
  mc.resolution_m = 1.0;
  mc.max_range_m = 40.0;
  mc.memory_mib = 64.0;
  map::SemanticMap m(mc);
  const std::vector<map::test::SceneBox> scene = {{{8.1, -2.9, 1.1}, {8.9, 2.9, 4.9}, true}};
  std::mt19937 rng(3);
  m.integrateScan(map::test::randomScan(scene, false, {3.0, 0.2, 3.1}, 1500, 12.0, rng).input());
  CandidateConfig cfg = wallConfig(1.0, 4);
  cfg.half_voxel_fallback = true;
  ViewpointGenerator g(cfg);
  runToDone(g, m);
  std::size_t empty = 0;
  for (const FaceCandidates& f : g.faces()) empty += f.pair_count == 0;
  ASSERT_GT(empty, 5u);
  // Every face left without a centre either fell back or was skipped for unmapped space.
  EXPECT_EQ(g.counters().half_voxel_faces + g.counters().half_voxel_skipped, empty);
  EXPECT_GT(g.counters().half_voxel_skipped, 0u);
  // The same faces on the densely mapped wall: none is skipped.
  ViewpointGenerator dense(cfg);
  runToDone(dense, sharedWallMap(1.0));
  EXPECT_GT(dense.counters().half_voxel_faces, 0u);
  EXPECT_LT(dense.counters().half_voxel_skipped, g.counters().half_voxel_skipped);
}

TEST(CandidatesSpecial, CapacitiesOverflowAreCountedAndBadSetupRefused) {
  const map::SemanticMap& m = sharedWallMap(1.0);
  CandidateConfig cfg = wallConfig(1.0, 8);
  cfg.max_voxels = 5;
  cfg.max_candidates = 7;
  ViewpointGenerator g(cfg);
  runToDone(g, m);
  EXPECT_EQ(g.voxels().size(), 5u);
  EXPECT_EQ(g.counters().voxels_truncated, 1u);
  EXPECT_LE(g.keptPairCount(), 7u);
  EXPECT_GT(g.counters().candidates_overflow, 0u);
  CandidateConfig wrong = wallConfig(0.5, 4);
  ViewpointGenerator w(wrong);
  EXPECT_EQ(w.begin(m, kVehicle), BeginStatus::kResolutionMismatch);
  CandidateConfig bad = wallConfig(1.0, 4);
  bad.view.min_m = 9.0;
  ViewpointGenerator b(bad);
  EXPECT_EQ(b.begin(m, kVehicle), BeginStatus::kBadConfig);
}

TEST(CandidatesSpecial, MemoryIsTakenAtConstructionAndReported) {
  CandidateConfig defaults;
  ViewpointGenerator g(defaults);
  const std::size_t bytes = g.memoryBytes();
  std::printf("ViewpointGenerator at default capacities: %.1f MiB\n", static_cast<double>(bytes) / (1 << 20));
  EXPECT_GT(bytes, 1u << 20);
  const auto& m = sharedWallMap(1.0);
  CandidateConfig small = wallConfig(1.0, 4);
  ViewpointGenerator s(small);
  const std::size_t before = s.memoryBytes();
  runToDone(s, m);
  EXPECT_EQ(s.memoryBytes(), before);
}

TEST(CandidatesSpecial, KeySetRejectsAndCountsWhenFull) {
  KeySet s(3);
  EXPECT_TRUE(s.insert(1));
  EXPECT_TRUE(s.insert(2));
  EXPECT_TRUE(s.insert(2));
  EXPECT_TRUE(s.insert(3));
  EXPECT_FALSE(s.insert(4));
  EXPECT_EQ(s.rejected(), 1u);
  EXPECT_TRUE(s.contains(3));
  EXPECT_FALSE(s.contains(4));
  s.clear();
  EXPECT_FALSE(s.contains(1));
}

}  // namespace
}  // namespace gatsbi::inspect
