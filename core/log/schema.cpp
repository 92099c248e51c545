#include "core/log/schema.hpp"

#include <array>

namespace gatsbi::log {
namespace {

template <class R>
struct Columns {
  static constexpr auto kNames = fieldNames<R>();
};

template <class R>
constexpr RecordSchema schemaOf() {
  return RecordSchema{static_cast<std::uint16_t>(R::kType), R::kName, Columns<R>::kNames, &decodeToSink<R>};
}

// One line per record type, in RecordType order.
constexpr std::array kSchemas = {
    schemaOf<TextRecord>(),   schemaOf<TaskCountersRecord>(), schemaOf<ErrorRecord>(),
    schemaOf<ConfigRecord>(), schemaOf<KvRecord>(),           schemaOf<BinaryRecord>(),
    schemaOf<DefectRecord>(),
};

}  // namespace

std::string_view severityName(Severity severity) {
  switch (severity) {
    case Severity::kDebug: return "debug";
    case Severity::kInfo: return "info";
    case Severity::kWarning: return "warning";
    case Severity::kError: return "error";
    case Severity::kCritical: return "critical";
  }
  return {};
}

std::span<const RecordSchema> recordSchemas() { return kSchemas; }

const RecordSchema* findSchema(std::uint16_t raw_type) {
  for (const RecordSchema& s : kSchemas) {
    if (s.type == raw_type) return &s;
  }
  return nullptr;
}

}  // namespace gatsbi::log
