#include "core/config/text.hpp"

#include <charconv>
#include <cmath>

namespace gatsbi::config::text {

std::string number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v < 0 ? "-inf" : "inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string floatLiteral(double v) {
  std::string s = number(v);
  // A TOML float needs a fraction or an exponent; "20" would read back as an integer.
  if (s.find_first_of(".eni") == std::string::npos) s += ".0";
  return s;
}

std::string integer(std::int64_t v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

namespace {
constexpr char kHex[] = "0123456789abcdef";

void appendHexByte(std::string& out, unsigned char c, bool unicode) {
  out += unicode ? "\\u00" : "\\x";
  out += kHex[c >> 4];
  out += kHex[c & 0xF];
}
}  // namespace

std::string quoted(std::string_view s, std::size_t max_chars) {
  std::string out = "\"";
  std::size_t shown = 0;
  for (char ch : s) {
    if (shown == max_chars) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        // Bytes >= 0x80 pass through: TOML strings are UTF-8 and toml++ has checked them.
        if (c < 0x20 || c == 0x7F) {
          appendHexByte(out, c, true);
        } else {
          out += ch;
        }
    }
    ++shown;
  }
  out += '"';
  return out;
}

std::string printableKey(std::string_view key) {
  constexpr std::size_t kMaxKeyChars = 64;
  std::string out;
  std::size_t shown = 0;
  for (char ch : key) {
    if (shown == kMaxKeyChars) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c >= 0x7F) {
      appendHexByte(out, c, false);
    } else {
      out += ch;
    }
    ++shown;
  }
  return out;
}

std::string unitSuffix(std::string_view unit) {
  return unit.empty() ? std::string() : " " + std::string(unit);
}

std::string_view typeName(ValueType type) {
  switch (type) {
    case ValueType::kBool: return "bool";
    case ValueType::kInt: return "int";
    case ValueType::kFloat: return "float";
    case ValueType::kString: return "string";
    case ValueType::kEnum: return "enum";
    case ValueType::kVec3List: return "vec3 list";
  }
  return "?";
}

namespace {
std::string nameList(std::span<const std::string_view> names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += ", ";
    out += names[i];
  }
  return out;
}

std::string intChoiceList(std::span<const std::int64_t> choices) {
  std::string out;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) out += ", ";
    out += integer(choices[i]);
  }
  return out;
}

std::string textAllowed(TextFormat format) {
  switch (format) {
    case TextFormat::kAny: return "text up to " + integer(kMaxTextLength) + " bytes";
    case TextFormat::kNonEmpty: return "non-empty text up to " + integer(kMaxTextLength) + " bytes";
    case TextFormat::kIpv4: return "an IPv4 address a.b.c.d";
    case TextFormat::kName:
      return "a lower-case name [a-z][a-z0-9_]* of up to " + integer(kMaxNameLength) + " characters";
  }
  return "";
}
}  // namespace

std::string allowed(const Rule& rule, bool with_unit) {
  const std::string unit = with_unit ? unitSuffix(rule.unit) : std::string();
  switch (rule.type) {
    case ValueType::kBool: return "true or false";
    case ValueType::kInt:
      if (!rule.int_choices.empty()) {
        return "one of " + intChoiceList(rule.int_choices) + unit;
      }
      return "[" + integer(rule.int_min) + ", " + integer(rule.int_max) + "]" + unit;
    case ValueType::kFloat:
      return "[" + number(rule.min) + ", " + number(rule.max) + "]" + unit;
    case ValueType::kString: return textAllowed(rule.format);
    case ValueType::kEnum: return "one of " + nameList(rule.names);
    case ValueType::kVec3List:
      return "up to " + integer(static_cast<std::int64_t>(rule.max_items)) +
             " [x, y, z] triples, each coordinate in [" + number(rule.min) + ", " + number(rule.max) +
             "]" + unit;
  }
  return "";
}

std::string expected(const Rule& rule) {
  switch (rule.type) {
    case ValueType::kBool: return "true or false";
    case ValueType::kInt:
      if (!rule.int_choices.empty()) return "an integer, " + allowed(rule);
      return "an integer in " + allowed(rule);
    case ValueType::kFloat: return "a number in " + allowed(rule);
    case ValueType::kString: return "a string (" + allowed(rule) + ")";
    case ValueType::kEnum: return "a string, " + allowed(rule);
    case ValueType::kVec3List: return "an array of " + allowed(rule);
  }
  return "";
}

std::string tomlLiteral(const Value& value, const Rule& rule) {
  constexpr std::size_t kWhole = static_cast<std::size_t>(-1);
  const auto real = [](double v) { return floatLiteral(v); };
  if (const auto* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const auto* i = std::get_if<std::int64_t>(&value)) {
    if (rule.type == ValueType::kEnum) {
      const auto n = static_cast<std::size_t>(*i);
      return quoted(n < rule.names.size() ? rule.names[n] : std::string_view("?"), kWhole);
    }
    return integer(*i);
  }
  if (const auto* d = std::get_if<double>(&value)) return real(*d);
  if (const auto* s = std::get_if<std::string>(&value)) return quoted(*s, kWhole);
  const auto& points = std::get<std::vector<Vec3>>(value);
  std::string out = "[";
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (i > 0) out += ", ";
    out += "[" + real(points[i].x) + ", " + real(points[i].y) + ", " + real(points[i].z) + "]";
  }
  return out + "]";
}

}  // namespace gatsbi::config::text
