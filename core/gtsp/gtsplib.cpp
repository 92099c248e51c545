#include "core/gtsp/gtsplib.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace gatsbi::gtsp {
namespace {

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

class Cursor {
 public:
  explicit Cursor(std::string_view text) : text_(text) {}
  bool atEnd() const { return pos_ >= text_.size(); }
  std::size_t line() const { return line_; }

  // The next whitespace-separated token, across line breaks; empty at the end.
  std::string_view token() {
    while (pos_ < text_.size() && (isSpace(text_[pos_]) || text_[pos_] == '\n')) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    const std::size_t b = pos_;
    while (pos_ < text_.size() && !isSpace(text_[pos_]) && text_[pos_] != '\n') ++pos_;
    return text_.substr(b, pos_ - b);
  }
  // The rest of the current line (without the line break), consuming the break.
  std::string_view restOfLine() {
    const std::size_t b = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    std::string_view s = text_.substr(b, pos_ - b);
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
    return s;
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
  return s;
}

bool parseInt(std::string_view s, std::int64_t& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parseDouble(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(out);
}

std::int64_t explicitCount(EdgeWeightFormat f, std::int64_t n) {
  switch (f) {
    case EdgeWeightFormat::kFullMatrix: return n * n;
    case EdgeWeightFormat::kLowerDiagRow:
    case EdgeWeightFormat::kUpperDiagRow: return n * (n + 1) / 2;
    case EdgeWeightFormat::kUpperRow:
    case EdgeWeightFormat::kLowerRow: return n * (n - 1) / 2;
    default: return -1;
  }
}

EdgeWeightType weightTypeOf(std::string_view v) {
  if (v == "EUC_2D") return EdgeWeightType::kEuc2d;
  if (v == "CEIL_2D") return EdgeWeightType::kCeil2d;
  if (v == "ATT") return EdgeWeightType::kAtt;
  if (v == "GEO") return EdgeWeightType::kGeo;
  if (v == "GEOM") return EdgeWeightType::kGeom;
  if (v == "EXPLICIT") return EdgeWeightType::kExplicit;
  return EdgeWeightType::kUnknown;
}

bool weightFormatOf(std::string_view v, EdgeWeightFormat& f) {
  if (v == "FUNCTION") f = EdgeWeightFormat::kFunction;
  else if (v == "FULL_MATRIX") f = EdgeWeightFormat::kFullMatrix;
  else if (v == "LOWER_DIAG_ROW") f = EdgeWeightFormat::kLowerDiagRow;
  else if (v == "UPPER_DIAG_ROW") f = EdgeWeightFormat::kUpperDiagRow;
  else if (v == "UPPER_ROW") f = EdgeWeightFormat::kUpperRow;
  else if (v == "LOWER_ROW") f = EdgeWeightFormat::kLowerRow;
  else return false;
  return true;
}

// TSPLIB GEO: whole degrees plus minutes, to radians, with TSPLIB's own value of pi.
double geoRadians(double x) {
  constexpr double kTsplibPi = 3.141592;
  const double deg = std::trunc(x);
  const double min = x - deg;
  return kTsplibPi * (deg + 5.0 * min / 3.0) / 180.0;
}

double clampUnit(double v) { return std::min(1.0, std::max(-1.0, v)); }

}  // namespace

const char* toString(EdgeWeightType t) {
  switch (t) {
    case EdgeWeightType::kEuc2d: return "EUC_2D";
    case EdgeWeightType::kCeil2d: return "CEIL_2D";
    case EdgeWeightType::kAtt: return "ATT";
    case EdgeWeightType::kGeo: return "GEO";
    case EdgeWeightType::kGeom: return "GEOM";
    case EdgeWeightType::kExplicit: return "EXPLICIT";
    case EdgeWeightType::kUnknown: break;
  }
  return "UNKNOWN";
}

Cost GtspLibProblem::cost(std::int32_t i, std::int32_t j) const {
  if (i == j) return 0.0;
  const auto ui = static_cast<std::size_t>(i);
  const auto uj = static_cast<std::size_t>(j);
  switch (weight_type) {
    case EdgeWeightType::kEuc2d: {
      const double dx = x[ui] - x[uj], dy = y[ui] - y[uj];
      return std::floor(std::sqrt(dx * dx + dy * dy) + 0.5);
    }
    case EdgeWeightType::kCeil2d: {
      const double dx = x[ui] - x[uj], dy = y[ui] - y[uj];
      return std::ceil(std::sqrt(dx * dx + dy * dy));
    }
    case EdgeWeightType::kAtt: {
      const double dx = x[ui] - x[uj], dy = y[ui] - y[uj];
      const double r = std::sqrt((dx * dx + dy * dy) / 10.0);
      const double t = std::floor(r + 0.5);
      return t < r ? t + 1.0 : t;
    }
    case EdgeWeightType::kGeo: {
      constexpr double kEarthRadiusKm = 6378.388;
      const double lat_i = geoRadians(x[ui]), lon_i = geoRadians(y[ui]);
      const double lat_j = geoRadians(x[uj]), lon_j = geoRadians(y[uj]);
      const double q1 = std::cos(lon_i - lon_j);
      const double q2 = std::cos(lat_i - lat_j);
      const double q3 = std::cos(lat_i + lat_j);
      return std::trunc(kEarthRadiusKm * std::acos(clampUnit(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3))) + 1.0);
    }
    case EdgeWeightType::kGeom: {
      // Decimal degrees on a sphere of radius 6378388 m (the GEOM rule of LKH).
      constexpr double kPi = 3.14159265358979323846264;
      constexpr double kEarthRadiusM = 6378388.0;
      const double lat_i = kPi * (x[ui] / 180.0), lat_j = kPi * (x[uj] / 180.0);
      const double lon_i = kPi * (y[ui] / 180.0), lon_j = kPi * (y[uj] / 180.0);
      const double q1 = std::cos(lat_j) * std::sin(lon_i - lon_j);
      const double q3 = std::sin((lon_i - lon_j) / 2.0);
      const double q4 = std::cos((lon_i - lon_j) / 2.0);
      const double q2 = std::sin(lat_i + lat_j) * q3 * q3 - std::sin(lat_i - lat_j) * q4 * q4;
      const double q5 = std::cos(lat_i - lat_j) * q4 * q4 - std::cos(lat_i + lat_j) * q3 * q3;
      return std::trunc(kEarthRadiusM * std::atan2(std::sqrt(q1 * q1 + q2 * q2), q5) + 1.0);
    }
    case EdgeWeightType::kExplicit: {
      const std::int64_t n = dimension;
      std::int64_t a = i, b = j, k = 0;
      switch (weight_format) {
        case EdgeWeightFormat::kFullMatrix: k = a * n + b; break;
        case EdgeWeightFormat::kLowerDiagRow:
          if (a < b) std::swap(a, b);
          k = a * (a + 1) / 2 + b;
          break;
        case EdgeWeightFormat::kUpperDiagRow:
          if (a > b) std::swap(a, b);
          k = a * n - a * (a - 1) / 2 + (b - a);
          break;
        case EdgeWeightFormat::kUpperRow:
          if (a > b) std::swap(a, b);
          k = a * (n - 1) - a * (a - 1) / 2 + (b - a - 1);
          break;
        case EdgeWeightFormat::kLowerRow:
          if (a < b) std::swap(a, b);
          k = a * (a - 1) / 2 + b;
          break;
        default: return kInfiniteCost;
      }
      return weights[static_cast<std::size_t>(k)];
    }
    case EdgeWeightType::kUnknown: break;
  }
  return kInfiniteCost;
}

Status parseGtspLib(std::string_view text, GtspLibProblem& out, ParseError* error) {
  out = GtspLibProblem{};
  Cursor cur(text);
  ParseError local;
  ParseError& err = error != nullptr ? *error : local;
  auto fail = [&](const char* reason) {
    err.line = cur.line();
    err.reason = reason;
    return Status::kParseError;
  };
  bool have_coords = false, have_weights = false, have_sets = false, have_type = false;

  while (!cur.atEnd()) {
    const std::size_t line = cur.line();
    std::string_view rest = trim(cur.restOfLine());
    if (rest.empty()) continue;
    // KEY : value, KEY: value, KEY value, or a section keyword alone (possibly with a colon).
    std::size_t k = 0;
    while (k < rest.size() && !isSpace(rest[k]) && rest[k] != ':') ++k;
    const std::string_view key = rest.substr(0, k);
    std::string_view value = trim(rest.substr(k));
    if (!value.empty() && value.front() == ':') value = trim(value.substr(1));
    err.line = line;

    if (key == "EOF") break;
    if (key == "NAME") {
      out.name.assign(value.substr(0, std::min<std::size_t>(value.size(), 256)));
    } else if (key == "TYPE") {
      out.type.assign(value.substr(0, std::min<std::size_t>(value.size(), 256)));
    } else if (key == "COMMENT" || key == "NODE_COORD_TYPE" || key == "DISPLAY_DATA_TYPE") {
      // Free text or a rule that the weight type already implies.
    } else if (key == "DIMENSION" || key == "GTSP_SETS") {
      std::int64_t v = 0;
      if (!parseInt(value, v)) return fail("DIMENSION/GTSP_SETS is not an integer");
      if (v <= 0 || v > kMaxDimension) return fail("DIMENSION/GTSP_SETS out of range");
      if (key == "DIMENSION") {
        if (out.dimension != 0) return fail("DIMENSION given twice");
        out.dimension = static_cast<std::int32_t>(v);
      } else {
        if (out.set_count != 0) return fail("GTSP_SETS given twice");
        out.set_count = static_cast<std::int32_t>(v);
      }
    } else if (key == "EDGE_WEIGHT_TYPE") {
      out.weight_type = weightTypeOf(value);
      if (out.weight_type == EdgeWeightType::kUnknown) return fail("unsupported EDGE_WEIGHT_TYPE");
      have_type = true;
    } else if (key == "EDGE_WEIGHT_FORMAT") {
      if (!weightFormatOf(value, out.weight_format)) return fail("unsupported EDGE_WEIGHT_FORMAT");
    } else if (key == "NODE_COORD_SECTION" || key == "DISPLAY_DATA_SECTION") {
      if (out.dimension == 0) return fail("coordinate section before DIMENSION");
      const bool coords = key == "NODE_COORD_SECTION";
      if (coords && have_coords) return fail("NODE_COORD_SECTION given twice");
      const auto n = static_cast<std::size_t>(out.dimension);
      std::vector<std::uint8_t> seen(n, 0);
      if (coords) {
        out.x.assign(n, 0.0);
        out.y.assign(n, 0.0);
      }
      for (std::size_t r = 0; r < n; ++r) {
        std::int64_t id = 0;
        double xv = 0.0, yv = 0.0;
        if (!parseInt(cur.token(), id)) return fail("node id expected");
        if (id < 1 || id > out.dimension) return fail("node id out of range");
        if (seen[static_cast<std::size_t>(id - 1)]++ != 0) return fail("node id repeated");
        if (!parseDouble(cur.token(), xv) || !parseDouble(cur.token(), yv)) return fail("coordinate expected");
        if (coords) {
          out.x[static_cast<std::size_t>(id - 1)] = xv;
          out.y[static_cast<std::size_t>(id - 1)] = yv;
        }
      }
      have_coords = have_coords || coords;
      cur.restOfLine();
    } else if (key == "EDGE_WEIGHT_SECTION") {
      if (out.dimension == 0) return fail("EDGE_WEIGHT_SECTION before DIMENSION");
      if (have_weights) return fail("EDGE_WEIGHT_SECTION given twice");
      const std::int64_t count = explicitCount(out.weight_format, out.dimension);
      if (count < 0) return fail("EDGE_WEIGHT_SECTION without a matrix EDGE_WEIGHT_FORMAT");
      // Grow with what is actually there: a huge DIMENSION in a short text costs nothing.
      for (std::int64_t t = 0; t < count; ++t) {
        double w = 0.0;
        const std::string_view tok = cur.token();
        if (tok.empty()) return fail("edge weight section ends early");
        if (!parseDouble(tok, w)) return fail("edge weight is not a number");
        if (w < 0.0) return fail("negative edge weight");
        out.weights.push_back(w);
      }
      have_weights = true;
      cur.restOfLine();
    } else if (key == "GTSP_SET_SECTION") {
      if (out.dimension == 0 || out.set_count == 0) return fail("GTSP_SET_SECTION before DIMENSION and GTSP_SETS");
      if (out.set_count > out.dimension) return fail("more sets than nodes");
      if (have_sets) return fail("GTSP_SET_SECTION given twice");
      out.set_of.assign(static_cast<std::size_t>(out.dimension), -1);
      std::vector<std::uint8_t> set_seen(static_cast<std::size_t>(out.set_count), 0);
      for (std::int32_t s = 0; s < out.set_count; ++s) {
        std::int64_t id = 0;
        if (!parseInt(cur.token(), id)) return fail("set id expected");
        if (id < 1 || id > out.set_count) return fail("set id out of range");
        if (set_seen[static_cast<std::size_t>(id - 1)]++ != 0) return fail("set id repeated");
        std::int32_t members = 0;
        for (;;) {
          std::int64_t v = 0;
          const std::string_view tok = cur.token();
          if (tok.empty()) return fail("set list ends without -1");
          if (!parseInt(tok, v)) return fail("node id expected in set list");
          if (v == -1) break;
          if (v < 1 || v > out.dimension) return fail("node id in set out of range");
          std::int32_t& slot = out.set_of[static_cast<std::size_t>(v - 1)];
          if (slot != -1) return fail("node in two sets");
          slot = static_cast<std::int32_t>(id - 1);
          ++members;
        }
        if (members == 0) return fail("empty set");
      }
      have_sets = true;
      cur.restOfLine();
    } else {
      return fail("unknown keyword");
    }
  }

  err.line = cur.line();
  if (out.dimension == 0) return fail("no DIMENSION");
  if (out.set_count == 0 || !have_sets) return fail("no GTSP_SETS / GTSP_SET_SECTION");
  if (!have_type) return fail("no EDGE_WEIGHT_TYPE");
  for (std::int32_t s : out.set_of) {
    if (s < 0) return fail("node in no set");
  }
  if (out.weight_type == EdgeWeightType::kExplicit) {
    if (!have_weights) return fail("EXPLICIT weights without EDGE_WEIGHT_SECTION");
  } else if (!have_coords) {
    return fail("no NODE_COORD_SECTION");
  }
  return Status::kOk;
}

Status buildInstance(const GtspLibProblem& problem, Instance& out) {
  const Capacity& cap = out.capacity();
  if (problem.dimension > cap.max_vertices || problem.set_count > cap.max_clusters) {
    return Status::kCapacityExceeded;
  }
  // A problem that did not come out of parseGtspLib() in one piece is refused, not indexed.
  const auto n = static_cast<std::size_t>(problem.dimension);
  if (problem.dimension <= 0 || problem.set_count <= 0 || problem.set_of.size() != n) return Status::kParseError;
  for (std::int32_t c : problem.set_of) {
    if (c < 0 || c >= problem.set_count) return Status::kParseError;
  }
  if (problem.weight_type == EdgeWeightType::kExplicit) {
    const std::int64_t need = explicitCount(problem.weight_format, problem.dimension);
    if (need < 0 || problem.weights.size() != static_cast<std::size_t>(need)) return Status::kParseError;
  } else if (problem.weight_type == EdgeWeightType::kUnknown || problem.x.size() != n || problem.y.size() != n) {
    return Status::kParseError;
  }
  out.reset(ClusterModel::kPartition);
  Status s = out.setClusterCount(problem.set_count);
  if (s != Status::kOk) return s;
  for (std::int32_t v = 0; v < problem.dimension; ++v) {
    s = out.addVertex(problem.set_of[static_cast<std::size_t>(v)]);
    if (s != Status::kOk) return s;
  }
  for (std::int32_t i = 0; i < problem.dimension; ++i) {
    for (std::int32_t j = 0; j < problem.dimension; ++j) {
      if (i == j) continue;
      s = out.setCost(i, j, problem.cost(i, j));
      if (s != Status::kOk) return s;
    }
  }
  return Status::kOk;
}

}  // namespace gatsbi::gtsp
