// Defect records: crops, detections.json, the flight-log record, and the DetectorTask taking
// pictures from an ImageSource through to georeferenced defects.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/exec/alloc_hooks.hpp"
#include "core/log/flight_log.hpp"
#include "core/vision/defects.hpp"
#include "core/vision/detector_task.hpp"
#include "core/vision/image_source.hpp"
#include "test/unit/vision/model_builder.hpp"

namespace gatsbi::vision {
namespace {

class VectorStorage final : public exec::Storage {
 public:
  exec::IoResult append(std::span<const std::uint8_t> b) override {
    if (fail_appends) return {exec::IoStatus::kError, 0};
    bytes.insert(bytes.end(), b.begin(), b.end());
    return {exec::IoStatus::kOk, b.size()};
  }
  exec::IoStatus flush() override { return exec::IoStatus::kOk; }
  std::string text() const { return std::string(bytes.begin(), bytes.end()); }
  std::vector<std::uint8_t> bytes;
  bool fail_appends = false;
};

DefectEntry sampleEntry() {
  DefectEntry e;
  e.capture_index = 3;
  e.index = 1;
  e.image = "images/000003.pgm";
  e.defect.voxel = {20, 4, -8};
  e.defect.face = Face::kNegX;
  e.defect.position_enu_m = Vec3{5.0, 1.1, -2.05};
  e.defect.confidence = 0.93f;
  e.defect.crop_box_px = BoxPx{200, 150, 340, 230};
  e.defect.range_m = 5.25;
  return e;
}

TEST(VisionDefects, CropFileNames) {
  EXPECT_EQ(cropFileName(3, 1).view(), "crops/000003_01.pgm");
  EXPECT_EQ(cropFileName(1234567, 123).view(), "crops/1234567_123.pgm");
  EXPECT_EQ(cropFileName(0xFFFFFFFFu, 0xFFFFFFFFu).view(), "crops/4294967295_4294967295.pgm");
}

TEST(VisionDefects, CropBoxGrowsAndClips) {
  const BoxPx a = cropBox(BoxPx{10, 20, 30, 40}, 544, 384, 8);
  EXPECT_EQ(a.x_min, 2);
  EXPECT_EQ(a.y_min, 12);
  EXPECT_EQ(a.x_max, 38);
  EXPECT_EQ(a.y_max, 48);
  const BoxPx b = cropBox(BoxPx{2, 3, 540, 383}, 544, 384, 8);
  EXPECT_EQ(b.x_min, 0);
  EXPECT_EQ(b.y_min, 0);
  EXPECT_EQ(b.x_max, 544);
  EXPECT_EQ(b.y_max, 384);
  const BoxPx outside = cropBox(BoxPx{600, 500, 700, 600}, 544, 384, 8);
  EXPECT_EQ(outside.width(), 0);
  EXPECT_EQ(cropPgmBytes(outside), 0u);
  const auto big = std::numeric_limits<std::int32_t>::max(), small = std::numeric_limits<std::int32_t>::min();
  const BoxPx hostile = cropBox(BoxPx{small, small, big, big}, 64, 48, big);
  EXPECT_EQ(hostile.x_min, 0);
  EXPECT_EQ(hostile.x_max, 64);
  EXPECT_EQ(hostile.y_max, 48);
}

TEST(VisionDefects, CropIsAGreyPgmThatDecodesBack) {
  constexpr std::uint32_t kW = 12, kH = 9;
  std::vector<std::uint8_t> rgb(kW * kH * 3);
  for (std::uint32_t y = 0; y < kH; ++y) {
    for (std::uint32_t x = 0; x < kW; ++x) {
      const auto v = static_cast<std::uint8_t>(10 * x + y);
      for (int c = 0; c < 3; ++c) rgb[(y * kW + x) * 3 + c] = v;
    }
  }
  rgb[(4 * kW + 5) * 3 + 0] = 255;  // one coloured pixel: (77·255 + 150·45 + 29·45 + 128) / 256
  rgb[(4 * kW + 5) * 3 + 1] = 45;
  rgb[(4 * kW + 5) * 3 + 2] = 45;
  const ImageView img{rgb.data(), kW, kH, 3 * kW};
  const BoxPx box{3, 2, 8, 6};
  const std::size_t n = cropPgmBytes(box);
  ASSERT_EQ(n, std::string("P5\n5 4\n255\n").size() + 20);
  std::vector<std::uint8_t> out(n);
  ASSERT_EQ(writeCropPgm(img, box, out), n);
  EXPECT_EQ(std::string(out.begin(), out.begin() + 11), "P5\n5 4\n255\n");
  std::vector<std::uint8_t> decoded(5 * 4 * 3);
  const PnmResult back = decodePnm(out, decoded);
  ASSERT_EQ(back.error, ImageError::kOk);
  ASSERT_EQ(back.view.width_px, 5u);
  ASSERT_EQ(back.view.height_px, 4u);
  for (std::uint32_t y = 0; y < 4; ++y) {
    for (std::uint32_t x = 0; x < 5; ++x) {
      const std::uint8_t want = (x + 3 == 5 && y + 2 == 4) ? static_cast<std::uint8_t>((77 * 255 + 179 * 45 + 128) / 256)
                                                           : static_cast<std::uint8_t>(10 * (x + 3) + (y + 2));
      EXPECT_EQ(back.view.row(y)[3 * x], want) << x << "," << y;
    }
  }
  // Refusals write nothing.
  std::vector<std::uint8_t> small(n - 1, 0xEE);
  EXPECT_EQ(writeCropPgm(img, box, small), 0u);
  EXPECT_EQ(small[0], 0xEE);
  EXPECT_EQ(writeCropPgm(img, BoxPx{3, 2, 13, 6}, out), 0u);  // past the right edge
  EXPECT_EQ(writeCropPgm(img, BoxPx{-1, 2, 4, 6}, out), 0u);
  EXPECT_EQ(writeCropPgm(img, BoxPx{3, 2, 3, 6}, out), 0u);   // empty
  EXPECT_EQ(writeCropPgm(ImageView{}, box, out), 0u);
}

TEST(VisionDefects, JsonObjectHasEveryField) {
  std::array<char, kMaxDefectJsonBytes> buf{};
  const std::size_t n = formatDefectJson(sampleEntry(), buf);
  EXPECT_EQ(std::string(buf.data(), n),
            "{\"image\": \"images/000003.pgm\", \"capture_index\": 3, \"index\": 1, \"box_px\": [200, 150, 340, 230], "
            "\"confidence\": 0.93, \"voxel\": [20, 4, -8], \"face\": \"-x\", \"position_enu_m\": [5.0000, 1.1000, "
            "-2.0500], \"range_m\": 5.2500, \"crop\": \"crops/000003_01.pgm\"}");
}

TEST(VisionDefects, JsonEscapesNamesAndWritesNullForNonFinite) {
  DefectEntry e = sampleEntry();
  const std::string name = std::string("a\"b\\c\n") + '\x01';
  e.image = name;
  e.defect.position_enu_m.y = std::numeric_limits<double>::quiet_NaN();
  e.defect.range_m = std::numeric_limits<double>::infinity();
  e.defect.confidence = std::numeric_limits<float>::quiet_NaN();
  std::array<char, kMaxDefectJsonBytes> buf{};
  const std::string s(buf.data(), formatDefectJson(e, buf));
  EXPECT_NE(s.find("\"image\": \"a\\\"b\\\\c\\u000a\\u0001\""), std::string::npos) << s;
  EXPECT_NE(s.find("\"position_enu_m\": [5.0000, null, -2.0500]"), std::string::npos) << s;
  EXPECT_NE(s.find("\"range_m\": null"), std::string::npos) << s;
  EXPECT_NE(s.find("\"confidence\": null"), std::string::npos) << s;
}

TEST(VisionDefects, JsonRefusesASmallBufferAndFitsTheLongestName) {
  const DefectEntry e = sampleEntry();
  std::array<char, kMaxDefectJsonBytes> buf{};
  const std::size_t n = formatDefectJson(e, buf);
  ASSERT_GT(n, 0u);
  for (std::size_t cut : {std::size_t{0}, std::size_t{1}, n / 2, n - 1}) {
    EXPECT_EQ(formatDefectJson(e, std::span<char>(buf.data(), cut)), 0u) << cut;
  }
  EXPECT_EQ(formatDefectJson(e, std::span<char>(buf.data(), n)), n);
  // The worst case: a name of control characters (6 bytes each when escaped), extreme numbers.
  DefectEntry worst = sampleEntry();
  const std::string name(kMaxImageNameBytes, '\x1f');
  worst.image = name;
  worst.capture_index = worst.index = 0xFFFFFFFFu;
  worst.defect.voxel = {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::min(),
                        std::numeric_limits<std::int32_t>::min()};
  worst.defect.crop_box_px = BoxPx{worst.defect.voxel[0], worst.defect.voxel[0], worst.defect.voxel[0], 0};
  worst.defect.position_enu_m = Vec3{-1e300, -1e300, -1e300};
  worst.defect.range_m = 1e300;
  worst.defect.confidence = -1.17549435e-38f;
  EXPECT_GT(formatDefectJson(worst, buf), 0u);
}

TEST(VisionDefects, DetectionsJsonIsAnArrayEvenWhenEmptyOrFailing) {
  VectorStorage empty;
  DetectionsJsonWriter none(empty);
  EXPECT_TRUE(none.finish());
  EXPECT_EQ(empty.text(), "[]\n");
  EXPECT_FALSE(none.finish());
  EXPECT_FALSE(none.add(sampleEntry()));

  VectorStorage two;
  DetectionsJsonWriter w(two);
  DefectEntry a = sampleEntry(), b = sampleEntry();
  b.capture_index = 4;
  b.index = 0;
  ASSERT_TRUE(w.add(a));
  two.fail_appends = true;  // a failed append leaves no separator behind
  EXPECT_FALSE(w.add(b));
  two.fail_appends = false;
  ASSERT_TRUE(w.add(b));
  ASSERT_TRUE(w.finish());
  EXPECT_EQ(w.written(), 2u);
  EXPECT_EQ(w.failed(), 1u);
  std::array<char, kMaxDefectJsonBytes> buf{};
  const std::string ja(buf.data(), formatDefectJson(a, buf));
  const std::string jb(buf.data(), formatDefectJson(b, buf));
  EXPECT_EQ(two.text(), "[\n" + ja + ",\n" + jb + "\n]\n");

  DefectEntry too_long = sampleEntry();
  const std::string name(kMaxImageNameBytes * 7, '\x1f');
  too_long.image = name;
  VectorStorage s;
  DetectionsJsonWriter t(s);
  EXPECT_FALSE(t.add(too_long));
  EXPECT_TRUE(t.finish());
  EXPECT_EQ(s.text(), "[]\n");
}

TEST(VisionDefects, LogRecordRoundTripsThroughTheSchema) {
  const DefectEntry e = sampleEntry();
  const CropName crop = cropFileName(e.capture_index, e.index);
  const log::DefectRecord r = toLogRecord(e, crop.view());
  EXPECT_EQ(r.confidence, 0.93);  // the float's shortest decimal, not 0.930000007…
  std::array<std::uint8_t, 512> payload{};
  const auto n = log::encodePayload(r, payload);
  ASSERT_TRUE(n.has_value());
  const auto back = log::decodePayload<log::DefectRecord>(std::span<const std::uint8_t>(payload.data(), *n));
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->capture_index, 3u);
  EXPECT_EQ(back->index, 1u);
  EXPECT_EQ(back->image, "images/000003.pgm");
  EXPECT_EQ(back->box_x_min_px, 200);
  EXPECT_EQ(back->box_y_max_px, 230);
  EXPECT_EQ(back->voxel_k, -8);
  EXPECT_EQ(back->face, "-x");
  EXPECT_EQ(back->x_enu_m, 5.0);
  EXPECT_EQ(back->z_enu_m, -2.05);
  EXPECT_EQ(back->range_m, 5.25);
  EXPECT_EQ(back->crop, "crops/000003_01.pgm");
  const log::RecordSchema* s = log::findSchema(static_cast<std::uint16_t>(log::RecordType::kDefect));
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->name, "defect");
  ASSERT_EQ(s->columns.size(), 17u);
  EXPECT_EQ(s->columns[0], "capture_index");
  EXPECT_EQ(s->columns[16], "crop");
  // A truncated payload is malformed, not misread.
  EXPECT_FALSE(log::decodePayload<log::DefectRecord>(std::span<const std::uint8_t>(payload.data(), *n - 1)));
}

