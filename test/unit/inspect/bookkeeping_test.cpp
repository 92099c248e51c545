// Bookkeeping marks exactly the faces the rule says, with the first capture that inspected each.
#include <map>
#include <tuple>

#include <gtest/gtest.h>

#include "core/exec/alloc_hooks.hpp"
#include "core/inspect/bookkeeping.hpp"
#include "test/unit/inspect/planning_fixture.hpp"

namespace gatsbi::inspect {
namespace {

using FaceKey = std::tuple<std::int32_t, std::int32_t, std::int32_t, int>;
FaceKey keyOf(const FaceRef& f) { return {f.voxel.i, f.voxel.j, f.voxel.k, static_cast<int>(f.face)}; }

std::vector<FaceRef> exposedInfraFaces(const map::SemanticMap& m) {
  map::InfraQuery q;
  q.uninspected_only = false;
  q.exposure = map::FaceExposure::kNeighbourNotOccupied;
  std::vector<map::InfraVoxel> vox;
  m.infrastructureVoxels(q, vox);
  std::vector<FaceRef> faces;
  for (const auto& v : vox) {
    for (int f = 0; f < 6; ++f) {
      if (v.exposed_faces & (1 << f)) faces.push_back({v.index, static_cast<map::Face>(f)});
    }
  }
  return faces;
}

// Captures: the poses of some shots of a generator run, plus pictures that see little or nothing.
std::vector<Capture> someCaptures(const map::SemanticMap& m) {
  ViewpointGenerator g(test::wallConfig(1.0, 4));
  test::runToDone(g, m);
  std::vector<Capture> caps;
  for (std::size_t s = 0; s < g.shots().size(); s += 7) {
    const Shot& shot = g.shots()[s];
    caps.push_back({static_cast<double>(caps.size()), g.positionEnuM(shot.position), shot.pose.axis_enu, static_cast<std::uint32_t>(100 + caps.size())});
  }
  caps.push_back({99.0, {4.5, 0.5, 3.5}, {1, 0, 0}, 7});    // straight at the wall from 4 m
  caps.push_back({99.5, {4.5, 0.5, 3.5}, {-1, 0, 0}, 8});   // looking away
  caps.push_back({99.8, {11.5, 0.5, 3.5}, {-1, 0, 0}, 9});  // from behind
  return caps;
}

TEST(InspectBook, MarksExactlyTheFacesTheRuleSays) {
  auto mp = test::mapWallScene(1.0);
  map::SemanticMap& m = *mp;
  const std::vector<Capture> caps = someCaptures(m);
  const std::vector<FaceRef> faces = exposedInfraFaces(m);
  ASSERT_GT(faces.size(), 20u);
  const ViewModel view;
  const MapOccupancy occ(m);
  // Expected: first capture inspecting each face, by the rule directly.
  std::map<FaceKey, std::pair<std::int32_t, ViewCheck>> expected;
  for (std::size_t c = 0; c < caps.size(); ++c) {
    for (const FaceRef& f : faces) {
      if (expected.count(keyOf(f))) continue;
      const ViewCheck chk = checkFaceView(view, 1.0, f, caps[c].position_enu_m, caps[c].axis_enu, occ);
      if (chk.inspected()) expected[keyOf(f)] = {static_cast<std::int32_t>(c), chk};
    }
  }
  ASSERT_GT(expected.size(), 10u);
  ASSERT_LT(expected.size(), faces.size());

  BookConfig bc;
  bc.resolution_m = 1.0;
  InspectionBook book(bc);
  const std::uint64_t bn_before = m.counts().infra_uninspected;
  std::uint64_t voxels_marked = 0;
  for (const Capture& c : caps) {
    const std::uint64_t allocs = exec::allocationCount();
    const CaptureResult r = book.processCapture(m, c);
    EXPECT_EQ(exec::allocationCount(), allocs) << "processCapture allocated";
    EXPECT_EQ(r.status, CaptureStatus::kOk);
    voxels_marked += r.voxels_inspected;
  }
  EXPECT_EQ(book.captureCount(), static_cast<std::int32_t>(caps.size()));
  EXPECT_EQ(book.records().size(), expected.size());
  EXPECT_EQ(book.counters().faces_inspected, expected.size());
  for (const FaceRef& f : faces) {
    const auto it = expected.find(keyOf(f));
    const FaceRecord* rec = book.find(f);
    std::vector<map::InfraVoxel> one;
    map::InfraQuery q;
    q.uninspected_only = false;
    q.exposure = map::FaceExposure::kNeighbourNotOccupied;
    q.region_enu_m = map::AabbEnu{map::centerOf(f.voxel, 1.0), map::centerOf(f.voxel, 1.0)};
    ASSERT_EQ(m.infrastructureVoxels(q, one), 1u);
    const bool marked = (one[0].inspected_faces & map::faceBit(f.face)) != 0;
    if (it == expected.end()) {
      EXPECT_EQ(rec, nullptr);
      EXPECT_FALSE(marked);
      continue;
    }
    ASSERT_NE(rec, nullptr);
    EXPECT_TRUE(marked);
    EXPECT_EQ(rec->capture_index, it->second.first);
    EXPECT_EQ(rec->image_id, caps[static_cast<std::size_t>(it->second.first)].image_id);
    EXPECT_DOUBLE_EQ(rec->distance_m, it->second.second.distance_m);
    EXPECT_DOUBLE_EQ(rec->angle_deg, radToDeg(it->second.second.cone_angle_rad));
    EXPECT_EQ(m.label(f.voxel), map::Label::kInfraInspected);
  }
  EXPECT_EQ(m.counts().infra_uninspected, bn_before - voxels_marked);
  EXPECT_EQ(m.counts(), m.recountLabels());
  // Processing the same captures again inspects nothing new.
  for (const Capture& c : caps) EXPECT_EQ(book.processCapture(m, c).faces_inspected, 0u);
}

TEST(InspectBook, FullRecordTableStillMarksTheMapAndCounts) {
  auto mp = test::mapWallScene(1.0);
  map::SemanticMap& m = *mp;
  BookConfig bc;
  bc.resolution_m = 1.0;
  bc.max_records = 2;
  InspectionBook book(bc);
  const CaptureResult r = book.processCapture(m, {0.0, {4.5, 0.5, 3.5}, {1, 0, 0}, 1});
  ASSERT_GT(r.faces_inspected, 2u);
  EXPECT_EQ(book.records().size(), 2u);
  EXPECT_EQ(book.counters().record_overflow, r.faces_inspected - 2);
  EXPECT_EQ(r.voxels_inspected, r.faces_inspected);  // one -x face per wall voxel
}

TEST(InspectBook, BadCapturesAreCountedAndKeepTheirIndex) {
  auto mp = test::mapWallScene(1.0);
  BookConfig bc;
  bc.resolution_m = 1.0;
  InspectionBook book(bc);
  EXPECT_EQ(book.processCapture(*mp, {0.0, {NAN, 0, 0}, {1, 0, 0}, 1}).status, CaptureStatus::kBadInput);
  EXPECT_EQ(book.processCapture(*mp, {0.0, {4.5, 0.5, 3.5}, {0, 0, 0}, 2}).status, CaptureStatus::kBadInput);
  const CaptureResult ok = book.processCapture(*mp, {1.0, {4.5, 0.5, 3.5}, {1, 0, 0}, 3});
  EXPECT_EQ(ok.capture_index, 2);
  EXPECT_EQ(book.counters().bad_captures, 2u);
  BookConfig other = bc;
  other.resolution_m = 0.5;
  InspectionBook wrong(other);
  EXPECT_EQ(wrong.processCapture(*mp, {0.0, {4.5, 0.5, 3.5}, {1, 0, 0}, 1}).status, CaptureStatus::kResolutionMismatch);
  // The budgeted loop processes at least one capture and stops on the budget.
  const std::vector<Capture> caps(5, Capture{0.0, {4.5, 0.5, 3.5}, {1, 0, 0}, 4});
  exec::Budget none = exec::Budget::work(0);
  EXPECT_EQ(book.processCaptures(*mp, caps, none), 1u);
  exec::Budget lots = exec::Budget::work(1u << 20);
  EXPECT_EQ(book.processCaptures(*mp, caps, lots), 5u);
}

}  // namespace
}  // namespace gatsbi::inspect
