// Boxes from a crack map, and georeferencing against a synthetic wall.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/vision/detect.hpp"
#include "core/vision/georef.hpp"

namespace gatsbi::vision {
namespace {

class FakeMap : public CrackMap {
 public:
  FakeMap(int w, int h, int down) : w_(w), h_(h), down_(down), cells_(static_cast<std::size_t>(w) * h, 0) {}
  void set(int x, int y, float logit) { cells_[static_cast<std::size_t>(y) * w_ + x] = logit; }
  int mapWidth() const override { return w_; }
  int mapHeight() const override { return h_; }
  int mapDown() const override { return down_; }
  bool crack(int x, int y) const override { return logit(x, y) > 0.0f; }
  float logit(int x, int y) const override { return cells_[static_cast<std::size_t>(y) * w_ + x]; }

 private:
  int w_, h_, down_;
  std::vector<float> cells_;
};

TEST(VisionBoxes, ConnectedComponentsBecomeBoxes) {
  FakeMap map(40, 30, 2);
  // A diagonal crack (8-connected only) and a horizontal one, plus a speck below the area limit.
  for (int i = 0; i < 10; ++i) map.set(5 + i, 3 + i, 2.0f);
  for (int x = 20; x < 35; ++x) map.set(x, 20, x == 25 ? 4.0f : 1.0f);
  map.set(2, 28, 3.0f);
  BoxFinder f;
  f.configure(40 * 30, 8);
  ASSERT_EQ(f.find(map), 2u);
  const Detection& a = f.detections()[0];  // largest first: 15 cells
  EXPECT_EQ(a.area_px, 15u * 4);
  EXPECT_EQ(a.box_px.x_min, 40);
  EXPECT_EQ(a.box_px.x_max, 70);
  EXPECT_EQ(a.box_px.y_min, 40);
  EXPECT_EQ(a.box_px.y_max, 42);
  EXPECT_NEAR(a.confidence, 1.0f / (1.0f + std::exp(-4.0f)), 1e-6f);
  const Detection& b = f.detections()[1];
  EXPECT_EQ(b.area_px, 10u * 4);
  EXPECT_EQ(b.box_px.x_min, 10);
  EXPECT_EQ(b.box_px.y_max, 26);
  EXPECT_NEAR(b.centroid_x_px, (9.5f + 0.5f) * 2, 1e-4f);
  EXPECT_EQ(f.dropped(), 0u);
}

TEST(VisionBoxes, UShapeMergesIntoOneComponent) {
  FakeMap map(10, 10, 1);
  for (int y = 0; y < 8; ++y) {
    map.set(1, y, 1.0f);
    map.set(8, y, 1.0f);
  }
  for (int x = 1; x <= 8; ++x) map.set(x, 8, 1.0f);
  BoxFinder f;
  f.configure(100, 1);
  ASSERT_EQ(f.find(map), 1u);
  EXPECT_EQ(f.detections()[0].area_px, 8u + 8u + 8u);
}

TEST(VisionBoxes, OverflowKeepsTheLargestAndCountsTheRest) {
  FakeMap map(60, 60, 1);
  int n = 0;
  for (int y = 0; y < 60; y += 3) {
    for (int x = 0; x < 60; x += 3) {
      map.set(x, y, 1.0f);
      if (n++ == 7) map.set(x + 1, y, 1.0f);  // one component of two cells
    }
  }
  BoxFinder f;
  f.configure(3600, 1);
  EXPECT_EQ(f.find(map), BoxFinder::kMaxDetections);
  EXPECT_EQ(f.dropped(), 400u - BoxFinder::kMaxDetections);
  EXPECT_EQ(f.detections()[0].area_px, 2u);
}

TEST(VisionBoxes, MapLargerThanConfiguredIsIgnored) {
  FakeMap map(20, 20, 1);
  map.set(3, 3, 1.0f);
  BoxFinder f;
  f.configure(100, 1);
  EXPECT_EQ(f.find(map), 0u);
}

// A wall at x = 5 m facing −x (voxels of 0.25 m for x ≥ 5). The camera at the origin looks
// along +x (optical z = ENU +x, optical x = ENU −y, optical y = ENU −z).
struct Wall {
  double x_m = 5.0;
  double r_m = 0.25;
  std::optional<Hit> operator()(const Vec3& o, const Vec3& d) const {
    if (d.x <= 1e-9) return std::nullopt;
    const double t = (x_m - o.x) / d.x;
    Hit h;
    h.position_enu_m = Vec3{o.x + t * d.x, o.y + t * d.y, o.z + t * d.z};
    h.voxel = {static_cast<std::int32_t>(std::floor(x_m / r_m + 1e-9)),
               static_cast<std::int32_t>(std::floor(h.position_enu_m.y / r_m)),
               static_cast<std::int32_t>(std::floor(h.position_enu_m.z / r_m))};
    h.face = entryFace(h.position_enu_m, h.voxel, r_m, d);
    return h;
  }
};

CameraPose lookingEast(Vec3 p) {
  // Rotation matrix columns (camera axes in ENU): x_c = (0,−1,0), y_c = (0,0,−1), z_c = (1,0,0).
  // As a quaternion: w = 0.5, x = −0.5, y = 0.5, z = −0.5.
  return CameraPose{p, Quat{0.5, -0.5, 0.5, -0.5}};
}

TEST(VisionGeoref, CentrePixelHitsTheWallStraightAhead) {
  const PinholeCamera cam{500.0, 500.0, 272.0, 192.0, 544, 384};
  Detection det;
  det.centroid_x_px = 272.0f;
  det.centroid_y_px = 192.0f;
  det.confidence = 0.9f;
  det.box_px = BoxPx{200, 150, 340, 230};
  const auto rec = georeference(det, cam, lookingEast(Vec3{0.0, 1.1, 2.1}), Wall{});
  ASSERT_TRUE(rec.has_value());
  EXPECT_NEAR(rec->position_enu_m.x, 5.0, 1e-9);
  EXPECT_NEAR(rec->position_enu_m.y, 1.1, 1e-9);
  EXPECT_NEAR(rec->position_enu_m.z, 2.1, 1e-9);
  EXPECT_EQ(rec->voxel[0], 20);
  EXPECT_EQ(rec->voxel[1], 4);
  EXPECT_EQ(rec->voxel[2], 8);
  EXPECT_EQ(rec->face, Face::kNegX);
  EXPECT_EQ(toString(rec->face), "-x");
  EXPECT_NEAR(rec->range_m, 5.0, 1e-9);
  EXPECT_FLOAT_EQ(rec->confidence, 0.9f);
  EXPECT_EQ(rec->crop_box_px.x_max, 340);
}

TEST(VisionGeoref, OffCentrePixelFollowsThePinholeModel) {
  const PinholeCamera cam{500.0, 400.0, 272.0, 192.0, 544, 384};
  Detection det;
  det.centroid_x_px = 272.0f + 100.0f;  // right in the image = −y in ENU
  det.centroid_y_px = 192.0f - 40.0f;   // up in the image = +z in ENU
  const auto rec = georeference(det, cam, lookingEast(Vec3{1.0, 0.0, 0.0}), Wall{});
  ASSERT_TRUE(rec.has_value());
  // 4 m to the wall: lateral offsets 4 · 100 / 500 and 4 · 40 / 400.
  EXPECT_NEAR(rec->position_enu_m.y, -0.8, 1e-9);
  EXPECT_NEAR(rec->position_enu_m.z, 0.4, 1e-9);
  EXPECT_EQ(rec->voxel[1], -4);
  EXPECT_EQ(rec->voxel[2], 1);
  EXPECT_NEAR(rec->range_m, std::sqrt(16.0 + 0.64 + 0.16), 1e-9);
}

TEST(VisionGeoref, MissesAndDegenerateCamerasGiveNothing) {
  Detection det;
  det.centroid_x_px = 10.0f;
  det.centroid_y_px = 10.0f;
  const PinholeCamera cam{500.0, 500.0, 272.0, 192.0, 544, 384};
  // Looking west, away from the wall.
  const CameraPose west{Vec3{}, Quat{0.5, -0.5, -0.5, 0.5}};
  EXPECT_FALSE(georeference(det, cam, west, Wall{}).has_value());
  const PinholeCamera bad{0.0, 500.0, 272.0, 192.0, 544, 384};
  EXPECT_FALSE(georeference(det, bad, lookingEast(Vec3{}), Wall{}).has_value());
  const CameraPose unnormalised{Vec3{}, Quat{1.0, 1.0, 0.0, 0.0}};
  EXPECT_FALSE(georeference(det, cam, unnormalised, Wall{}).has_value());
}

TEST(VisionGeoref, EntryFaceIsTheFaceTheRayCrosses) {
  const double r = 0.5;
  EXPECT_EQ(entryFace(Vec3{1.0, 0.2, 0.3}, {2, 0, 0}, r, Vec3{1, 0, 0}), Face::kNegX);
  EXPECT_EQ(entryFace(Vec3{1.5, 0.2, 0.3}, {2, 0, 0}, r, Vec3{-1, 0, 0}), Face::kPosX);
  EXPECT_EQ(entryFace(Vec3{0.2, 0.3, 1.0}, {0, 0, 1}, r, Vec3{0.1, 0.1, -1}), Face::kPosZ);
  EXPECT_EQ(entryFace(Vec3{0.2, 0.0, 0.3}, {0, -1, 0}, r, Vec3{0.2, -1, 0.1}), Face::kPosY);
}

}  // namespace
}  // namespace gatsbi::vision
