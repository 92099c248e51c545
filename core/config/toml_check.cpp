#include "core/config/toml_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "core/config/text.hpp"

namespace gatsbi::config::detail {

void ProblemSink::add(std::string key, std::string message, const toml::source_region& where) {
  keys_.push_back(key);
  if (out_.size() >= kMaxProblems) {
    ++dropped_;
    return;
  }
  Problem p;
  p.key = std::move(key);
  p.message = std::move(message);
  p.line = where.begin.line;
  p.column = where.begin.column;
  out_.push_back(std::move(p));
}

void ProblemSink::add(std::string key, std::string message) {
  add(std::move(key), std::move(message), toml::source_region{});
}

bool ProblemSink::hasProblemFor(std::string_view key) const {
  return std::find(keys_.begin(), keys_.end(), key) != keys_.end();
}

void ProblemSink::finish() {
  // toml++ tables iterate in key order; operators read files top to bottom. Problems without a
  // position (cross-field rules) go last, in the order they were found.
  const auto position = [](const Problem& p) {
    return std::pair(p.line == 0 ? UINT32_MAX : p.line, p.column);
  };
  std::stable_sort(out_.begin(), out_.end(),
                   [&](const Problem& a, const Problem& b) { return position(a) < position(b); });
  if (dropped_ == 0) return;
  Problem p;
  p.message = text::integer(static_cast<std::int64_t>(dropped_)) + " more problems not listed";
  out_.push_back(std::move(p));
  dropped_ = 0;
}

namespace {

constexpr std::size_t kMaxShownItems = 4;
constexpr int kMaxShownDepth = 2;

std::string two(unsigned v) {
  std::string s = text::integer(v);
  return s.size() < 2 ? "0" + s : s;
}

std::string dateText(const toml::date& d) {
  std::string y = text::integer(d.year);
  while (y.size() < 4) y = "0" + y;
  return y + "-" + two(d.month) + "-" + two(d.day);
}

std::string timeText(const toml::time& t) {
  return two(t.hour) + ":" + two(t.minute) + ":" + two(t.second);
}

std::string describe(const toml::node& node, int depth) {
  switch (node.type()) {
    case toml::node_type::string: return text::quoted(node.as_string()->get());
    case toml::node_type::integer: return text::integer(node.as_integer()->get());
    case toml::node_type::floating_point: return text::floatLiteral(node.as_floating_point()->get());
    case toml::node_type::boolean: return node.as_boolean()->get() ? "true" : "false";
    case toml::node_type::date: return dateText(node.as_date()->get());
    case toml::node_type::time: return timeText(node.as_time()->get());
    case toml::node_type::date_time: {
      const auto& dt = node.as_date_time()->get();
      return dateText(dt.date) + "T" + timeText(dt.time);
    }
    case toml::node_type::table: return "{...}";
    case toml::node_type::array: {
      const toml::array& a = *node.as_array();
      if (depth >= kMaxShownDepth) return a.empty() ? "[]" : "[...]";
      std::string out = "[";
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (i == kMaxShownItems) {
          out += ", ...";
          break;
        }
        if (i > 0) out += ", ";
        out += describe(a[i], depth + 1);
      }
      return out + "]";
    }
    case toml::node_type::none: break;
  }
  return "?";
}

bool isIpv4(std::string_view s) {
  int parts = 0;
  std::size_t i = 0;
  while (true) {
    const std::size_t start = i;
    int v = 0;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9' && i - start < 3) {
      v = v * 10 + (s[i] - '0');
      ++i;
    }
    const std::size_t len = i - start;
    if (len == 0 || v > 255 || (len > 1 && s[start] == '0')) return false;
    ++parts;
    if (parts == 4) return i == s.size();
    if (i >= s.size() || s[i] != '.') return false;
    ++i;
  }
}

std::optional<double> finiteCoordinate(const toml::node& node) {
  if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
  if (const auto* f = node.as_floating_point()) return f->get();
  return std::nullopt;
}

std::optional<Value> checkVec3List(const toml::node& node, const Rule& rule,
                                   const std::string& key, ProblemSink& sink) {
  const toml::array* list = node.as_array();
  if (list == nullptr) {
    sink.add(key, describeNode(node) + " is " + std::string(nodeTypeName(node)) + ", expected " +
                      text::expected(rule),
             node.source());
    return std::nullopt;
  }
  if (list->size() > rule.max_items) {
    sink.add(key, "has " + text::integer(static_cast<std::int64_t>(list->size())) +
                      " entries, at most " + text::integer(static_cast<std::int64_t>(rule.max_items)),
             node.source());
    return std::nullopt;
  }
  std::vector<Vec3> points;
  points.reserve(list->size());
  bool good = true;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const toml::node& item = (*list)[i];
    const std::string item_key = key + "[" + text::integer(static_cast<std::int64_t>(i)) + "]";
    const toml::array* triple = item.as_array();
    if (triple == nullptr || triple->size() != 3) {
      const std::string what =
          triple == nullptr ? "is " + std::string(nodeTypeName(item))
                            : "has " + text::integer(static_cast<std::int64_t>(triple->size())) +
                                  " elements";
      sink.add(item_key, describeNode(item) + " " + what + ", expected [x, y, z] with each in [" +
                             text::number(rule.min) + ", " + text::number(rule.max) + "]" +
                             text::unitSuffix(rule.unit),
               item.source());
      good = false;
      continue;
    }
    double xyz[3] = {0.0, 0.0, 0.0};
    for (std::size_t c = 0; c < 3; ++c) {
      const toml::node& coord = (*triple)[c];
      const std::string coord_key = item_key + "[" + text::integer(static_cast<std::int64_t>(c)) + "]";
      const std::optional<double> v = finiteCoordinate(coord);
      const std::string range = "[" + text::number(rule.min) + ", " + text::number(rule.max) + "]" +
                                text::unitSuffix(rule.unit);
      if (!v) {
        sink.add(coord_key, describeNode(coord) + " is " + std::string(nodeTypeName(coord)) +
                                ", expected a finite number in " + range,
                 coord.source());
        good = false;
      } else if (!std::isfinite(*v)) {
        sink.add(coord_key, describeNode(coord) + " is not finite, expected a number in " + range,
                 coord.source());
        good = false;
      } else if (*v < rule.min || *v > rule.max) {
        sink.add(coord_key, describeNode(coord) + " is out of range " + range, coord.source());
        good = false;
      } else {
        xyz[c] = *v;
      }
    }
    points.push_back(Vec3{xyz[0], xyz[1], xyz[2]});
  }
  if (!good) return std::nullopt;
  return Value{std::move(points)};
}

