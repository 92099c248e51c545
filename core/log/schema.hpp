#pragma once
// The schema table: for each known record type, its name, its payload columns and a decoder that
// hands the decoded fields to a FieldSink. The CSV tool and the fuzzer work from this table, so a
// new record type shows up in both by adding one line to schema.cpp.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <utility>

#include "core/log/records.hpp"

namespace gatsbi::log {

enum class FieldKind : std::uint8_t { kUnsigned, kSigned, kFloat, kSeverity, kString, kBytes };

struct FieldValue {
  FieldKind kind = FieldKind::kUnsigned;
  std::uint64_t u = 0;  // kUnsigned, kSeverity
  std::int64_t i = 0;   // kSigned
  double f = 0.0;       // kFloat
  std::string_view str;  // kString
  Bytes bytes;           // kBytes
};

class FieldSink {
 public:
  virtual ~FieldSink() = default;
  virtual void field(std::string_view name, const FieldValue& value) = 0;
};

struct RecordSchema {
  std::uint16_t type = 0;
  std::string_view name;                      // also the CSV file stem
  std::span<const std::string_view> columns;  // payload fields, in order
  // Decodes payload and calls sink.field() once per column, in order; returns false (and calls
  // nothing) if the payload is malformed.
  bool (*decode)(std::span<const std::uint8_t> payload, FieldSink& sink) = nullptr;
};

// Every known record type, in RecordType order.
std::span<const RecordSchema> recordSchemas();
// The schema of raw_type, or nullptr for a type this build does not know.
const RecordSchema* findSchema(std::uint16_t raw_type);

namespace detail {
class SinkEmitter {
 public:
  explicit SinkEmitter(FieldSink& sink) : sink_(sink) {}
  template <FieldInt T>
  void field(std::string_view name, T value) {
    FieldValue v;
    if constexpr (std::is_signed_v<T>) {
      v.kind = FieldKind::kSigned;
      v.i = value;
    } else {
      v.kind = FieldKind::kUnsigned;
      v.u = value;
    }
    sink_.field(name, v);
  }
  void field(std::string_view name, double value) {
    FieldValue v;
    v.kind = FieldKind::kFloat;
    v.f = value;
    sink_.field(name, v);
  }
  void field(std::string_view name, Severity value) {
    FieldValue v;
    v.kind = FieldKind::kSeverity;
    v.u = static_cast<std::uint8_t>(value);
    sink_.field(name, v);
  }
  void field(std::string_view name, std::string_view value) {
    FieldValue v;
    v.kind = FieldKind::kString;
    v.str = value;
    sink_.field(name, v);
  }
  void field(std::string_view name, Bytes value) {
    FieldValue v;
    v.kind = FieldKind::kBytes;
    v.bytes = value;
    sink_.field(name, v);
  }

 private:
  FieldSink& sink_;
};
}  // namespace detail

template <class R>
bool decodeToSink(std::span<const std::uint8_t> payload, FieldSink& sink) {
  R r{};
  if (!decodePayload(payload, r)) return false;
  detail::SinkEmitter emitter(sink);
  R::fields(std::as_const(r), emitter);
  return true;
}

}  // namespace gatsbi::log
