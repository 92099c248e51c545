#include "core/vision/defects.hpp"

#include <charconv>
#include <cmath>
#include <cstring>

namespace gatsbi::vision {
namespace {

// Appends to a fixed buffer; once something does not fit, everything after is refused.
class Out {
 public:
  explicit Out(std::span<char> buf) : buf_(buf) {}
  void raw(std::string_view s) {
    if (!ok_ || s.size() > buf_.size() - n_) {
      ok_ = false;
      return;
    }
    std::memcpy(buf_.data() + n_, s.data(), s.size());
    n_ += s.size();
  }
  void ch(char c) { raw(std::string_view(&c, 1)); }
  // Decimal, zero-padded to min_digits (after the sign).
  void integer(std::int64_t v, int min_digits = 1) {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof(tmp), v);
    const char* digits = tmp;
    if (v < 0) {
      ch('-');
      ++digits;
    }
    for (auto n = r.ptr - digits; n < min_digits; ++n) ch('0');
    raw(std::string_view(digits, static_cast<std::size_t>(r.ptr - digits)));
  }
  void metres(double v) {
    if (!std::isfinite(v)) return raw("null");
    char tmp[48];
    const auto r = std::to_chars(tmp, tmp + sizeof(tmp), v, std::chars_format::fixed, 4);
    if (r.ec != std::errc{}) return raw("null");
    raw(std::string_view(tmp, static_cast<std::size_t>(r.ptr - tmp)));
  }
  void shortest(float v) {
    if (!std::isfinite(v)) return raw("null");
    char tmp[32];
    const auto r = std::to_chars(tmp, tmp + sizeof(tmp), v);
    raw(std::string_view(tmp, static_cast<std::size_t>(r.ptr - tmp)));
  }
  // A JSON string: quotes, backslashes and control characters escaped; other bytes as they are.
  void string(std::string_view s) {
    ch('"');
    for (const char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        ch('\\');
        ch(c);
      } else if (u < 0x20) {
        static constexpr char kHex[] = "0123456789abcdef";
        raw("\\u00");
        ch(kHex[u >> 4]);
        ch(kHex[u & 0xF]);
      } else {
        ch(c);
      }
    }
    ch('"');
  }
  bool ok() const { return ok_; }
  std::size_t size() const { return n_; }

 private:
  std::span<char> buf_;
  std::size_t n_ = 0;
  bool ok_ = true;
};

}  // namespace

CropName cropFileName(std::uint32_t capture_index, std::uint32_t index) {
  CropName name;
  Out o(name.text);
  o.raw("crops/");
  o.integer(capture_index, 6);
  o.ch('_');
  o.integer(index, 2);
  o.raw(".pgm");
  name.size = o.size();  // always fits: 6 + 10 + 1 + 10 + 4 < 40
  return name;
}

double confidenceAsDouble(float confidence) {
  if (!std::isfinite(confidence)) return static_cast<double>(confidence);
  char tmp[32];
  const auto w = std::to_chars(tmp, tmp + sizeof(tmp), confidence);
  double d = 0.0;
  const auto r = std::from_chars(tmp, w.ptr, d);
  return r.ec == std::errc{} ? d : static_cast<double>(confidence);
}

log::DefectRecord toLogRecord(const DefectEntry& e, std::string_view crop_name) {
  log::DefectRecord r;
  r.capture_index = e.capture_index;
  r.index = e.index;
  r.image = e.image;
  r.box_x_min_px = e.defect.crop_box_px.x_min;
  r.box_y_min_px = e.defect.crop_box_px.y_min;
  r.box_x_max_px = e.defect.crop_box_px.x_max;
  r.box_y_max_px = e.defect.crop_box_px.y_max;
  r.confidence = confidenceAsDouble(e.defect.confidence);
  r.voxel_i = e.defect.voxel[0];
  r.voxel_j = e.defect.voxel[1];
  r.voxel_k = e.defect.voxel[2];
  r.face = toString(e.defect.face);
  r.x_enu_m = e.defect.position_enu_m.x;
  r.y_enu_m = e.defect.position_enu_m.y;
  r.z_enu_m = e.defect.position_enu_m.z;
  r.range_m = e.defect.range_m;
  r.crop = crop_name;
  return r;
}

BoxPx cropBox(const BoxPx& box, std::uint32_t width_px, std::uint32_t height_px, std::int32_t margin_px) {
  // In 64 bits: a hostile box or margin must not overflow.
  auto clip = [](std::int64_t v, std::int64_t hi) { return static_cast<std::int32_t>(v < 0 ? 0 : (v > hi ? hi : v)); };
  const std::int64_t m = margin_px < 0 ? 0 : margin_px;
  BoxPx c;
  c.x_min = clip(static_cast<std::int64_t>(box.x_min) - m, width_px);
  c.y_min = clip(static_cast<std::int64_t>(box.y_min) - m, height_px);
  c.x_max = clip(static_cast<std::int64_t>(box.x_max) + m, width_px);
  c.y_max = clip(static_cast<std::int64_t>(box.y_max) + m, height_px);
  if (c.x_max < c.x_min) c.x_max = c.x_min;
  if (c.y_max < c.y_min) c.y_max = c.y_min;
  return c;
}

