#pragma once
// Images as the detector takes them: 8-bit RGB, interleaved, rows `stride_bytes` apart. The camera
// driver (or a test) owns the pixels; the detector only reads them.
//
// decodePnm() is the one image decoder in core/: binary PPM (P6, maxval 255) or PGM (P5, grey
// expanded to RGB), the uncompressed format the SITL camera writes. It never allocates: it
// decodes into a caller-provided buffer and refuses, with a reason, anything it does not read.
// JPEG and PNG are decoded by host tools only (tools/crackdet/image_io), never in core/.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace gatsbi::vision {

struct ImageView {
  const std::uint8_t* rgb = nullptr;
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
  std::size_t stride_bytes = 0;  // ≥ 3 · width_px
  const std::uint8_t* row(std::uint32_t y) const { return rgb + y * stride_bytes; }
};

enum class ImageError : std::uint8_t {
  kOk = 0,
  kEmpty,            // null pixels or zero size
  kBadStride,        // stride smaller than a row
  kTooLarge,         // larger than the detector was configured for
  kBadSize,          // width or height not a multiple of the network's coarsest stride
  kNotPnm,           // unknown magic
  kBadPnmHeader,     // malformed or out-of-range width, height or maxval
  kUnsupportedDepth, // maxval other than 255
  kTruncated,        // fewer pixel bytes than the header promises
  kBufferTooSmall,   // the caller's buffer cannot hold the decoded image
};
std::string_view toString(ImageError e);

struct PnmResult {
  ImageError error = ImageError::kOk;
  ImageView view;  // into the caller's buffer, stride = 3 · width
};

// Decodes P6 / P5 from bytes into out (3 · width · height bytes needed). Images wider or taller
// than max_side_px are refused before anything is written.
PnmResult decodePnm(std::span<const std::uint8_t> bytes, std::span<std::uint8_t> out,
                    std::uint32_t max_side_px = 8192);

}  // namespace gatsbi::vision
