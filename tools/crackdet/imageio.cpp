#include "tools/crackdet/imageio.hpp"

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

#include <jpeglib.h>
#include <png.h>

namespace gatsbi::vision::host {
namespace {

constexpr std::uint32_t kMaxSidePx = 16384;

struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void jpegErrorExit(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}
void jpegSilence(j_common_ptr, int) {}

// libjpeg reports errors by longjmp; only plain data lives across the jump.
bool decodeJpeg(std::span<const std::uint8_t> bytes, RgbImage& out, std::string& error) {
  jpeg_decompress_struct cinfo;
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpegErrorExit;
  err.mgr.emit_message = jpegSilence;
  err.message[0] = '\0';
  // Modified after setjmp and read after a longjmp: must be volatile.
  std::uint8_t* volatile pixels = nullptr;
  if (setjmp(err.jump) != 0) {
    jpeg_destroy_decompress(&cinfo);
    std::free(pixels);
    error = std::string("jpeg: ") + err.message;
    return false;
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&cinfo, TRUE);
  cinfo.out_color_space = JCS_RGB;
  jpeg_start_decompress(&cinfo);
  const std::uint32_t w = cinfo.output_width, h = cinfo.output_height;
  if (w == 0 || h == 0 || w > kMaxSidePx || h > kMaxSidePx || cinfo.output_components != 3) {
    jpeg_destroy_decompress(&cinfo);
    error = "jpeg: unsupported size or components";
    return false;
  }
  pixels = static_cast<std::uint8_t*>(std::malloc(static_cast<std::size_t>(w) * h * 3));
  if (pixels == nullptr) {
    jpeg_destroy_decompress(&cinfo);
    error = "jpeg: out of memory";
    return false;
  }
  while (cinfo.output_scanline < h) {
    JSAMPROW row = static_cast<std::uint8_t*>(pixels) + static_cast<std::size_t>(cinfo.output_scanline) * w * 3;
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  std::uint8_t* done = pixels;
  out.rgb.assign(done, done + static_cast<std::size_t>(w) * h * 3);
  std::free(pixels);
  out.width_px = w;
  out.height_px = h;
  return true;
}

bool decodePng(std::span<const std::uint8_t> bytes, std::uint32_t format, std::vector<std::uint8_t>& pixels,
               std::uint32_t& w, std::uint32_t& h, std::string& error) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, bytes.data(), bytes.size())) {
    error = std::string("png: ") + image.message;
    return false;
  }
  if (image.width == 0 || image.height == 0 || image.width > kMaxSidePx || image.height > kMaxSidePx) {
    png_image_free(&image);
    error = "png: unsupported size";
    return false;
  }
  image.format = format;
  pixels.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr)) {
    error = std::string("png: ") + image.message;
    png_image_free(&image);
    return false;
  }
  w = image.width;
  h = image.height;
  return true;
}

}  // namespace

bool decodeRgb(std::span<const std::uint8_t> bytes, RgbImage& out, std::string& error) {
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) return decodeJpeg(bytes, out, error);
  if (bytes.size() >= 8 && png_sig_cmp(bytes.data(), 0, 8) == 0) {
    return decodePng(bytes, PNG_FORMAT_RGB, out.rgb, out.width_px, out.height_px, error);
  }
  if (bytes.size() >= 2 && bytes[0] == 'P' && (bytes[1] == '5' || bytes[1] == '6')) {
    out.rgb.resize(bytes.size() * 3);  // enough: every pixel takes at least one input byte
    const PnmResult r = decodePnm(bytes, out.rgb, kMaxSidePx);
    if (r.error != ImageError::kOk) {
      error = std::string("pnm: ") + std::string(toString(r.error));
      return false;
    }
    out.width_px = r.view.width_px;
    out.height_px = r.view.height_px;
    out.rgb.resize(3 * static_cast<std::size_t>(out.width_px) * out.height_px);
    return true;
  }
  error = "not a JPEG, PNG or PPM image";
  return false;
}

bool decodeGreyPng(std::span<const std::uint8_t> bytes, GreyImage& out, std::string& error) {
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) {
    error = "mask is not a PNG";
    return false;
  }
  return decodePng(bytes, PNG_FORMAT_GRAY, out.value, out.width_px, out.height_px, error);
}

bool readFile(const std::string& path, std::vector<std::uint8_t>& bytes, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot open " + path;
    return false;
  }
  bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

bool loadRgb(const std::string& path, RgbImage& out, std::string& error) {
  std::vector<std::uint8_t> bytes;
  if (!readFile(path, bytes, error)) return false;
  if (!decodeRgb(bytes, out, error)) {
    error = path + ": " + error;
    return false;
  }
  return true;
}

bool loadGreyPng(const std::string& path, GreyImage& out, std::string& error) {
  std::vector<std::uint8_t> bytes;
  if (!readFile(path, bytes, error)) return false;
  if (!decodeGreyPng(bytes, out, error)) {
    error = path + ": " + error;
    return false;
  }
  return true;
}

}  // namespace gatsbi::vision::host