// ---- DetectorTask with an ImageSource ---------------------------------------------------------

// One 1×1 conv: logit = (192 − 3·p) / 255 for a grey pixel p, so pixels darker than 64 are crack.
std::vector<std::uint8_t> darknessModel() {
  testing::BuildModel m;
  m.tensors = {{3, 1, 1.0f / 255.0f, -128}, {1, 1, 1.0f / 64.0f, 0}};
  testing::BuildOp o;
  o.kind = OpKind::kConv;
  o.kernel = 1;
  o.stride = 1;
  o.in0 = 0;
  o.out = 1;
  o.cin = 3;
  o.cout = 1;
  o.wq = {-1, -1, -1};
  o.wf = {-1.0f, -1.0f, -1.0f};
  o.bias = {192};
  o.mult = {1077952576};  // 64/255 = 0.50196 · 2^-1
  o.shift = {1};
  o.wscale = {1.0f};
  o.bf = {192.0f / 255.0f};
  m.ops.push_back(o);
  m.input = 0;
  m.output = 1;
  m.max_down = 1;
  m.threshold_logit = 0.0f;
  return testing::serialize(m);
}

struct Picture {
  std::vector<std::uint8_t> rgb;
  std::uint32_t width = 64, height = 48;
  std::string name;
};

// Grey 200 with a dark horizontal crack (grey 20) on rows 20..22, columns 10..49.
Picture crackPicture(std::string name) {
  Picture p;
  p.name = std::move(name);
  p.rgb.assign(p.width * p.height * 3, 200);
  for (std::uint32_t y = 20; y < 23; ++y) {
    for (std::uint32_t x = 10; x < 50; ++x) {
      for (int c = 0; c < 3; ++c) p.rgb[(y * p.width + x) * 3 + c] = 20;
    }
  }
  return p;
}

