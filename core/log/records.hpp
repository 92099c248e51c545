#pragma once
// Record types and their payload schemas. Each payload type lists its fields once, in fields();
// the encoder, the decoder, the column names of the CSV tool and the schema table are all
// generated from that one list, so they cannot disagree.
//
// Adding a type: give it the next free RecordType number (never reuse one), write a struct like
// the ones below, and add one line to the table in schema.cpp. Evolving a type: append fields only;
// decoders ignore trailing bytes, so an old reader still reads the fields it knows.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <type_traits>

#include "core/log/codec.hpp"

namespace gatsbi::log {

enum class RecordType : std::uint16_t {
  kText = 1,          // TextRecord
  kTaskCounters = 2,  // TaskCountersRecord
  kError = 3,         // ErrorRecord
  kConfig = 4,        // ConfigRecord
  kKv = 5,            // KvRecord
  kBinary = 6,        // BinaryRecord
  kDefect = 7,        // DefectRecord
};

enum class Severity : std::uint8_t { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3, kCritical = 4 };

// "debug" .. "critical"; empty for a value outside the enum (a newer writer's severity).
std::string_view severityName(Severity severity);

// Strings and byte blobs are stored as u16 length + bytes.
inline constexpr std::size_t kMaxFieldBytes = 0xFFFF;

using Bytes = std::span<const std::uint8_t>;

struct TextRecord {
  static constexpr RecordType kType = RecordType::kText;
  static constexpr std::string_view kName = "text";
  Severity severity = Severity::kInfo;
  std::string_view message;
  template <class S, class V>
  static constexpr void fields(S& s, V& v) {
    v.field("severity", s.severity);
    v.field("message", s.message);
  }
};

// One task's counters, as kept by the scheduler (DESIGN §4).
struct TaskCountersRecord {
  static constexpr RecordType kType = RecordType::kTaskCounters;
  static constexpr std::string_view kName = "task_counters";
  std::string_view task;
  std::uint64_t runs = 0;
  std::int64_t min_us = 0;
  std::int64_t max_us = 0;
  double mean_us = 0.0;
  std::uint64_t overruns = 0;
  std::uint64_t slips = 0;
  template <class S, class V>
  static constexpr void fields(S& s, V& v) {
    v.field("task", s.task);
    v.field("runs", s.runs);
    v.field("min_us", s.min_us);
    v.field("max_us", s.max_us);
    v.field("mean_us", s.mean_us);
    v.field("overruns", s.overruns);
    v.field("slips", s.slips);
  }
};

// An internal error or fault, with how often it happened and where ("map.integrate", "link.rx").
struct ErrorRecord {
  static constexpr RecordType kType = RecordType::kError;
  static constexpr std::string_view kName = "error";
  std::uint32_t code = 0;
  std::uint32_t count = 0;
  std::string_view place;
  template <class S, class V>
  static constexpr void fields(S& s, V& v) {
    v.field("code", s.code);
    v.field("count", s.count);
    v.field("place", s.place);
  }
};

// The configuration text the executive started with, split into parts that each fit a record.
struct ConfigRecord {
  static constexpr RecordType kType = RecordType::kConfig;
  static constexpr std::string_view kName = "config";
  std::uint16_t part = 0;   // 0-based
  std::uint16_t parts = 1;  // how many parts the text has
  std::string_view text;
  template <class S, class V>
  static constexpr void fields(S& s, V& v) {
    v.field("part", s.part);
    v.field("parts", s.parts);
    v.field("text", s.text);
  }
};

struct KvRecord {
  static constexpr RecordType kType = RecordType::kKv;
  static constexpr std::string_view kName = "kv";
  std::string_view key;
  std::string_view value;
  template <class S, class V>
  static constexpr void fields(S& s, V& v) {
    v.field("key", s.key);
    v.field("value", s.value);
  }
};

// Opaque bytes; tag says what they are to whoever wrote them.
struct BinaryRecord {
  static constexpr RecordType kType = RecordType::kBinary;
  static constexpr std::string_view kName = "binary";
  std::uint32_t tag = 0;
  Bytes data;
  template <class S, class V>
  static constexpr void fields(S& s, V& v) {
    v.field("tag", s.tag);
    v.field("data", s.data);
  }
};

// A crack the onboard detector found on a picture and placed on a voxel face of the map
// (core/vision/defects.hpp fills it; the run folder's detections.json has the same rows).
struct DefectRecord {
  static constexpr RecordType kType = RecordType::kDefect;
  static constexpr std::string_view kName = "defect";
  std::uint32_t capture_index = 0;  // the picture's row in captures.csv
  std::uint32_t index = 0;          // the defect's number on its picture
  std::string_view image;           // the picture's file in the run folder; may be empty
  std::int32_t box_x_min_px = 0;    // detection box, [min, max) in full-resolution pixels
  std::int32_t box_y_min_px = 0;
  std::int32_t box_x_max_px = 0;
  std::int32_t box_y_max_px = 0;
  double confidence = 0.0;          // crack probability, 0..1
  std::int32_t voxel_i = 0;         // the occupied voxel the centroid's ray hits
  std::int32_t voxel_j = 0;
  std::int32_t voxel_k = 0;
  std::string_view face;            // the face the ray enters through: +x -x +y -y +z -z
  double x_enu_m = 0.0;             // the hit point, local ENU
  double y_enu_m = 0.0;
  double z_enu_m = 0.0;
  double range_m = 0.0;             // camera to hit point
  std::string_view crop;            // the crop's file in the run folder; may be empty
  template <class S, class V>
  static constexpr void fields(S& s, V& v) {
    v.field("capture_index", s.capture_index);
    v.field("index", s.index);
    v.field("image", s.image);
    v.field("box_x_min_px", s.box_x_min_px);
    v.field("box_y_min_px", s.box_y_min_px);
    v.field("box_x_max_px", s.box_x_max_px);
    v.field("box_y_max_px", s.box_y_max_px);
    v.field("confidence", s.confidence);
    v.field("voxel_i", s.voxel_i);
    v.field("voxel_j", s.voxel_j);
    v.field("voxel_k", s.voxel_k);
    v.field("face", s.face);
    v.field("x_enu_m", s.x_enu_m);
    v.field("y_enu_m", s.y_enu_m);
    v.field("z_enu_m", s.z_enu_m);
    v.field("range_m", s.range_m);
    v.field("crop", s.crop);
  }
};

// ---- codecs generated from fields() ----

template <class T>
concept FieldInt = std::is_integral_v<T> && !std::is_same_v<T, bool>;

class PayloadEncoder {
 public:
  explicit PayloadEncoder(std::span<std::uint8_t> out) : w_(out) {}
  template <FieldInt T>
  void field(std::string_view, T value) { w_.putInt<T>(value); }
  void field(std::string_view, double value) { w_.putF64(value); }
  void field(std::string_view, Severity value) { w_.putInt<std::uint8_t>(static_cast<std::uint8_t>(value)); }
  void field(std::string_view, std::string_view value) {
    putLength(value.size());
    w_.putChars(value);
  }
  void field(std::string_view, Bytes value) {
    putLength(value.size());
    w_.putBytes(value);
  }
  bool ok() const { return w_.ok(); }
  std::size_t size() const { return w_.size(); }

