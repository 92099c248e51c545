#pragma once
// Defect records out of the detector, in the three places they go: the flight log
// (log::DefectRecord), the run folder's detections.json and one PGM crop per defect. Formatting
// only, into a caller's buffer or exec::Storage: core/ opens no file, the caller does.
//
// detections.json is a JSON array with one object per defect, in the order they were found:
//   {"image": "images/000003.pgm", "capture_index": 3, "index": 0, "box_px": [200, 150, 340, 230],
//    "confidence": 0.93, "voxel": [20, 4, 8], "face": "-x", "position_enu_m": [5.0000, 1.1000, 2.1000],
//    "range_m": 5.0000, "crop": "crops/000003_00.pgm"}
// box_px is [x_min, y_min, x_max, y_max), full-resolution pixels; voxel is (i, j, k) of the
// occupied voxel hit (CONTRACT.md: it spans [i·r, (i+1)·r) …); face is named as in faces.csv;
// capture_index is the picture's row in captures.csv; metres have 4 decimals; a value that is
// not finite is written as null.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "core/exec/io.hpp"
#include "core/log/records.hpp"
#include "core/vision/georef.hpp"
#include "core/vision/image.hpp"

namespace gatsbi::vision {

// One defect with the picture it came from.
struct DefectEntry {
  std::uint32_t capture_index = 0;  // the picture's row in captures.csv
  std::uint32_t index = 0;          // the defect's number on its picture (0, 1, …); names the crop
  std::string_view image;           // the picture's file in the run folder (caller-owned); may be empty
  DefectRecord defect;
};

// The crop's file name in the run folder: "crops/<capture_index, 6 digits>_<index, 2 digits>.pgm".
struct CropName {
  std::array<char, 40> text{};
  std::size_t size = 0;
  std::string_view view() const { return {text.data(), size}; }
};
CropName cropFileName(std::uint32_t capture_index, std::uint32_t index);

// The flight-log record of an entry. Its strings view e.image and crop_name: keep them alive
// until the record is written.
log::DefectRecord toLogRecord(const DefectEntry& e, std::string_view crop_name);

// A float confidence as the double with the same shortest decimal (0.93f → 0.93, not
// 0.930000007…), so that the log's CSV and detections.json read the same.
double confidenceAsDouble(float confidence);

// ---- crops ----------------------------------------------------------------------------------

inline constexpr std::int32_t kCropMarginPx = 8;  // context kept around the detection box

// The box grown by margin_px on every side and clipped to the image; empty (width or height 0)
// when the box lies outside the image.
BoxPx cropBox(const BoxPx& box, std::uint32_t width_px, std::uint32_t height_px,
              std::int32_t margin_px = kCropMarginPx);

// Bytes of the crop as binary PGM (header + pixels); 0 for an empty box.
std::size_t cropPgmBytes(const BoxPx& crop);

// Writes the crop (a box inside the image, e.g. from cropBox) as binary PGM: "P5\n<w> <h>\n255\n",
// then grey = (77 R + 150 G + 29 B + 128) / 256 per pixel, which is exact for grey pictures.
// Returns the bytes written; 0 (nothing written) when the box is empty or not inside the image,
// or out is smaller than cropPgmBytes(crop).
std::size_t writeCropPgm(const ImageView& image, const BoxPx& crop, std::span<std::uint8_t> out);

// ---- detections.json ------------------------------------------------------------------------

// Enough for any entry whose image name is at most kMaxImageNameBytes.
inline constexpr std::size_t kMaxImageNameBytes = 256;
inline constexpr std::size_t kMaxDefectJsonBytes = 512 + 6 * kMaxImageNameBytes;

// One object of detections.json (no separator, no newline). Returns its length; 0 when out is
// too small (then out holds nothing usable).
std::size_t formatDefectJson(const DefectEntry& e, std::span<char> out);

// detections.json through the caller's Storage: "[" with the first add() (or at finish()), then
// the objects separated by ",\n", then "\n]\n" at finish(). Finished, the bytes are valid JSON,
// an empty array when nothing was added. One object is formatted on the stack; no allocation.
class DetectionsJsonWriter {
 public:
  explicit DetectionsJsonWriter(exec::Storage& out) : out_(out) {}
  // False (and counted in failed()) when the entry cannot be formatted or the append fails.
  bool add(const DefectEntry& e);
  // Closes the array and flushes the storage. Later add()s fail.
  bool finish();
  std::uint64_t written() const { return written_; }
  std::uint64_t failed() const { return failed_; }
  bool finished() const { return finished_; }

 private:
  bool put(std::string_view bytes);
  exec::Storage& out_;
  bool opened_ = false;
  bool finished_ = false;
  std::uint64_t written_ = 0;
  std::uint64_t failed_ = 0;
};

}  // namespace gatsbi::vision
