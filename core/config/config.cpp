#include "core/config/config.hpp"

#include <algorithm>
#include <optional>

#include "core/config/schema.hpp"
#include "core/config/text.hpp"
#include "core/config/toml_check.hpp"

namespace gatsbi::config {

namespace {

using detail::ProblemSink;

constexpr std::size_t kMaxSuggestDistance = 2;
constexpr std::size_t kMaxSuggestKeyLength = 64;

const Section* findSection(std::string_view name) {
  for (const Section& s : parameterSections()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::string_view sectionOf(std::string_view key) { return key.substr(0, key.find('.')); }
std::string_view memberOf(std::string_view key) {
  const auto dot = key.find('.');
  return dot == std::string_view::npos ? key : key.substr(dot + 1);
}

std::string sectionList() {
  std::string out;
  for (const Section& s : parameterSections()) {
    if (!out.empty()) out += ", ";
    out += s.name;
  }
  return out;
}

std::string keysOfSection(std::string_view section) {
  std::string out;
  for (const auto& s : parameterSchema()) {
    if (sectionOf(s.key) != section) continue;
    if (!out.empty()) out += ", ";
    out += memberOf(s.key);
  }
  return out;
}

std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The schema key an unknown key was most likely meant to be: a near spelling, or the same name
// in another section. Empty when nothing is close.
std::string_view suggestionFor(std::string_view key) {
  if (key.size() > kMaxSuggestKeyLength) return {};
  std::string_view best;
  std::size_t best_distance = kMaxSuggestDistance + 1;
  for (const auto& s : parameterSchema()) {
    std::size_t d = editDistance(key, s.key);
    // The same name in another section, or the name without its unit suffix ("view.cone").
    if (memberOf(s.key) == memberOf(key)) d = std::min<std::size_t>(d, 1);
    if (s.key.size() > key.size() && s.key.substr(0, key.size()) == key && s.key[key.size()] == '_') {
      d = std::min<std::size_t>(d, 1);
    }
    if (d < best_distance) {
      best = s.key;
      best_distance = d;
    }
  }
  return best;
}

std::string_view sectionSuggestionFor(std::string_view name) {
  if (name.size() > kMaxSuggestKeyLength) return {};
  std::string_view best;
  std::size_t best_distance = kMaxSuggestDistance + 1;
  for (const Section& s : parameterSections()) {
    const std::size_t d = editDistance(name, s.name);
    if (d < best_distance) {
      best = s.name;
      best_distance = d;
    }
  }
  return best;
}

std::string withUnit(const Value& v, std::string_view unit) {
  std::string s = std::holds_alternative<double>(v) ? text::number(std::get<double>(v))
                                                    : text::integer(std::get<std::int64_t>(v));
  return s + text::unitSuffix(unit);
}

double asNumber(const Value& v) {
  if (const auto* d = std::get_if<double>(&v)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  return 0.0;
}

void checkCrossFields(const Params& params, ProblemSink& sink) {
  for (const CrossCheck& c : crossChecks()) {
    // A key that already failed holds its default; comparing that would only confuse.
    if (sink.hasProblemFor(c.key) || sink.hasProblemFor(c.other)) continue;
    const Spec<Params>* a = findParameter(c.key);
    const Spec<Params>* b = findParameter(c.other);
    if (a == nullptr || b == nullptr) continue;  // ruled out at compile time
    const Value va = a->bind.read(params);
    const Value vb = b->bind.read(params);
    const std::string shown_a = c.relation == Relation::kSetWhenTrue ? "" : withUnit(va, a->rule.unit);
    const std::string shown_b = c.relation == Relation::kSetWhenTrue ? "" : withUnit(vb, b->rule.unit);
    switch (c.relation) {
      case Relation::kLess:
        if (!(asNumber(va) < asNumber(vb))) {
          sink.add(std::string(c.key), shown_a + " must be less than " + std::string(c.other) +
                                           " (" + shown_b + ")");
        }
        break;
      case Relation::kLessEqual:
        if (!(asNumber(va) <= asNumber(vb))) {
          sink.add(std::string(c.key), shown_a + " must be at most " + std::string(c.other) + " (" +
                                           shown_b + ")");
        }
        break;
      case Relation::kNotEqual:
        if (asNumber(va) == asNumber(vb)) {
          sink.add(std::string(c.key), shown_a + " must differ from " + std::string(c.other) + " (" +
                                           shown_b + ")");
        }
        break;
      case Relation::kSetWhenTrue:
        if (std::get<bool>(vb) && std::get<std::string>(va).empty()) {
          sink.add(std::string(c.key), "must be set when " + std::string(c.other) + " is true");
        }
        break;
    }
  }
}

void loadSection(const std::string& section, const toml::table& table, Params& params,
                 ProblemSink& sink) {
  for (auto&& [key, node] : table) {
    const std::string full = section + "." + std::string(key.str());
    const Spec<Params>* spec = findParameter(full);
    if (spec == nullptr) {
      std::string message = "unknown key";
      const std::string_view near = suggestionFor(full);
      if (!near.empty()) message += " (did you mean " + std::string(near) + "?)";
      message += "; [" + section + "] has " + keysOfSection(section);
      sink.add(text::printableKey(full), std::move(message), key.source());
      continue;
    }
    if (std::optional<Value> v = detail::checkValue(node, spec->rule, full, sink)) {
      spec->bind.assign(params, *v);
    }
  }
}

}  // namespace

LoadResult loadConfig(std::string_view toml_text, std::string_view source_name) {
  LoadResult result;
  ProblemSink sink(result.problems);
  const std::optional<toml::table> root = detail::parseText(toml_text, source_name, sink);
  if (root) {
    for (auto&& [key, node] : *root) {
      const std::string name(key.str());
      if (findSection(name) == nullptr) {
        std::string message = node.is_table() ? "unknown section" : "unknown key";
        const std::string_view near = node.is_table() ? sectionSuggestionFor(name) : suggestionFor(name);
        if (!near.empty()) message += " (did you mean " + std::string(near) + "?)";
        message += "; the sections are " + sectionList();
        sink.add(text::printableKey(name), std::move(message), key.source());
        continue;
      }
      const toml::table* table = node.as_table();
      if (table == nullptr) {
        sink.add(name, detail::describeNode(node) + " is " + std::string(detail::nodeTypeName(node)) +
                           ", expected the table [" + name + "]",
                 node.source());
        continue;
      }
      loadSection(name, *table, result.params, sink);
    }
    checkCrossFields(result.params, sink);
  }
  sink.finish();
  return result;
}

std::string renderConfigToml(const Params& params) {
  std::string out = "# Effective configuration, every parameter (renderConfigToml).\n";
  std::string_view section;
  for (const auto& s : parameterSchema()) {
    if (sectionOf(s.key) != section) {
      section = sectionOf(s.key);
      out += "\n[" + std::string(section) + "]\n";
    }
    out += std::string(memberOf(s.key)) + " = " + text::tomlLiteral(s.bind.read(params), s.rule) + "\n";
  }
  return out;
}

std::string resolveBeside(std::string_view config_path, std::string_view path) {
  if (path.empty() || path.front() == '/') return std::string(path);
  const auto slash = config_path.rfind('/');
  if (slash == std::string_view::npos) return std::string(path);
  return std::string(config_path.substr(0, slash + 1)) + std::string(path);
}

std::string formatProblem(std::string_view source, const Problem& problem) {
  std::string out(source);
  if (!problem.key.empty()) {
    out += ": " + problem.key + ": ";
  } else if (problem.line > 0) {
    out += ":" + text::integer(problem.line) + ":" + text::integer(problem.column) + ": ";
  } else {
    out += ": ";
  }
  return out + problem.message;
}

std::string formatProblems(std::string_view source, std::span<const Problem> problems) {
  std::string out;
  for (const Problem& p : problems) out += formatProblem(source, p) + "\n";
  return out;
}

}  // namespace gatsbi::config