class VectorSource final : public ImageSource {
 public:
  std::vector<Capture> pending;
  std::vector<std::uint32_t> released;
  std::size_t handed_out = 0;
  bool next(Capture& out) override {
    if (handed_out == pending.size()) return false;
    out = pending[handed_out++];
    return true;
  }
  void release(const Capture& c) override { released.push_back(c.capture_index); }
};

// A wall at x = 5 m facing −x, voxels of 0.25 m (as in detect_test).
class WallMap final : public RayCaster {
 public:
  std::optional<Hit> cast(const Vec3& o, const Vec3& d) const override {
    if (d.x <= 1e-9) return std::nullopt;
    const double t = (5.0 - o.x) / d.x;
    Hit h;
    h.position_enu_m = Vec3{o.x + t * d.x, o.y + t * d.y, o.z + t * d.z};
    h.voxel = {20, static_cast<std::int32_t>(std::floor(h.position_enu_m.y / 0.25)),
               static_cast<std::int32_t>(std::floor(h.position_enu_m.z / 0.25))};
    h.face = entryFace(h.position_enu_m, h.voxel, 0.25, d);
    return h;
  }
};

// Records what it is handed, and cuts the crops while the pixels are valid.
class RecordingSink final : public DefectSink {
 public:
  struct Seen {
    std::uint32_t capture_index;
    std::vector<DefectEntry> defects;
    std::vector<std::string> images;
    std::vector<std::vector<std::uint8_t>> crops;
  };
  std::vector<Seen> seen;
  const VectorSource* source = nullptr;
  void onPicture(const Capture& c, std::span<const DefectEntry> defects) override {
    Seen s{c.capture_index, {defects.begin(), defects.end()}, {}, {}};
    for (const DefectEntry& e : defects) {
      s.images.emplace_back(e.image);
      const BoxPx box = cropBox(e.defect.crop_box_px, c.image.width_px, c.image.height_px);
      std::vector<std::uint8_t> pgm(cropPgmBytes(box));
      EXPECT_EQ(writeCropPgm(c.image, box, pgm), pgm.size());
      s.crops.push_back(std::move(pgm));
    }
    // Not released before the sink has seen it.
    for (std::uint32_t r : source->released) EXPECT_NE(r, c.capture_index);
    seen.push_back(std::move(s));
  }
};