namespace {
std::size_t pgmHeader(const BoxPx& crop, std::span<char> out) {
  Out o(out);
  o.raw("P5\n");
  o.integer(crop.width());
  o.ch(' ');
  o.integer(crop.height());
  o.raw("\n255\n");
  return o.ok() ? o.size() : 0;
}
}  // namespace

std::size_t cropPgmBytes(const BoxPx& crop) {
  if (crop.width() <= 0 || crop.height() <= 0) return 0;
  char header[40];
  return pgmHeader(crop, header) + static_cast<std::size_t>(crop.width()) * static_cast<std::size_t>(crop.height());
}

std::size_t writeCropPgm(const ImageView& image, const BoxPx& crop, std::span<std::uint8_t> out) {
  if (image.rgb == nullptr || crop.width() <= 0 || crop.height() <= 0 || crop.x_min < 0 || crop.y_min < 0 ||
      static_cast<std::uint32_t>(crop.x_max) > image.width_px ||
      static_cast<std::uint32_t>(crop.y_max) > image.height_px) {
    return 0;
  }
  const std::size_t total = cropPgmBytes(crop);
  if (out.size() < total) return 0;
  char header[40];
  const std::size_t h = pgmHeader(crop, header);
  std::memcpy(out.data(), header, h);
  std::uint8_t* dst = out.data() + h;
  for (std::int32_t y = crop.y_min; y < crop.y_max; ++y) {
    const std::uint8_t* src = image.row(static_cast<std::uint32_t>(y)) + 3 * static_cast<std::size_t>(crop.x_min);
    for (std::int32_t x = crop.x_min; x < crop.x_max; ++x, src += 3) {
      *dst++ = static_cast<std::uint8_t>((77u * src[0] + 150u * src[1] + 29u * src[2] + 128u) >> 8);
    }
  }
  return total;
}

std::size_t formatDefectJson(const DefectEntry& e, std::span<char> out) {
  const DefectRecord& d = e.defect;
  Out o(out);
  o.raw("{\"image\": ");
  o.string(e.image);
  o.raw(", \"capture_index\": ");
  o.integer(e.capture_index);
  o.raw(", \"index\": ");
  o.integer(e.index);
  o.raw(", \"box_px\": [");
  o.integer(d.crop_box_px.x_min);
  o.raw(", ");
  o.integer(d.crop_box_px.y_min);
  o.raw(", ");
  o.integer(d.crop_box_px.x_max);
  o.raw(", ");
  o.integer(d.crop_box_px.y_max);
  o.raw("], \"confidence\": ");
  o.shortest(d.confidence);
  o.raw(", \"voxel\": [");
  o.integer(d.voxel[0]);
  o.raw(", ");
  o.integer(d.voxel[1]);
  o.raw(", ");
  o.integer(d.voxel[2]);
  o.raw("], \"face\": ");
  o.string(toString(d.face));
  o.raw(", \"position_enu_m\": [");
  o.metres(d.position_enu_m.x);
  o.raw(", ");
  o.metres(d.position_enu_m.y);
  o.raw(", ");
  o.metres(d.position_enu_m.z);
  o.raw("], \"range_m\": ");
  o.metres(d.range_m);
  o.raw(", \"crop\": ");
  o.string(cropFileName(e.capture_index, e.index).view());
  o.ch('}');
  return o.ok() ? o.size() : 0;
}

bool DetectionsJsonWriter::put(std::string_view bytes) {
  const exec::IoResult r =
      out_.append(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  return r.status == exec::IoStatus::kOk && r.bytes == bytes.size();
}

bool DetectionsJsonWriter::add(const DefectEntry& e) {
  char buf[kMaxDefectJsonBytes + 3];
  // The separator (or the opening bracket) goes out with the object, in one append, so a failed
  // append never leaves a dangling comma.
  std::size_t n = 0;
  if (!opened_) {
    buf[n++] = '[';
    buf[n++] = '\n';
  } else {
    buf[n++] = ',';
    buf[n++] = '\n';
  }
  const std::size_t len = finished_ ? 0 : formatDefectJson(e, std::span<char>(buf + n, sizeof(buf) - n));
  if (len == 0 || !put(std::string_view(buf, n + len))) {
    ++failed_;
    return false;
  }
  opened_ = true;
  ++written_;
  return true;
}

bool DetectionsJsonWriter::finish() {
  if (finished_) return false;
  finished_ = true;
  const bool ok = put(opened_ ? "\n]\n" : "[]\n");
  return ok && out_.flush() == exec::IoStatus::kOk;
}

}  // namespace gatsbi::vision