 private:
  void putLength(std::size_t n) {
    if (n > kMaxFieldBytes) {
      w_.fail();
      return;
    }
    w_.putInt<std::uint16_t>(static_cast<std::uint16_t>(n));
  }
  ByteWriter w_;
};

class PayloadDecoder {
 public:
  explicit PayloadDecoder(std::span<const std::uint8_t> in) : r_(in) {}
  template <FieldInt T>
  void field(std::string_view, T& value) { value = r_.getInt<T>(); }
  void field(std::string_view, double& value) { value = r_.getF64(); }
  void field(std::string_view, Severity& value) { value = static_cast<Severity>(r_.getInt<std::uint8_t>()); }
  void field(std::string_view, std::string_view& value) { value = r_.getChars(r_.getInt<std::uint16_t>()); }
  void field(std::string_view, Bytes& value) { value = r_.getBytes(r_.getInt<std::uint16_t>()); }
  bool ok() const { return r_.ok(); }

 private:
  ByteReader r_;
};

// Counts the bytes a payload encodes to (strings and blobs longer than kMaxFieldBytes included).
class PayloadSizer {
 public:
  template <FieldInt T>
  void field(std::string_view, T) { bytes_ += sizeof(T); }
  void field(std::string_view, double) { bytes_ += sizeof(double); }
  void field(std::string_view, Severity) { bytes_ += 1; }
  void field(std::string_view, std::string_view value) { bytes_ += 2 + value.size(); }
  void field(std::string_view, Bytes value) { bytes_ += 2 + value.size(); }
  std::size_t size() const { return bytes_; }

 private:
  std::size_t bytes_ = 0;
};

template <class R>
std::size_t payloadBytes(const R& record) {
  PayloadSizer sizer;
  R::fields(record, sizer);
  return sizer.size();
}

// Encodes a payload into out; returns its size, or nothing when it does not fit (or a string
// or blob is longer than kMaxFieldBytes).
template <class R>
std::optional<std::size_t> encodePayload(const R& record, std::span<std::uint8_t> out) {
  PayloadEncoder e(out);
  R::fields(record, e);
  if (!e.ok()) return std::nullopt;
  return e.size();
}

// Decodes a payload; false if it is shorter than the fields need. Strings and blobs point into
// payload. Trailing bytes (fields a newer writer appended) are ignored.
template <class R>
bool decodePayload(std::span<const std::uint8_t> payload, R& out) {
  PayloadDecoder d(payload);
  R::fields(out, d);
  return d.ok();
}

template <class R>
std::optional<R> decodePayload(std::span<const std::uint8_t> payload) {
  R r{};
  if (!decodePayload(payload, r)) return std::nullopt;
  return r;
}

namespace detail {
struct FieldCounter {
  std::size_t n = 0;
  template <class T>
  constexpr void field(std::string_view, const T&) { ++n; }
};
template <std::size_t N>
struct FieldNamer {
  std::array<std::string_view, N> names{};
  std::size_t n = 0;
  template <class T>
  constexpr void field(std::string_view name, const T&) { names[n++] = name; }
};
}  // namespace detail

template <class R>
constexpr std::size_t fieldCount() {
  const R r{};
  detail::FieldCounter c;
  R::fields(r, c);
  return c.n;
}

// The payload's field names, in order: the CSV columns after the common ones.
template <class R>
constexpr std::array<std::string_view, fieldCount<R>()> fieldNames() {
  const R r{};
  detail::FieldNamer<fieldCount<R>()> namer;
  R::fields(r, namer);
  return namer.names;
}

}  // namespace gatsbi::log