CameraPose lookingEast(Vec3 p) { return CameraPose{p, Quat{0.5, -0.5, 0.5, -0.5}}; }

class VisionDetectorTask : public ::testing::Test {
 protected:
  void SetUp() override {
    bytes_ = darknessModel();
    ASSERT_EQ(model_.parse(bytes_), ModelError::kOk);
    ASSERT_EQ(engine_.configure(model_, EngineConfig{64, 48, true, false, KernelIsa::kAvxVnni, false}), EngineError::kOk);
    boxes_.configure(64 * 48, 16);
    sink_.source = &source_;
  }
  Capture capture(const Picture& p, std::uint32_t index) const {
    Capture c;
    c.image = ImageView{p.rgb.data(), p.width, p.height, 3 * static_cast<std::size_t>(p.width)};
    c.pose = lookingEast(Vec3{0.0, 1.1, 2.1});
    c.capture_index = index;
    c.t_us = 1000 * index;
    c.image_name = p.name;
    return c;
  }
  void runUntilIdle(DetectorTask& task, int max_calls = 1000) {
    for (int i = 0; i < max_calls; ++i) {
      exec::Budget b = exec::Budget::work(7);
      task.run(b);
      if (!task.busy() && source_.handed_out == source_.pending.size()) return;
    }
    FAIL() << "the task did not finish";
  }
  std::vector<std::uint8_t> bytes_;
  Model model_;
  Engine engine_;
  BoxFinder boxes_;
  VectorSource source_;
  WallMap map_;
  RecordingSink sink_;
  const PinholeCamera camera_{50.0, 50.0, 32.0, 24.0, 64, 48};
};

