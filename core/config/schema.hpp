#pragma once
// The schema machinery: one constexpr row per parameter says what the value must be (type, unit,
// range or allowed values), its default, its description, and how to store it into the typed
// struct. The validator, the defaults, Params filling and docs/parameters.md are all driven by
// these rows, so they cannot disagree. The rows themselves are in params.cpp (parameters) and
// schedule.cpp (task rows); both are checked at compile time by firstInconsistentRow().
#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "core/config/params.hpp"

namespace gatsbi::config {

enum class ValueType : std::uint8_t { kBool, kInt, kFloat, kString, kEnum, kVec3List };

// Extra constraints on a string value.
enum class TextFormat : std::uint8_t {
  kAny,       // anything up to kMaxTextLength, empty included
  kNonEmpty,  // at least one character
  kIpv4,      // dotted quad a.b.c.d, each 0..255, no leading zeros
  kName,      // [a-z][a-z0-9_]*, at most kMaxNameLength
};

inline constexpr std::size_t kMaxTextLength = 1024;
inline constexpr std::size_t kMaxNameLength = 31;

// A checked value on its way into a struct. Enumerations travel as their index (kInt).
using Value = std::variant<bool, std::int64_t, double, std::string, std::vector<Vec3>>;

// What a value must be.
struct Rule {
  ValueType type = ValueType::kBool;
  std::string_view unit;
  std::int64_t int_min = 0;                    // kInt
  std::int64_t int_max = 0;                    // kInt
  double min = 0.0;                            // kFloat; each coordinate of kVec3List
  double max = 0.0;                            // kFloat; each coordinate of kVec3List
  std::span<const std::int64_t> int_choices;   // kInt restricted to a set (e.g. baud rates)
  std::span<const std::string_view> names;     // kEnum: names, index = enumerator value
  TextFormat format = TextFormat::kAny;        // kString
  std::size_t max_items = 0;                   // kVec3List capacity
};

// A default value; the member that matters is the one of the rule's type.
struct Default {
  bool flag = false;
  std::int64_t integer = 0;
  double real = 0.0;
  std::string_view text;  // kString, and kEnum (the enumerator's name)
};

// How a row reaches its field: generated from member pointers by bindMember / bindNested.
template <class Target>
struct Binding {
  std::string_view key;
  void (*assign)(Target&, const Value&) = nullptr;
  Value (*read)(const Target&) = nullptr;
  ValueType stored = ValueType::kBool;          // what the member can hold
  std::int64_t storage_min = 0;                 // integer members: the member type's limits
  std::int64_t storage_max = 0;
  std::span<const std::string_view> enum_names; // enum members
};

template <class Target>
struct Spec {
  std::string_view key;  // "section.name" for parameters, "name" for task fields
  Rule rule;
  Default def;
  std::string_view description;  // one line, no '|'
  Binding<Target> bind;
};

// A section of the parameter file.
struct Section {
  std::string_view name;
  std::string_view description;
};

// A rule between two parameters, checked after every single value is valid.
enum class Relation : std::uint8_t {
  kLess,         // key < other
  kLessEqual,    // key <= other
  kNotEqual,     // key != other
  kSetWhenTrue,  // key (a string) is not empty when other (a bool) is true
};

struct CrossCheck {
  std::string_view key;
  Relation relation;
  std::string_view other;
  std::string_view why;  // one line for the docs
};

// The parameter schema, its sections in file order, and the cross-field rules.
std::span<const Spec<Params>> parameterSchema();
std::span<const Section> parameterSections();
std::span<const CrossCheck> crossChecks();
const Spec<Params>* findParameter(std::string_view key);

// ---- building rows ----------------------------------------------------------------------------

template <class E>
struct EnumNames;  // specialised for each configuration enum
template <>
struct EnumNames<ReturnMode> {
  static constexpr std::span<const std::string_view> kNames{kReturnModeNames};
};
template <>
struct EnumNames<Autopilot> {
  static constexpr std::span<const std::string_view> kNames{kAutopilotNames};
};
template <>
struct EnumNames<CameraTrigger> {
  static constexpr std::span<const std::string_view> kNames{kCameraTriggerNames};
};
template <>
struct EnumNames<CameraMount> {
  static constexpr std::span<const std::string_view> kNames{kCameraMountNames};
};
template <>
struct EnumNames<MissionPlanner> {
  static constexpr std::span<const std::string_view> kNames{kMissionPlannerNames};
};

namespace detail {

template <class T>
constexpr ValueType storedType() {
  if constexpr (std::is_same_v<T, bool>) {
    return ValueType::kBool;
  } else if constexpr (std::is_enum_v<T>) {
    return ValueType::kEnum;
  } else if constexpr (std::is_integral_v<T>) {
    return ValueType::kInt;
  } else if constexpr (std::is_floating_point_v<T>) {
    return ValueType::kFloat;
  } else if constexpr (std::is_same_v<T, std::string>) {
    return ValueType::kString;
  } else {
    static_assert(std::is_same_v<T, std::vector<Vec3>>, "no ValueType holds this member type");
    return ValueType::kVec3List;
  }
}

template <class T>
void store(T& field, const Value& v) {
  if constexpr (std::is_same_v<T, bool>) {
    field = std::get<bool>(v);
  } else if constexpr (std::is_enum_v<T> || std::is_integral_v<T>) {
    field = static_cast<T>(std::get<std::int64_t>(v));  // range-checked against storage limits
  } else if constexpr (std::is_floating_point_v<T>) {
    field = static_cast<T>(std::get<double>(v));
  } else {
    field = std::get<T>(v);
  }
}

template <class T>
Value load(const T& field) {
  if constexpr (std::is_same_v<T, bool>) {
    return Value{field};
  } else if constexpr (std::is_enum_v<T> || std::is_integral_v<T>) {
    return Value{static_cast<std::int64_t>(field)};
  } else if constexpr (std::is_floating_point_v<T>) {
    return Value{static_cast<double>(field)};
  } else {
    return Value{field};
  }
}

template <class T, class Target>
constexpr Binding<Target> makeBinding(std::string_view key, void (*assign)(Target&, const Value&),
                                      Value (*read)(const Target&)) {
  Binding<Target> b;
  b.key = key;
  b.assign = assign;
  b.read = read;
  b.stored = storedType<T>();
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    constexpr auto kMax = std::numeric_limits<T>::max();
    b.storage_min = static_cast<std::int64_t>(std::numeric_limits<T>::min());
    constexpr auto kInt64Max = std::numeric_limits<std::int64_t>::max();
    b.storage_max = static_cast<std::uint64_t>(kMax) > static_cast<std::uint64_t>(kInt64Max)
                        ? kInt64Max
                        : static_cast<std::int64_t>(kMax);
  }
  if constexpr (std::is_enum_v<T>) {
    b.enum_names = EnumNames<T>::kNames;
  }
  return b;
}

template <class C, class M>
M memberType(M C::*);

}  // namespace detail

