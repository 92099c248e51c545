// firmware/detector_setup: the committed model sets up; a missing, truncated, corrupt or
// wrong-version model file, or a camera picture size the network cannot take, is refused with a
// reason for the log and a short text for the ground station, never a crash. A picture of the
// wrong size at run time is refused by the task, which keeps running.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/auxv.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "firmware/detector_setup.hpp"
#include "test/unit/vision/model_builder.hpp"
#include "test/unit/vision/vision_test_util.hpp"

namespace gatsbi::firmware {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> committedModel() {
  auto b = vision::testutil::readBytes(vision::testutil::modelPath());
  EXPECT_FALSE(b.empty()) << vision::testutil::modelPath();
  return b;
}

DetectorOptions options544() {
  DetectorOptions o = detectorOptionsFrom(config::Params{});
  o.image_width_px = 544;
  o.image_height_px = 384;
  return o;
}

void expectRefused(const DetectorSetup& s, const std::string& in_reason, const std::string& in_ground) {
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.parts, nullptr);
  EXPECT_EQ(s.reason.rfind("crack detector off: ", 0), 0u) << s.reason;
  EXPECT_NE(s.reason.find(in_reason), std::string::npos) << s.reason;
  EXPECT_NE(s.ground_text.find(in_ground), std::string::npos) << s.ground_text;
  EXPECT_LE(s.ground_text.size(), kGroundTextChars);
  EXPECT_EQ(s.reason.find('\n'), std::string::npos) << "one line";
}

TEST(DetectorSetup, CommittedModelSetsUpAndDetects) {
  const DetectorSetup s = setUpDetectorFromBytes(committedModel(), "models/crackdet-v1.gcm", options544());
  ASSERT_TRUE(s.ok()) << s.reason;
  EXPECT_TRUE(s.reason.empty());
  EXPECT_NE(s.summary.find("crack detector on: models/crackdet-v1.gcm, 544x384 px, int8 "), std::string::npos)
      << s.summary;
  // The best kernels this CPU has, AArch64 dot product included (told through HWCAP).
  const vision::KernelIsa best = vision::bestIsaAtOrBelow(vision::KernelIsa::kAvxVnni, vision::CpuInfo{getauxval(AT_HWCAP)});
  EXPECT_EQ(s.parts->engine.isa(), best);
  EXPECT_NE(s.summary.find(std::string(vision::toString(best))), std::string::npos);
  std::printf("[ info ] %s\n", s.summary.c_str());
  // Intrinsics from the 30° half field of view, square pixels.
  EXPECT_NEAR(s.parts->camera.fx_px, 272.0 / std::tan(30.0 * 3.14159265358979323846 / 180.0), 1e-9);
  EXPECT_EQ(s.parts->camera.fy_px, s.parts->camera.fx_px);
  EXPECT_EQ(s.parts->camera.cx_px, 272.0);
  EXPECT_EQ(s.parts->camera.cy_px, 192.0);
  // The task runs a picture to the end.
  std::vector<std::uint8_t> grey(544 * 384 * 3, 128);
  vision::DetectorTask& task = s.parts->task;
  ASSERT_EQ(task.submit(vision::ImageView{grey.data(), 544, 384, 544 * 3}), vision::EngineError::kOk);
  for (int i = 0; i < 100 && !task.ready(); ++i) {
    exec::Budget b = exec::Budget::work(100);
    task.run(b);
  }
  EXPECT_TRUE(task.ready());
  // Wrong sizes at run time are refused by reason and the task stays usable.
  EXPECT_EQ(task.submit(vision::ImageView{grey.data(), 540, 384, 540 * 3}), vision::EngineError::kImage);
  EXPECT_EQ(task.lastRefusal(), vision::ImageError::kBadSize);
  EXPECT_EQ(task.submit(vision::ImageView{grey.data(), 544, 392, 544 * 3}), vision::EngineError::kImage);
  EXPECT_EQ(task.lastRefusal(), vision::ImageError::kTooLarge);
  EXPECT_EQ(task.counters().refused, 2u);
  EXPECT_EQ(task.submit(vision::ImageView{grey.data(), 544, 384, 544 * 3}), vision::EngineError::kOk);
}

TEST(DetectorSetup, TruncatedModelIsRefused) {
  auto b = committedModel();
  b.resize(b.size() - 1000);
  expectRefused(setUpDetectorFromBytes(b, "m.gcm", options544()), "m.gcm: model file size differs from its header",
                "model truncated");
  expectRefused(setUpDetectorFromBytes(std::vector<std::uint8_t>(b.begin(), b.begin() + 20), "m.gcm", options544()),
                "too short", "model truncated");
  expectRefused(setUpDetectorFromBytes({}, "m.gcm", options544()), "too short", "model truncated");
}

TEST(DetectorSetup, CorruptModelIsRefused) {
  auto b = committedModel();
  b[b.size() / 2] ^= 0x40;
  expectRefused(setUpDetectorFromBytes(b, "m.gcm", options544()), "checksum", "model corrupt");
  auto magic = committedModel();
  magic[0] = 'X';
  expectRefused(setUpDetectorFromBytes(magic, "m.gcm", options544()), "bad magic", "not a model file");
}

TEST(DetectorSetup, WrongVersionIsRefusedWithTheVersionFound) {
  auto b = committedModel();
  const std::uint16_t v2 = 2;
  std::memcpy(b.data() + 4, &v2, 2);
  vision::testing::fixChecksum(b);  // a well-formed file of another version
  expectRefused(setUpDetectorFromBytes(b, "m.gcm", options544()),
                "unsupported model file version 2 (this build reads version 1)", "model version");
}

TEST(DetectorSetup, PictureSizeTheNetworkCannotTakeIsRefused) {
  DetectorOptions o = options544();
  o.image_width_px = 540;
  expectRefused(setUpDetectorFromBytes(committedModel(), "m.gcm", o),
                "camera pictures of 540x384 px (camera.image_width_px, camera.image_height_px) are not a multiple "
                "of 8 px",
                "image size 540x384");
  o = options544();
  o.image_height_px = 0;
  expectRefused(setUpDetectorFromBytes(committedModel(), "m.gcm", o), "544x0", "image size");
  o = options544();
  o.image_width_px = 16384;  // beyond what the engine holds
  expectRefused(setUpDetectorFromBytes(committedModel(), "m.gcm", o), "engine configuration invalid", "engine");
}

TEST(DetectorSetup, FilesAreReadAndMissingOnesRefused) {
  expectRefused(setUpDetector("", config::Params{}), "no model file configured", "no model file");
  std::string dir = (fs::temp_directory_path() / "gatsbi-detector-XXXXXX").string();
  ASSERT_NE(mkdtemp(dir.data()), nullptr);
  const std::string missing = dir + "/missing.gcm";
  expectRefused(setUpDetector(missing, config::Params{}), "cannot open " + missing, "unreadable");
  expectRefused(setUpDetector(dir, config::Params{}), "not a regular file", "unreadable");
  const std::string good = dir + "/crackdet.gcm";
  {
    const auto b = committedModel();
    std::ofstream out(good, std::ios::binary);
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  }
  const DetectorSetup s = setUpDetector(good, config::Params{});  // camera.image_*_px default to 544 × 384
  EXPECT_TRUE(s.ok()) << s.reason;
  EXPECT_NE(s.summary.find(good), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gatsbi::firmware