TEST_F(VisionDetectorTask, PicturesFromASourceBecomeDefectsOnTheWall) {
  const Picture a = crackPicture("images/000000.pgm"), b = crackPicture("images/000001.pgm");
  Picture blank = crackPicture("images/000002.pgm");
  std::fill(blank.rgb.begin(), blank.rgb.end(), 200);
  source_.pending = {capture(a, 0), capture(blank, 2), capture(b, 1)};
  DetectorTask task(engine_, boxes_);
  task.connect(source_, camera_, map_, sink_);
  runUntilIdle(task);

  ASSERT_EQ(sink_.seen.size(), 3u);
  EXPECT_EQ(source_.released, (std::vector<std::uint32_t>{0, 2, 1}));
  EXPECT_EQ(task.frames(), 3u);
  EXPECT_EQ(task.counters().detections, 2u);
  EXPECT_EQ(task.counters().defects, 2u);
  EXPECT_EQ(task.counters().unplaced, 0u);
  EXPECT_TRUE(sink_.seen[1].defects.empty());
  for (const auto* s : {&sink_.seen[0], &sink_.seen[2]}) {
    ASSERT_EQ(s->defects.size(), 1u);
    const DefectEntry& e = s->defects[0];
    EXPECT_EQ(e.capture_index, s->capture_index);
    EXPECT_EQ(e.index, 0u);
    EXPECT_EQ(s->images[0], "images/00000" + std::to_string(s->capture_index) + ".pgm");
    EXPECT_EQ(e.defect.crop_box_px.x_min, 10);
    EXPECT_EQ(e.defect.crop_box_px.x_max, 50);
    EXPECT_EQ(e.defect.crop_box_px.y_min, 20);
    EXPECT_EQ(e.defect.crop_box_px.y_max, 23);
    EXPECT_GT(e.defect.confidence, 0.5f);
    // Centroid (30, 21.5) px: 2 px left and 2.5 px above the centre, 5 m away at 50 px focal length.
    EXPECT_EQ(e.defect.face, Face::kNegX);
    EXPECT_NEAR(e.defect.position_enu_m.x, 5.0, 1e-9);
    EXPECT_NEAR(e.defect.position_enu_m.y, 1.1 + 0.2, 1e-9);
    EXPECT_NEAR(e.defect.position_enu_m.z, 2.1 + 0.25, 1e-9);
    EXPECT_EQ(e.defect.voxel[0], 20);
    EXPECT_EQ(e.defect.voxel[1], 5);
    EXPECT_EQ(e.defect.voxel[2], 9);
    // The crop: the box with an 8 px margin, the crack dark in the middle.
    const auto& pgm = s->crops[0];
    ASSERT_FALSE(pgm.empty());
    std::vector<std::uint8_t> rgb(3 * 56 * 19);
    const PnmResult r = decodePnm(pgm, rgb);
    ASSERT_EQ(r.error, ImageError::kOk);
    EXPECT_EQ(r.view.width_px, 56u);
    EXPECT_EQ(r.view.height_px, 19u);
    EXPECT_EQ(r.view.row(0)[0], 200);
    EXPECT_EQ(r.view.row(9)[3 * 28], 20);
  }
  // After release the stored entries no longer view the source's names.
  ASSERT_EQ(task.defects().size(), 1u);
  EXPECT_TRUE(task.defects()[0].image.empty());
}