// A field one level down: Target::member.
template <auto kMember, class Target>
constexpr Binding<Target> bindMember(std::string_view key) {
  using T = decltype(detail::memberType(kMember));
  return detail::makeBinding<T, Target>(
      key, [](Target& t, const Value& v) { detail::store(t.*kMember, v); },
      [](const Target& t) { return detail::load(t.*kMember); });
}

// A field two levels down: Target::section.member.
template <auto kSection, auto kMember, class Target>
constexpr Binding<Target> bindNested(std::string_view key) {
  using T = decltype(detail::memberType(kMember));
  return detail::makeBinding<T, Target>(
      key, [](Target& t, const Value& v) { detail::store(t.*kSection.*kMember, v); },
      [](const Target& t) { return detail::load(t.*kSection.*kMember); });
}

// Row builders: one call per parameter.
template <class Target>
constexpr Spec<Target> flagParam(Binding<Target> b, bool def, std::string_view description) {
  Spec<Target> s{b.key, {}, {}, description, b};
  s.rule.type = ValueType::kBool;
  s.def.flag = def;
  return s;
}

template <class Target>
constexpr Spec<Target> intParam(Binding<Target> b, std::string_view unit, std::int64_t def,
                                std::int64_t min, std::int64_t max, std::string_view description) {
  Spec<Target> s{b.key, {}, {}, description, b};
  s.rule.type = ValueType::kInt;
  s.rule.unit = unit;
  s.rule.int_min = min;
  s.rule.int_max = max;
  s.def.integer = def;
  return s;
}

template <class Target>
constexpr Spec<Target> intChoiceParam(Binding<Target> b, std::string_view unit, std::int64_t def,
                                      std::span<const std::int64_t> choices,
                                      std::string_view description) {
  Spec<Target> s = intParam(b, unit, def, 0, 0, description);
  s.rule.int_choices = choices;
  if (!choices.empty()) {
    s.rule.int_min = choices.front();
    s.rule.int_max = choices.back();
  }
  return s;
}

template <class Target>
constexpr Spec<Target> floatParam(Binding<Target> b, std::string_view unit, double def, double min,
                                  double max, std::string_view description) {
  Spec<Target> s{b.key, {}, {}, description, b};
  s.rule.type = ValueType::kFloat;
  s.rule.unit = unit;
  s.rule.min = min;
  s.rule.max = max;
  s.def.real = def;
  return s;
}

template <class Target>
constexpr Spec<Target> textParam(Binding<Target> b, TextFormat format, std::string_view def,
                                 std::string_view description) {
  Spec<Target> s{b.key, {}, {}, description, b};
  s.rule.type = ValueType::kString;
  s.rule.format = format;
  s.def.text = def;
  return s;
}

