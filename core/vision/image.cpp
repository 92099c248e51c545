#include "core/vision/image.hpp"

#include <cstring>

namespace gatsbi::vision {

std::string_view toString(ImageError e) {
  switch (e) {
    case ImageError::kOk: return "ok";
    case ImageError::kEmpty: return "image is empty";
    case ImageError::kBadStride: return "image stride smaller than a row";
    case ImageError::kTooLarge: return "image larger than the configured maximum";
    case ImageError::kBadSize: return "image size not a multiple of the network stride";
    case ImageError::kNotPnm: return "not a binary PPM/PGM image";
    case ImageError::kBadPnmHeader: return "malformed PPM/PGM header";
    case ImageError::kUnsupportedDepth: return "PPM/PGM maxval other than 255";
    case ImageError::kTruncated: return "image data truncated";
    case ImageError::kBufferTooSmall: return "decode buffer too small";
  }
  return "unknown image error";
}

namespace {

bool isSpace(std::uint8_t c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

// Skips whitespace and '#' comments, then reads a decimal number of at most 9 digits.
bool readNumber(std::span<const std::uint8_t> b, std::size_t& pos, std::uint32_t& value) {
  while (pos < b.size()) {
    if (isSpace(b[pos])) {
      ++pos;
    } else if (b[pos] == '#') {
      while (pos < b.size() && b[pos] != '\n' && b[pos] != '\r') ++pos;
    } else {
      break;
    }
  }
  std::uint32_t v = 0;
  int digits = 0;
  while (pos < b.size() && b[pos] >= '0' && b[pos] <= '9') {
    if (++digits > 9) return false;
    v = v * 10 + static_cast<std::uint32_t>(b[pos] - '0');
    ++pos;
  }
  value = v;
  return digits > 0;
}

}  // namespace

PnmResult decodePnm(std::span<const std::uint8_t> bytes, std::span<std::uint8_t> out, std::uint32_t max_side_px) {
  PnmResult r;
  if (bytes.size() < 2 || bytes[0] != 'P' || (bytes[1] != '6' && bytes[1] != '5')) {
    r.error = ImageError::kNotPnm;
    return r;
  }
  const bool grey = bytes[1] == '5';
  std::size_t pos = 2;
  std::uint32_t w = 0, h = 0, maxval = 0;
  if (!readNumber(bytes, pos, w) || !readNumber(bytes, pos, h) || !readNumber(bytes, pos, maxval)) {
    r.error = ImageError::kBadPnmHeader;
    return r;
  }
  // Exactly one whitespace byte separates the header from the pixels.
  if (pos >= bytes.size() || !isSpace(bytes[pos])) {
    r.error = ImageError::kBadPnmHeader;
    return r;
  }
  ++pos;
  if (w == 0 || h == 0 || maxval == 0 || maxval > 65535) {
    r.error = ImageError::kBadPnmHeader;
    return r;
  }
  if (w > max_side_px || h > max_side_px) {
    r.error = ImageError::kTooLarge;
    return r;
  }
  if (maxval != 255) {
    r.error = ImageError::kUnsupportedDepth;
    return r;
  }
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  const std::size_t need_in = grey ? pixels : 3 * pixels;
  if (bytes.size() - pos < need_in) {
    r.error = ImageError::kTruncated;
    return r;
  }
  if (out.size() < 3 * pixels) {
    r.error = ImageError::kBufferTooSmall;
    return r;
  }
  const std::uint8_t* src = bytes.data() + pos;
  if (grey) {
    for (std::size_t i = 0; i < pixels; ++i) out[3 * i] = out[3 * i + 1] = out[3 * i + 2] = src[i];
  } else {
    std::memcpy(out.data(), src, 3 * pixels);
  }
  r.view = ImageView{out.data(), w, h, 3 * static_cast<std::size_t>(w)};
  return r;
}

}  // namespace gatsbi::vision