TEST_F(VisionDetectorTask, RefusedPicturesAreCountedReleasedAndSkipped) {
  const Picture good = crackPicture("images/000001.pgm");
  Picture wide = crackPicture("images/000000.pgm");
  wide.width = 128;  // larger than configured
  wide.rgb.assign(128 * 48 * 3, 200);
  Capture empty = capture(good, 2);
  empty.image.rgb = nullptr;
  source_.pending = {capture(wide, 0), capture(good, 1), empty};
  DetectorTask task(engine_, boxes_);
  task.connect(source_, camera_, map_, sink_);
  runUntilIdle(task);
  EXPECT_EQ(task.frames(), 1u);
  EXPECT_EQ(task.counters().refused, 2u);
  EXPECT_EQ(task.refused(ImageError::kTooLarge), 1u);
  EXPECT_EQ(task.refused(ImageError::kEmpty), 1u);
  EXPECT_EQ(task.lastRefusal(), ImageError::kEmpty);
  EXPECT_EQ(task.lastEngineError(), EngineError::kImage);
  EXPECT_EQ(source_.released, (std::vector<std::uint32_t>{0, 1, 2}));
  ASSERT_EQ(sink_.seen.size(), 1u);
  EXPECT_EQ(sink_.seen[0].capture_index, 1u);
}

TEST_F(VisionDetectorTask, RaysThatMissTheMapAreCountedNotRecorded) {
  const Picture p = crackPicture("images/000000.pgm");
  Capture c = capture(p, 0);
  c.pose = CameraPose{Vec3{}, Quat{0.5, -0.5, -0.5, 0.5}};  // looking west (−x), away from the wall
  source_.pending = {c};
  DetectorTask task(engine_, boxes_);
  task.connect(source_, camera_, map_, sink_);
  runUntilIdle(task);
  EXPECT_EQ(task.counters().detections, 1u);
  EXPECT_EQ(task.counters().unplaced, 1u);
  ASSERT_EQ(sink_.seen.size(), 1u);
  EXPECT_TRUE(sink_.seen[0].defects.empty());
}