// The allowed names come from the member's enum (EnumNames).
template <class Target>
constexpr Spec<Target> enumParam(Binding<Target> b, std::string_view def,
                                 std::string_view description) {
  Spec<Target> s{b.key, {}, {}, description, b};
  s.rule.type = ValueType::kEnum;
  s.rule.names = b.enum_names;
  s.def.text = def;
  return s;
}

// Default is always the empty list.
template <class Target>
constexpr Spec<Target> vec3ListParam(Binding<Target> b, std::string_view unit, double min,
                                     double max, std::size_t max_items,
                                     std::string_view description) {
  Spec<Target> s{b.key, {}, {}, description, b};
  s.rule.type = ValueType::kVec3List;
  s.rule.unit = unit;
  s.rule.min = min;
  s.rule.max = max;
  s.rule.max_items = max_items;
  return s;
}

// The default as a Value (enum names become their index; an unknown name becomes index 0,
// which firstInconsistentRow() rules out at compile time).
template <class Target>
Value defaultValue(const Spec<Target>& s) {
  switch (s.rule.type) {
    case ValueType::kBool: return Value{s.def.flag};
    case ValueType::kInt: return Value{s.def.integer};
    case ValueType::kFloat: return Value{s.def.real};
    case ValueType::kString: return Value{std::string(s.def.text)};
    case ValueType::kEnum:
      for (std::size_t i = 0; i < s.rule.names.size(); ++i) {
        if (s.rule.names[i] == s.def.text) return Value{static_cast<std::int64_t>(i)};
      }
      return Value{std::int64_t{0}};
    case ValueType::kVec3List: return Value{std::vector<Vec3>{}};
  }
  return Value{false};
}

// ---- compile-time checks of a schema -----------------------------------------------------------

namespace detail {

constexpr bool isLowerName(std::string_view s) {
  if (s.empty() || s.size() > kMaxNameLength || s[0] < 'a' || s[0] > 'z') return false;
  for (char c : s) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  }
  return true;
}

constexpr bool isOneLine(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (c == '|' || c == '\n' || c == '\r') return false;
  }
  return true;
}

template <class Target>
constexpr bool rowIsConsistent(const Spec<Target>& s) {
  if (s.key != s.bind.key || !isOneLine(s.description)) return false;
  const Rule& r = s.rule;
  switch (r.type) {
    case ValueType::kBool: return s.bind.stored == ValueType::kBool;
    case ValueType::kInt: {
      if (s.bind.stored != ValueType::kInt) return false;
      if (r.int_min > r.int_max) return false;
      if (r.int_min < s.bind.storage_min || r.int_max > s.bind.storage_max) return false;
      if (s.def.integer < r.int_min || s.def.integer > r.int_max) return false;
      if (!r.int_choices.empty()) {
        bool found = false;
        for (std::size_t i = 0; i < r.int_choices.size(); ++i) {
          if (i > 0 && r.int_choices[i] <= r.int_choices[i - 1]) return false;  // ascending
          found = found || r.int_choices[i] == s.def.integer;
        }
        if (!found) return false;
      }
      return true;
    }
    case ValueType::kFloat:
      return s.bind.stored == ValueType::kFloat && r.min <= r.max && s.def.real >= r.min &&
             s.def.real <= r.max;
    case ValueType::kString: {
      if (s.bind.stored != ValueType::kString || s.def.text.size() > kMaxTextLength) return false;
      if (r.format == TextFormat::kNonEmpty && s.def.text.empty()) return false;
      if (r.format == TextFormat::kName && !isLowerName(s.def.text)) return false;
      return true;  // kIpv4 defaults are checked by the unit tests through the validator
    }
    case ValueType::kEnum: {
      if (s.bind.stored != ValueType::kEnum || r.names.empty() ||
          r.names.data() != s.bind.enum_names.data()) {
        return false;
      }
      for (std::string_view n : r.names) {
        if (n == s.def.text) return true;
      }
      return false;  // default is not one of the names
    }
    case ValueType::kVec3List:
      return s.bind.stored == ValueType::kVec3List && r.min <= r.max && r.max_items > 0;
  }
  return false;
}

}  // namespace detail

// The index of the first row that disagrees with its member or its default, or that repeats an
// earlier key; N when every row is fine. Used as static_assert(firstInconsistentRow(rows) == N),
// so the compiler names the bad row's index.
template <class Target, std::size_t N>
constexpr std::size_t firstInconsistentRow(const std::array<Spec<Target>, N>& rows) {
  for (std::size_t i = 0; i < N; ++i) {
    if (!detail::rowIsConsistent(rows[i])) return i;
    for (std::size_t j = 0; j < i; ++j) {
      if (rows[i].key == rows[j].key) return i;
    }
  }
  return N;
}

}  // namespace gatsbi::config
