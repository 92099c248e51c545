// core's PPM/PGM decoder: what it reads, and the reason for everything it refuses.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/vision/image.hpp"

namespace gatsbi::vision {
namespace {

std::vector<std::uint8_t> bytes(const std::string& header, std::size_t payload, std::uint8_t fill = 7) {
  std::vector<std::uint8_t> b(header.begin(), header.end());
  b.resize(b.size() + payload, fill);
  return b;
}

TEST(VisionImage, DecodesPpmAndPgm) {
  std::vector<std::uint8_t> out(64 * 64 * 3);
  auto p6 = bytes("P6\n4 2\n255\n", 24);
  p6[11] = 200;
  PnmResult r = decodePnm(p6, out);
  ASSERT_EQ(r.error, ImageError::kOk);
  EXPECT_EQ(r.view.width_px, 4u);
  EXPECT_EQ(r.view.height_px, 2u);
  EXPECT_EQ(r.view.stride_bytes, 12u);
  EXPECT_EQ(r.view.rgb[0], 200);
  auto p5 = bytes("P5 # a comment\n# another\n3 2 255\n", 6, 9);
  r = decodePnm(p5, out);
  ASSERT_EQ(r.error, ImageError::kOk);
  EXPECT_EQ(r.view.width_px, 3u);
  EXPECT_EQ(r.view.rgb[3 * 5 + 2], 9);  // grey expanded to RGB
}

TEST(VisionImage, RefusesWithAReason) {
  std::vector<std::uint8_t> out(64 * 64 * 3);
  EXPECT_EQ(decodePnm(bytes("", 0), out).error, ImageError::kNotPnm);
  EXPECT_EQ(decodePnm(bytes("P3\n1 1\n255\n", 3), out).error, ImageError::kNotPnm);
  EXPECT_EQ(decodePnm(bytes("\xFF\xD8\xFF", 100), out).error, ImageError::kNotPnm);  // a JPEG
  EXPECT_EQ(decodePnm(bytes("P6\n4\n", 0), out).error, ImageError::kBadPnmHeader);
  EXPECT_EQ(decodePnm(bytes("P6 0 4 255\n", 0), out).error, ImageError::kBadPnmHeader);
  EXPECT_EQ(decodePnm(bytes("P6 4 4 255", 0), out).error, ImageError::kBadPnmHeader);  // no separator
  EXPECT_EQ(decodePnm(bytes("P6 1234567890 4 255\n", 0), out).error, ImageError::kBadPnmHeader);
  EXPECT_EQ(decodePnm(bytes("P6 4 4 65535\n", 96), out).error, ImageError::kUnsupportedDepth);
  EXPECT_EQ(decodePnm(bytes("P6 4 4 255\n", 47), out).error, ImageError::kTruncated);
  EXPECT_EQ(decodePnm(bytes("P6 100 4 255\n", 1200), out, 64).error, ImageError::kTooLarge);
  std::vector<std::uint8_t> small(10);
  EXPECT_EQ(decodePnm(bytes("P6 4 4 255\n", 48), small).error, ImageError::kBufferTooSmall);
  EXPECT_EQ(toString(ImageError::kTruncated), "image data truncated");
}

}  // namespace
}  // namespace gatsbi::vision