TEST_F(VisionDetectorTask, SubmitAbandonsASourcePictureInProgress) {
  const Picture p = crackPicture("images/000000.pgm");
  source_.pending = {capture(p, 0)};
  DetectorTask task(engine_, boxes_);
  task.connect(source_, camera_, map_, sink_);
  exec::Budget b = exec::Budget::work(3);
  task.run(b);
  ASSERT_TRUE(task.busy());
  ASSERT_EQ(task.submit(ImageView{p.rgb.data(), p.width, p.height, 3 * p.width}), EngineError::kOk);
  EXPECT_EQ(task.counters().abandoned, 1u);
  EXPECT_EQ(source_.released, std::vector<std::uint32_t>{0});
  runUntilIdle(task);
  EXPECT_TRUE(task.ready());
  EXPECT_EQ(task.boxes().count(), 1u);
  EXPECT_TRUE(sink_.seen.empty());  // a submitted picture has no pose: boxes only
}

// Counts what it is handed; allocates nothing.
class CountingSink final : public DefectSink {
 public:
  std::size_t pictures = 0, defects = 0;
  void onPicture(const Capture&, std::span<const DefectEntry> d) override {
    ++pictures;
    defects += d.size();
  }
};

TEST_F(VisionDetectorTask, NoAllocationPerPicture) {
  const Picture a = crackPicture("images/000000.pgm");
  for (std::uint32_t i = 0; i < 4; ++i) source_.pending.push_back(capture(a, i));
  source_.released.reserve(8);
  VectorStorage storage;
  std::vector<std::uint8_t> buffer(16 * 1024);
  log::FlightLogWriter writer(storage, buffer, log::LogHeaderInfo{"test", 1, 1});
  CountingSink counting;
  DefectLogger logger(writer, &counting);
  DetectorTask task(engine_, boxes_);
  task.connect(source_, camera_, map_, logger);
  const std::uint64_t before = exec::allocationCount();
  runUntilIdle(task);
  EXPECT_EQ(exec::allocationCount(), before);
  EXPECT_EQ(counting.pictures, 4u);
  EXPECT_EQ(counting.defects, 4u);
  EXPECT_EQ(logger.logged(), 4u);
}

TEST_F(VisionDetectorTask, DefectLoggerWritesOneRecordPerDefect) {
  VectorStorage storage;
  std::vector<std::uint8_t> buffer(16 * 1024);
  log::FlightLogWriter writer(storage, buffer, log::LogHeaderInfo{"test", 1, 1});
  DefectLogger logger(writer, &sink_);
  const Picture a = crackPicture("images/000007.pgm");
  source_.pending = {capture(a, 7)};
  DetectorTask task(engine_, boxes_);
  task.connect(source_, camera_, map_, logger);
  runUntilIdle(task);
  EXPECT_EQ(logger.logged(), 1u);
  EXPECT_EQ(sink_.seen.size(), 1u);  // handed on
  ASSERT_EQ(writer.flush(), exec::IoStatus::kOk);
  log::FlightLogReader reader(storage.bytes);
  std::vector<log::DefectRecord> records;
  for (log::ReadItem item = reader.next(); item.event != log::ReadEvent::kEnd; item = reader.next()) {
    if (item.event != log::ReadEvent::kRecord) continue;
    ASSERT_EQ(item.record.type, static_cast<std::uint16_t>(log::RecordType::kDefect));
    EXPECT_EQ(item.record.timestamp_us, 7000);
    const auto r = log::decodePayload<log::DefectRecord>(item.record.payload);
    ASSERT_TRUE(r.has_value());
    records.push_back(*r);
  }
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].capture_index, 7u);
  EXPECT_EQ(records[0].image, "images/000007.pgm");
  EXPECT_EQ(records[0].face, "-x");
  EXPECT_EQ(records[0].crop, "crops/000007_00.pgm");
  EXPECT_NEAR(records[0].x_enu_m, 5.0, 1e-9);
}

}  // namespace
}  // namespace gatsbi::vision