std::optional<Value> checkText(const toml::node& node, const Rule& rule, const std::string& key,
                               ProblemSink& sink) {
  const std::string& s = node.as_string()->get();
  const std::string shown = describeNode(node);
  if (s.size() > kMaxTextLength) {
    sink.add(key, shown + " is " + text::integer(static_cast<std::int64_t>(s.size())) +
                      " bytes long, at most " + text::integer(kMaxTextLength),
             node.source());
    return std::nullopt;
  }
  if (s.find('\0') != std::string::npos) {
    sink.add(key, shown + " contains a NUL character", node.source());
    return std::nullopt;
  }
  bool fits = true;
  switch (rule.format) {
    case TextFormat::kAny: break;
    case TextFormat::kNonEmpty: fits = !s.empty(); break;
    case TextFormat::kIpv4: fits = isIpv4(s); break;
    case TextFormat::kName: fits = detail::isLowerName(s); break;
  }
  if (!fits) {
    sink.add(key, shown + " is not valid, expected " + text::allowed(rule), node.source());
    return std::nullopt;
  }
  return Value{s};
}

}  // namespace

std::string describeNode(const toml::node& node) { return describe(node, 0); }

std::string_view nodeTypeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::none: break;
  }
  return "nothing";
}

std::optional<Value> checkValue(const toml::node& node, const Rule& rule, const std::string& key,
                                ProblemSink& sink) {
  const auto wrongType = [&] {
    sink.add(key, describeNode(node) + " is " + std::string(nodeTypeName(node)) + ", expected " +
                      text::expected(rule),
             node.source());
    return std::nullopt;
  };
  switch (rule.type) {
    case ValueType::kBool:
      if (const auto* b = node.as_boolean()) return Value{b->get()};
      return wrongType();
    case ValueType::kInt: {
      const auto* i = node.as_integer();
      if (i == nullptr) return wrongType();
      const std::int64_t v = i->get();
      if (!rule.int_choices.empty()) {
        if (std::find(rule.int_choices.begin(), rule.int_choices.end(), v) == rule.int_choices.end()) {
          sink.add(key, text::integer(v) + " is not " + text::allowed(rule), node.source());
          return std::nullopt;
        }
      } else if (v < rule.int_min || v > rule.int_max) {
        sink.add(key, text::integer(v) + " is out of range " + text::allowed(rule), node.source());
        return std::nullopt;
      }
      return Value{v};
    }
    case ValueType::kFloat: {
      double v = 0.0;
      if (const auto* f = node.as_floating_point()) {
        v = f->get();
      } else if (const auto* i = node.as_integer()) {
        v = static_cast<double>(i->get());  // "max_m = 5" means 5.0
      } else {
        return wrongType();
      }
      if (!(v >= rule.min && v <= rule.max)) {  // also rejects nan
        sink.add(key, text::number(v) + " is out of range " + text::allowed(rule), node.source());
        return std::nullopt;
      }
      return Value{v};
    }
    case ValueType::kString:
      if (node.as_string() == nullptr) return wrongType();
      return checkText(node, rule, key, sink);
    case ValueType::kEnum: {
      const auto* s = node.as_string();
      if (s == nullptr) return wrongType();
      for (std::size_t n = 0; n < rule.names.size(); ++n) {
        if (rule.names[n] == s->get()) return Value{static_cast<std::int64_t>(n)};
      }
      sink.add(key, describeNode(node) + " is not " + text::allowed(rule), node.source());
      return std::nullopt;
    }
    case ValueType::kVec3List: return checkVec3List(node, rule, key, sink);
  }
  return std::nullopt;
}

std::optional<toml::table> parseText(std::string_view text_in, std::string_view source_name,
                                     ProblemSink& sink) {
  if (text_in.size() > kMaxConfigBytes) {
    sink.add("", "the file is " + text::integer(static_cast<std::int64_t>(text_in.size())) +
                     " bytes long, at most " + text::integer(kMaxConfigBytes));
    return std::nullopt;
  }
  toml::parse_result parsed = toml::parse(text_in, source_name);
  if (!parsed) {
    const toml::parse_error& e = parsed.error();
    // toml++ descriptions are one line already; keep it that way whatever they contain.
    std::string message = "syntax error: ";
    for (char c : e.description()) message += (c == '\n' || c == '\r') ? ' ' : c;
    sink.add("", std::move(message), e.source());
    return std::nullopt;
  }
  return std::move(parsed).table();
}

}  // namespace gatsbi::config::detail
