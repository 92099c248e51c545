// STL reader (binary and ASCII) and the mesh sanity checks. No assimp here: this file is also
// compiled into the fuzz harness, which builds without the tools.
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "tools/sitl/world/mesh_io.hpp"

namespace gatsbi::sitl {
namespace {
constexpr std::size_t kBinaryHeaderBytes = 80;
constexpr std::size_t kBinaryFacetBytes = 50;
constexpr std::size_t kMaxTokenChars = 64;

float readFloatLe(const std::uint8_t* p) {
  std::uint32_t u = static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
                    static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

StlParse fail(StlError e, std::string detail) {
  StlParse r;
  r.error = e;
  r.detail = std::move(detail);
  return r;
}

bool vertexOk(const Vec3& v, const MeshLimits& limits, StlError& e) {
  if (!v.allFinite()) {
    e = StlError::kNonFinite;
    return false;
  }
  if (v.cwiseAbs().maxCoeff() > limits.max_abs_coordinate_m) {
    e = StlError::kCoordinateTooLarge;
    return false;
  }
  return true;
}

StlParse parseBinary(std::span<const std::uint8_t> bytes, const MeshLimits& limits) {
  if (bytes.size() < kBinaryHeaderBytes + 4) return fail(StlError::kTooShort, "binary STL needs at least 84 bytes");
  const std::uint8_t* c = bytes.data() + kBinaryHeaderBytes;
  const std::uint32_t n = static_cast<std::uint32_t>(c[0]) | static_cast<std::uint32_t>(c[1]) << 8 |
                          static_cast<std::uint32_t>(c[2]) << 16 | static_cast<std::uint32_t>(c[3]) << 24;
  if (n > limits.max_triangles)
    return fail(StlError::kTooManyTriangles, "binary STL declares " + std::to_string(n) + " triangles (limit " +
                                                 std::to_string(limits.max_triangles) + ")");
  const std::uint64_t expected = kBinaryHeaderBytes + 4 + static_cast<std::uint64_t>(n) * kBinaryFacetBytes;
  if (expected != bytes.size())
    return fail(StlError::kCountMismatch, "binary STL declares " + std::to_string(n) + " triangles = " +
                                              std::to_string(expected) + " bytes, file has " +
                                              std::to_string(bytes.size()));
  StlParse r;
  r.triangles.reserve(n);
  const std::uint8_t* p = c + 4;
  for (std::uint32_t i = 0; i < n; ++i, p += kBinaryFacetBytes) {
    Vec3 v[3];
    for (int k = 0; k < 3; ++k) {
      const std::uint8_t* q = p + 12 + 12 * k;
      v[k] = Vec3(readFloatLe(q), readFloatLe(q + 4), readFloatLe(q + 8));
      StlError e{};
      if (!vertexOk(v[k], limits, e)) return fail(e, "facet " + std::to_string(i) + ": bad vertex");
    }
    r.triangles.push_back({v[0], v[1], v[2], SurfaceTag::kInfrastructure});
  }
  if (r.triangles.empty()) return fail(StlError::kEmpty, "binary STL holds no triangle");
  return r;
}

// Tokenizer over ASCII STL: whitespace-separated words, line numbers for messages.
class Tokens {
 public:
  explicit Tokens(std::span<const std::uint8_t> b) : b_(b) {}
  bool next(std::string_view& tok) {
    while (pos_ < b_.size() && std::isspace(b_[pos_])) {
      if (b_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= b_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < b_.size() && !std::isspace(b_[pos_])) ++pos_;
    tok = std::string_view(reinterpret_cast<const char*>(b_.data()) + start, pos_ - start);
    return true;
  }
  void skipLine() {
    while (pos_ < b_.size() && b_[pos_] != '\n') ++pos_;
  }
  std::size_t line() const { return line_; }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

bool parseNumber(std::string_view tok, double& out) {
  if (tok.empty() || tok.size() > kMaxTokenChars) return false;
  char buf[kMaxTokenChars + 1];
  std::memcpy(buf, tok.data(), tok.size());
  buf[tok.size()] = '\0';
  char* end = nullptr;
  out = std::strtod(buf, &end);
  return end == buf + tok.size();
}

StlParse parseAscii(std::span<const std::uint8_t> bytes, const MeshLimits& limits) {
  Tokens t(bytes);
  std::string_view tok;
  auto syntax = [&](const std::string& what) {
    return fail(StlError::kAsciiSyntax, "line " + std::to_string(t.line()) + ": " + what);
  };
  if (!t.next(tok) || !iequals(tok, "solid")) return syntax("expected 'solid'");
  t.skipLine();  // the solid's name
  StlParse r;
  r.ascii = true;
  for (;;) {
    if (!t.next(tok)) return syntax("missing 'endsolid'");
    if (iequals(tok, "endsolid")) break;
    if (!iequals(tok, "facet")) return syntax("expected 'facet' or 'endsolid'");
    if (!t.next(tok) || !iequals(tok, "normal")) return syntax("expected 'normal'");
    for (int k = 0; k < 3; ++k) {
      double ignored;
      if (!t.next(tok) || !parseNumber(tok, ignored)) return syntax("bad normal component");
    }
    if (!t.next(tok) || !iequals(tok, "outer")) return syntax("expected 'outer'");
    if (!t.next(tok) || !iequals(tok, "loop")) return syntax("expected 'loop'");
    Vec3 v[3];
    for (int k = 0; k < 3; ++k) {
      if (!t.next(tok) || !iequals(tok, "vertex")) return syntax("expected 'vertex'");
      for (int a = 0; a < 3; ++a) {
        double x;
        if (!t.next(tok) || !parseNumber(tok, x)) return syntax("bad vertex coordinate");
        v[k][a] = x;
      }
      StlError e{};
      if (!vertexOk(v[k], limits, e)) return fail(e, "line " + std::to_string(t.line()) + ": bad vertex");
    }
    if (!t.next(tok) || !iequals(tok, "endloop")) return syntax("expected 'endloop'");
    if (!t.next(tok) || !iequals(tok, "endfacet")) return syntax("expected 'endfacet'");
    if (r.triangles.size() >= limits.max_triangles)
      return fail(StlError::kTooManyTriangles, "ASCII STL has more than " + std::to_string(limits.max_triangles) +
                                                   " triangles");
    r.triangles.push_back({v[0], v[1], v[2], SurfaceTag::kInfrastructure});
  }
  if (r.triangles.empty()) return fail(StlError::kEmpty, "ASCII STL holds no triangle");
  return r;
}

bool startsWithSolid(std::span<const std::uint8_t> bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && std::isspace(bytes[i])) ++i;
  return bytes.size() - i >= 5 && iequals(std::string_view(reinterpret_cast<const char*>(bytes.data()) + i, 5), "solid");
}
}  // namespace

const char* toString(StlError e) {
  switch (e) {
    case StlError::kNone: return "none";
    case StlError::kTooShort: return "too_short";
    case StlError::kCountMismatch: return "count_mismatch";
    case StlError::kTooManyTriangles: return "too_many_triangles";
    case StlError::kAsciiSyntax: return "ascii_syntax";
    case StlError::kNonFinite: return "non_finite";
    case StlError::kCoordinateTooLarge: return "coordinate_too_large";
    case StlError::kEmpty: return "empty";
  }
  return "?";
}

StlParse parseStl(std::span<const std::uint8_t> bytes, const MeshLimits& limits) {
  if (startsWithSolid(bytes)) {
    StlParse ascii = parseAscii(bytes, limits);
    if (ascii.error == StlError::kNone) return ascii;
    // "solid" in a binary header: read it as binary only when the size says binary exactly.
    if (bytes.size() >= kBinaryHeaderBytes + 4) {
      const std::uint8_t* c = bytes.data() + kBinaryHeaderBytes;
      const std::uint64_t n = static_cast<std::uint64_t>(c[0]) | static_cast<std::uint64_t>(c[1]) << 8 |
                              static_cast<std::uint64_t>(c[2]) << 16 | static_cast<std::uint64_t>(c[3]) << 24;
      if (kBinaryHeaderBytes + 4 + n * kBinaryFacetBytes == bytes.size()) return parseBinary(bytes, limits);
    }
    return ascii;
  }
  return parseBinary(bytes, limits);
}

Result<bool> checkMesh(std::span<const Triangle> triangles, const MeshLimits& limits) {
  if (triangles.empty()) return Result<bool>::failure("mesh is empty (no triangles)");
  if (triangles.size() > limits.max_triangles)
    return Result<bool>::failure("mesh has " + std::to_string(triangles.size()) + " triangles (limit " +
                                 std::to_string(limits.max_triangles) + ")");
  Aabb box;
  std::size_t usable = 0;
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& t = triangles[i];
    for (const Vec3* v : {&t.a_enu_m, &t.b_enu_m, &t.c_enu_m}) {
      if (!v->allFinite()) return Result<bool>::failure("triangle " + std::to_string(i) + " has a NaN or infinite vertex");
      if (v->cwiseAbs().maxCoeff() > limits.max_abs_coordinate_m)
        return Result<bool>::failure("triangle " + std::to_string(i) + " has a coordinate beyond " +
                                     std::to_string(limits.max_abs_coordinate_m) + " m (wrong units?)");
      box.extend(*v);
    }
    if (t.area_m2() > 1e-12) ++usable;
  }
  if (usable == 0) return Result<bool>::failure("mesh has only degenerate (zero-area) triangles");
  if (box.size_m().maxCoeff() > limits.max_extent_m)
    return Result<bool>::failure("mesh spans " + std::to_string(box.size_m().maxCoeff()) + " m (limit " +
                                 std::to_string(limits.max_extent_m) + " m)");
  if (box.size_m().maxCoeff() <= 0) return Result<bool>::failure("mesh has zero extent");
  return Result<bool>::success(true);
}

Vec3 meshToWorld(const Vec3& p, UpAxis up) { return up == UpAxis::kY ? Vec3(p.x(), -p.z(), p.y()) : p; }

Result<UpAxis> parseUpAxis(const std::string& text) {
  if (text == "z" || text == "Z") return Result<UpAxis>::success(UpAxis::kZ);
  if (text == "y" || text == "Y") return Result<UpAxis>::success(UpAxis::kY);
  return Result<UpAxis>::failure("--up must be z or y, not '" + text + "'");
}

}  // namespace gatsbi::sitl
