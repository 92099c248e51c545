#pragma once
// Host-only JPEG / PNG decoding for the vision benchmark and tests (libjpeg, libpng). Never linked
// into core/ or the flight binary. Errors are returned as text, never thrown or exit()ed.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/vision/image.hpp"

namespace gatsbi::vision::host {

struct RgbImage {
  std::vector<std::uint8_t> rgb;  // interleaved, stride 3 · width
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
  ImageView view() const { return ImageView{rgb.data(), width_px, height_px, 3 * static_cast<std::size_t>(width_px)}; }
};

struct GreyImage {
  std::vector<std::uint8_t> value;
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
};

// JPEG or PNG (chosen by the leading bytes; PPM/PGM through core's decoder), any colour type, to RGB.
bool decodeRgb(std::span<const std::uint8_t> bytes, RgbImage& out, std::string& error);
// PNG to 8-bit grey (colour masks are converted to luminance).
bool decodeGreyPng(std::span<const std::uint8_t> bytes, GreyImage& out, std::string& error);

bool readFile(const std::string& path, std::vector<std::uint8_t>& bytes, std::string& error);
bool loadRgb(const std::string& path, RgbImage& out, std::string& error);
bool loadGreyPng(const std::string& path, GreyImage& out, std::string& error);

}  // namespace gatsbi::vision::host
