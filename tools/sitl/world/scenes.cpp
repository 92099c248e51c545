#include "tools/sitl/world/scenes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numbers>

#include "tools/sitl/world/rng.hpp"

namespace gatsbi::sitl {

namespace {
const Vec3 kProceduralOffsetM(0.37, 0.29, 0.23);
}  // namespace
namespace {
constexpr double kPi = std::numbers::pi;

constexpr std::array<SceneInfo, 7> kScenes = {{
    {"arch_bridge", "concrete deck arch bridge, ~48 m span, vault, spandrel columns, abutments, trees"},
    {"covered_bridge", "timber covered bridge, ~36 m, walls with windows, gable roof, piers, trees"},
    {"box_girder_bridge", "closed box-girder bridge, ~56 m, two piers, abutments, trees"},
    {"truss_bridge", "iron Warren truss bridge, ~48 m, chords, diagonals, verticals, bracing, trees"},
    {"steel_bridge_hills", "steel plate-girder bridge, ~60 m, across a valley between two hills with trees"},
    {"silo", "two grain silos, 16 m and 12 m tall, conical roofs, a conveyor gallery, trees"},
    {"chemical_plant", "tanks, a column, a horizontal vessel and pipes on racks (rack supports are obstacles)"},
}};

// A conifer: trunk cylinder and a cone crown, tagged obstacle.
void tree(MeshBuilder& m, const Vec3& base, double height_m, double crown_radius_m) {
  m.setTag(SurfaceTag::kObstacle);
  const double trunk = 0.35 * height_m;
  m.cylinder(base, Vec3::UnitZ(), 0.2, trunk, 6, false);
  m.cone(base + Vec3(0, 0, trunk), base + Vec3(0, 0, height_m), crown_radius_m, 8);
}

// Trees scattered in a ring region, away from a keep-out box and from the take-off point (no
// crown within kHomeClearM of it: a vehicle that takes off under a tree is boxed in).
constexpr double kHomeClearM = 8.0;
void scatterTrees(MeshBuilder& m, SplitMix64& rng, int count, double x_lo, double x_hi, double y_lo, double y_hi,
                  const Aabb& keep_out, const Vec3& home, const std::function<double(double, double)>& ground = nullptr) {
  int placed = 0;
  for (int attempt = 0; attempt < count * 40 && placed < count; ++attempt) {
    const double x = rng.uniform(x_lo, x_hi), y = rng.uniform(y_lo, y_hi);
    const double h = rng.uniform(6.0, 11.0), r = rng.uniform(1.5, 2.8);
    if (x + r > keep_out.min_enu_m.x() && x - r < keep_out.max_enu_m.x() && y + r > keep_out.min_enu_m.y() &&
        y - r < keep_out.max_enu_m.y())
      continue;
    if (std::hypot(x - home.x(), y - home.y()) < kHomeClearM + r) continue;
    const double z = ground ? ground(x, y) - 0.3 : 0.0;
    tree(m, Vec3(x, y, z), h, r);
    ++placed;
  }
}

Aabb box2(double x0, double x1, double y0, double y1) {
  Aabb b;
  b.extend(Vec3(x0, y0, 0));
  b.extend(Vec3(x1, y1, 0));
  return b;
}

void archBridge(MeshBuilder& m, SplitMix64& rng, Vec3& home) {
  const double span = rng.uniform(40.0, 44.0);  // clear span of the vault
  const double half = span / 2;
  const double rise = rng.uniform(6.5, 7.5);
  const double deck_top = rise + 2.2;
  const double width = 6.0;
  const double length = span + 8.0;
  m.setTag(SurfaceTag::kInfrastructure);
  // Deck and parapets.
  m.box(Vec3(0, 0, deck_top - 0.4), Vec3(length / 2, width / 2, 0.4));
  for (double s : {-1.0, 1.0}) m.box(Vec3(0, s * (width / 2 - 0.15), deck_top + 0.5), Vec3(length / 2, 0.15, 0.5));
  // Vault: parabolic barrel, 1 m thick, full width, in segments.
  const int segments = 28;
  auto arch_z = [&](double x) { return rise * (1.0 - (x / half) * (x / half)); };
  for (int s = 0; s < segments; ++s) {
    const double xa = -half + span * s / segments, xb = -half + span * (s + 1) / segments;
    m.beam(Vec3(xa, 0, arch_z(xa) + 0.5), Vec3(xb, 0, arch_z(xb) + 0.5), width - 0.4, 1.0);
  }
  // Spandrel columns between vault and deck.
  for (double x = -half + 4.0; x <= half - 4.0 + 1e-9; x += 4.0) {
    const double z0 = arch_z(x) + 0.9, z1 = deck_top - 0.8;
    if (z1 - z0 < 0.5) continue;
    for (double s : {-1.0, 1.0}) m.box(Vec3(x, s * 2.2, 0.5 * (z0 + z1)), Vec3(0.35, 0.35, 0.5 * (z1 - z0)));
  }
  // Abutments.
  for (double s : {-1.0, 1.0}) m.box(Vec3(s * (half + 2.0), 0, deck_top / 2 - 0.4), Vec3(2.0, width / 2 + 0.5, deck_top / 2 - 0.4));
  home = Vec3(-length / 2 - 8.0, -12.0, 0.0);
  scatterTrees(m, rng, 10, -length / 2 - 14, length / 2 + 14, -26, 26, box2(-length / 2 - 4, length / 2 + 4, -9, 9), home);
}

void coveredBridge(MeshBuilder& m, SplitMix64& rng, Vec3& home) {
  const double length = rng.uniform(34.0, 38.0);
  const double width = 5.0, wall_h = 3.0;
  const double deck_z = 3.5;
  m.setTag(SurfaceTag::kInfrastructure);
  m.box(Vec3(0, 0, deck_z - 0.25), Vec3(length / 2, width / 2 + 0.2, 0.25));
  // Side walls: posts every 3 m, top and bottom rails, solid panels except window bays.
  const int bays = static_cast<int>(length / 3.0);
  const double bay = length / bays;
  for (double s : {-1.0, 1.0}) {
    const double y = s * (width / 2);
    m.box(Vec3(0, y, deck_z + 0.5), Vec3(length / 2, 0.12, 0.5));          // lower panel
    m.box(Vec3(0, y, deck_z + wall_h - 0.3), Vec3(length / 2, 0.12, 0.3));  // top rail
    for (int b = 0; b < bays; ++b) {
      const double x0 = -length / 2 + b * bay;
      const bool window = (b % 2 == 1);
      if (!window) m.box(Vec3(x0 + bay / 2, y, deck_z + 1.0 + (wall_h - 1.6) / 2), Vec3(bay / 2, 0.12, (wall_h - 1.6) / 2));
      m.box(Vec3(x0, y, deck_z + wall_h / 2), Vec3(0.15, 0.15, wall_h / 2));  // post
    }
    m.box(Vec3(length / 2, y, deck_z + wall_h / 2), Vec3(0.15, 0.15, wall_h / 2));
  }
  // Gable roof: two sloped slabs.
  const double ridge = 1.6, eave_z = deck_z + wall_h;
  for (double s : {-1.0, 1.0}) {
    const Vec3 a(-length / 2 - 0.5, s * (width / 2 + 0.6), eave_z - 0.1), b(length / 2 + 0.5, s * (width / 2 + 0.6), eave_z - 0.1);
    const Vec3 c(length / 2 + 0.5, 0, eave_z + ridge), d(-length / 2 - 0.5, 0, eave_z + ridge);
    const Vec3 up(0, 0, 0.2);
    m.quad(a, b, c, d);
    m.quad(a + up, d + up, c + up, b + up);
    m.quad(a, a + up, b + up, b);
    m.quad(a, d, d + up, a + up);
    m.quad(b, b + up, c + up, c);
  }
  // Piers and abutments.
  for (double x : {-length / 6, length / 6}) m.box(Vec3(x, 0, (deck_z - 0.5) / 2), Vec3(0.8, width / 2, (deck_z - 0.5) / 2));
  for (double s : {-1.0, 1.0}) m.box(Vec3(s * (length / 2 + 1.5), 0, (deck_z - 0.5) / 2), Vec3(1.5, width / 2 + 0.8, (deck_z - 0.5) / 2));
  home = Vec3(-length / 2 - 9.0, -11.0, 0.0);
  scatterTrees(m, rng, 9, -length / 2 - 14, length / 2 + 14, -24, 24, box2(-length / 2 - 5, length / 2 + 5, -8, 8), home);
}

void boxGirderBridge(MeshBuilder& m, SplitMix64& rng, Vec3& home) {
  const double length = rng.uniform(54.0, 58.0);
  const double bottom = rng.uniform(9.0, 10.5);
  const double depth = 2.5, width = 5.0;
  m.setTag(SurfaceTag::kInfrastructure);
  m.box(Vec3(0, 0, bottom + depth / 2), Vec3(length / 2, width / 2, depth / 2));  // the closed box
  m.box(Vec3(0, 0, bottom + depth + 0.15), Vec3(length / 2, 4.5, 0.15));          // deck with cantilevers
  for (double s : {-1.0, 1.0}) m.box(Vec3(0, s * 4.35, bottom + depth + 0.8), Vec3(length / 2, 0.15, 0.5));
  for (double x : {-length / 5, length / 5}) {
    m.box(Vec3(x, 0, (bottom - 0.5) / 2), Vec3(1.0, 1.5, (bottom - 0.5) / 2));     // pier column
    m.box(Vec3(x, 0, bottom - 0.25), Vec3(1.2, 2.2, 0.25));                         // pier cap
  }
  for (double s : {-1.0, 1.0})
    m.box(Vec3(s * (length / 2 + 2.0), 0, (bottom + depth) / 2), Vec3(2.0, 4.0, (bottom + depth) / 2));
  home = Vec3(-length / 2 - 10.0, -12.0, 0.0);
  scatterTrees(m, rng, 10, -length / 2 - 14, length / 2 + 14, -26, 26, box2(-length / 2 - 6, length / 2 + 6, -9, 9), home);
}

void trussBridge(MeshBuilder& m, SplitMix64& rng, Vec3& home) {
  const int panels = 8;
  const double panel = rng.uniform(5.6, 6.2);
  const double length = panels * panel;
  const double height = rng.uniform(5.5, 6.5), width = 6.0;
  const double z0 = 5.0;  // bottom chord / deck level
  const double member = 0.35;
  m.setTag(SurfaceTag::kInfrastructure);
  for (double s : {-1.0, 1.0}) {
    const double y = s * width / 2;
    m.beam(Vec3(-length / 2, y, z0), Vec3(length / 2, y, z0), member, 0.5);                      // bottom chord
    m.beam(Vec3(-length / 2 + panel, y, z0 + height), Vec3(length / 2 - panel, y, z0 + height), member, 0.5);  // top chord
    for (int p = 0; p <= panels; ++p) {
      const double x = -length / 2 + p * panel;
      if (p >= 1 && p <= panels - 1) m.beam(Vec3(x, y, z0), Vec3(x, y, z0 + height), member, member);  // verticals
    }
    // End posts (inclined) and Warren diagonals.
    m.beam(Vec3(-length / 2, y, z0), Vec3(-length / 2 + panel, y, z0 + height), member, 0.45);
    m.beam(Vec3(length / 2, y, z0), Vec3(length / 2 - panel, y, z0 + height), member, 0.45);
    for (int p = 1; p < panels - 1; ++p) {
      const double xa = -length / 2 + p * panel, xb = xa + panel;
      if (p % 2 == 1) m.beam(Vec3(xa, y, z0 + height), Vec3(xb, y, z0), member, member);
      else m.beam(Vec3(xa, y, z0), Vec3(xb, y, z0 + height), member, member);
    }
  }
  // Top lateral struts and deck.
  for (int p = 1; p <= panels - 1; ++p) {
    const double x = -length / 2 + p * panel;
    m.beam(Vec3(x, -width / 2, z0 + height), Vec3(x, width / 2, z0 + height), member, member);
  }
  m.box(Vec3(0, 0, z0 - 0.1), Vec3(length / 2, width / 2 - 0.2, 0.2));
  for (double s : {-1.0, 1.0}) m.box(Vec3(s * (length / 2 + 1.5), 0, (z0 - 0.3) / 2), Vec3(1.5, width / 2 + 1.0, (z0 - 0.3) / 2));
  home = Vec3(-length / 2 - 9.0, -12.0, 0.0);
  scatterTrees(m, rng, 10, -length / 2 - 14, length / 2 + 14, -26, 26, box2(-length / 2 - 5, length / 2 + 5, -9, 9), home);
}

void steelBridgeHills(MeshBuilder& m, SplitMix64& rng, Vec3& home, double& deck_z_out) {
  const double length = rng.uniform(58.0, 62.0);
  const double hill_h = rng.uniform(11.0, 13.0), hill_x = length / 2 + 10.0, sigma = 14.0;
  auto ground = [=](double x, double y) {
    const double dx = std::abs(x) - hill_x;
    return hill_h * std::exp(-(dx * dx) / (2 * sigma * sigma)) * std::exp(-(y * y) / (2 * 45.0 * 45.0));
  };
  m.setTag(SurfaceTag::kObstacle);
  m.heightField(-length / 2 - 40, length / 2 + 40, -40, 40, 2.0, ground);
  const double deck_z = std::max(ground(length / 2, 0), ground(-length / 2, 0)) + 3.0;
  deck_z_out = deck_z;
  m.setTag(SurfaceTag::kInfrastructure);
  m.box(Vec3(0, 0, deck_z - 0.2), Vec3(length / 2, 3.5, 0.2));  // deck slab
  for (double s : {-1.0, 1.0}) {
    const double y = s * 2.2;
    m.box(Vec3(0, y, deck_z - 0.5), Vec3(length / 2, 0.3, 0.1));    // top flange
    m.box(Vec3(0, y, deck_z - 1.4), Vec3(length / 2, 0.1, 0.8));    // web
    m.box(Vec3(0, y, deck_z - 2.3), Vec3(length / 2, 0.3, 0.1));    // bottom flange
    m.box(Vec3(0, s * 3.35, deck_z + 0.5), Vec3(length / 2, 0.1, 0.5));  // railing
  }
  for (double x = -length / 2 + 5; x < length / 2; x += 5) m.box(Vec3(x, 0, deck_z - 1.4), Vec3(0.1, 2.1, 0.6));  // cross frames
  // Central steel pier: two columns and a cap beam.
  const double cap_z = deck_z - 2.4;
  for (double s : {-1.0, 1.0}) m.box(Vec3(0, s * 2.2, cap_z / 2), Vec3(0.5, 0.5, cap_z / 2));
  m.box(Vec3(0, 0, cap_z - 0.3), Vec3(0.6, 3.0, 0.3));
  // Abutments into the hills.
  for (double s : {-1.0, 1.0}) {
    const double x = s * (length / 2 + 1.0);
    const double zg = ground(x, 0) - 1.0;
    m.box(Vec3(x, 0, 0.5 * (zg + deck_z - 0.4)), Vec3(1.0, 3.8, 0.5 * (deck_z - 0.4 - zg)));
  }
  home = Vec3(0.0, -14.0, ground(0.0, -14.0));
  scatterTrees(m, rng, 16, -length / 2 - 35, length / 2 + 35, -35, 35, box2(-length / 2 - 6, length / 2 + 6, -9, 9), home, ground);
}

void silo(MeshBuilder& m, SplitMix64& rng, Vec3& home) {
  const double r1 = rng.uniform(4.5, 5.5), h1 = rng.uniform(15.0, 17.0);
  const double r2 = rng.uniform(2.8, 3.4), h2 = rng.uniform(11.0, 13.0);
  const Vec3 c1(0, 0, 0), c2(r1 + r2 + 4.0, 0, 0);
  m.setTag(SurfaceTag::kInfrastructure);
  m.cylinder(c1, Vec3::UnitZ(), r1, h1, 32);
  m.cone(c1 + Vec3(0, 0, h1), c1 + Vec3(0, 0, h1 + 3.0), r1 + 0.3, 32);
  m.cylinder(c2, Vec3::UnitZ(), r2, h2, 24);
  m.cone(c2 + Vec3(0, 0, h2), c2 + Vec3(0, 0, h2 + 2.0), r2 + 0.2, 24);
  // Conveyor gallery from the small silo's top to the big one's.
  m.beam(c2 + Vec3(-r2 + 0.3, 0, h2 + 0.6), c1 + Vec3(r1 - 0.3, 0, h1 - 1.0), 1.4, 1.6);
  // A support tower under the gallery (obstacle: it is not inspected).
  m.setTag(SurfaceTag::kObstacle);
  const double tx = 0.5 * (r1 + c2.x() - r2);
  const double tz = 0.5 * (h1 + h2) - 1.0;
  for (double s : {-1.0, 1.0}) m.box(Vec3(tx, s * 0.8, tz / 2), Vec3(0.15, 0.15, tz / 2));
  home = Vec3(-r1 - 10.0, -8.0, 0.0);
  scatterTrees(m, rng, 6, -22, 30, -22, 22, box2(-r1 - 6, c2.x() + r2 + 6, -r1 - 6, r1 + 6), home);
}

void chemicalPlant(MeshBuilder& m, SplitMix64& rng, Vec3& home) {
  m.setTag(SurfaceTag::kInfrastructure);
  // Three storage tanks in a row with shallow cone roofs.
  std::array<Vec3, 3> tanks;
  std::array<double, 3> radii{}, heights{};
  for (int t = 0; t < 3; ++t) {
    radii[t] = rng.uniform(3.0, 3.8);
    heights[t] = rng.uniform(8.0, 10.0);
    tanks[t] = Vec3(-14.0 + 10.0 * t, 8.0, 0.0);
    m.cylinder(tanks[t], Vec3::UnitZ(), radii[t], heights[t], 28);
    m.cone(tanks[t] + Vec3(0, 0, heights[t]), tanks[t] + Vec3(0, 0, heights[t] + 1.2), radii[t] + 0.1, 28);
  }
  // Distillation column.
  const Vec3 column(12.0, 8.0, 0.0);
  const double column_h = rng.uniform(16.0, 19.0);
  m.cylinder(column, Vec3::UnitZ(), 1.3, column_h, 20);
  m.cone(column + Vec3(0, 0, column_h), column + Vec3(0, 0, column_h + 1.0), 1.3, 20);
  // Horizontal vessel on saddles.
  m.cylinder(Vec3(-6.0, -8.0, 2.2), Vec3::UnitX(), 1.5, 9.0, 20);
  // Pipe rack along y = 0 at 5 m: pipes (infrastructure) on frames (obstacle).
  const double rack_z = 5.0, x0 = -20.0, x1 = 16.0;
  for (int p = 0; p < 3; ++p) m.cylinder(Vec3(x0, -0.8 + 0.8 * p, rack_z + 0.45), Vec3::UnitX(), 0.3, x1 - x0, 12);
  // Risers from the tanks down to the rack, and one up the column.
  for (int t = 0; t < 3; ++t) {
    const Vec3 a = tanks[t] + Vec3(0, -radii[t] - 0.4, 0);
    m.cylinder(Vec3(a.x(), a.y(), rack_z + 0.45), Vec3::UnitZ(), 0.25, heights[t] - rack_z - 1.0, 10);
    m.cylinder(Vec3(a.x(), 0.0, rack_z + 0.45), Vec3(0, 1, 0), 0.25, a.y(), 10);
  }
  m.cylinder(Vec3(column.x() + 1.6, column.y(), rack_z + 0.45), Vec3::UnitZ(), 0.25, column_h - rack_z - 2.0, 10);
  m.cylinder(Vec3(column.x() + 1.6, 0.0, rack_z + 0.45), Vec3(0, 1, 0), 0.25, column.y(), 10);
  m.setTag(SurfaceTag::kObstacle);
  for (double x = x0 + 1.0; x <= x1; x += 6.0) {
    for (double s : {-1.0, 1.0}) m.box(Vec3(x, s * 1.6, rack_z / 2), Vec3(0.15, 0.15, rack_z / 2));
    m.box(Vec3(x, 0, rack_z), Vec3(0.15, 1.75, 0.15));
  }
  for (double x : {-9.0, -3.0}) m.box(Vec3(x, -8.0, 0.4), Vec3(0.3, 1.2, 0.4));  // saddles
  home = Vec3(-26.0, -12.0, 0.0);
  scatterTrees(m, rng, 8, -34, 30, -26, 26, box2(-25, 21, -14, 16), home);
}

}  // namespace

std::span<const SceneInfo> builtInScenes() { return kScenes; }

bool isBuiltInScene(std::string_view name) {
  return std::any_of(kScenes.begin(), kScenes.end(), [&](const SceneInfo& s) { return s.name == name; });
}

void MeshBuilder::box(const Vec3& centre, const Vec3& half, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  auto corner = [&](int i) {
    const Vec3 l((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(), (i & 4) ? half.z() : -half.z());
    return Vec3(centre.x() + c * l.x() - s * l.y(), centre.y() + s * l.x() + c * l.y(), centre.z() + l.z());
  };
  Vec3 v[8];
  for (int i = 0; i < 8; ++i) v[i] = corner(i);
  // Outward winding.
  quad(v[0], v[2], v[3], v[1]);  // −z
  quad(v[4], v[5], v[7], v[6]);  // +z
  quad(v[0], v[1], v[5], v[4]);  // −y
  quad(v[2], v[6], v[7], v[3]);  // +y
  quad(v[0], v[4], v[6], v[2]);  // −x
  quad(v[1], v[3], v[7], v[5]);  // +x
}

void MeshBuilder::beam(const Vec3& a, const Vec3& b, double width_m, double height_m) {
  const Vec3 d = b - a;
  const double len = d.norm();
  if (len <= 0) return;
  const Vec3 u = d / len;
  Vec3 side = u.cross(Vec3::UnitZ());
  if (side.norm() < 1e-6) side = u.cross(Vec3::UnitX());
  side.normalize();
  const Vec3 up = side.cross(u).normalized();
  const Vec3 w = 0.5 * width_m * side, h = 0.5 * height_m * up;
  const Vec3 p[4] = {-w - h, w - h, w + h, -w + h};
  // (side, up, u) is left-handed (side × up = −u): outward winding runs p[i] → p[i+1] on the end
  // at a and the other way round on the end at b.
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    quad(a + p[i], b + p[i], b + p[j], a + p[j]);
  }
  quad(a + p[0], a + p[1], a + p[2], a + p[3]);
  quad(b + p[0], b + p[3], b + p[2], b + p[1]);
}

void MeshBuilder::cylinder(const Vec3& base, const Vec3& axis, double radius_m, double length_m, int segments, bool caps) {
  Vec3 e1 = axis.cross(Vec3::UnitZ());
  if (e1.norm() < 1e-6) e1 = axis.cross(Vec3::UnitX());
  e1.normalize();
  const Vec3 e2 = axis.cross(e1).normalized();
  const Vec3 top = base + length_m * axis;
  for (int s = 0; s < segments; ++s) {
    const double a0 = 2 * kPi * s / segments, a1 = 2 * kPi * (s + 1) / segments;
    const Vec3 r0 = radius_m * (std::cos(a0) * e1 + std::sin(a0) * e2);
    const Vec3 r1 = radius_m * (std::cos(a1) * e1 + std::sin(a1) * e2);
    quad(base + r0, base + r1, top + r1, top + r0);
    if (caps) {
      triangle(base, base + r1, base + r0);
      triangle(top, top + r0, top + r1);
    }
  }
}

void MeshBuilder::cone(const Vec3& base, const Vec3& apex, double radius_m, int segments, bool cap) {
  const Vec3 axis = (apex - base).normalized();
  Vec3 e1 = axis.cross(Vec3::UnitZ());
  if (e1.norm() < 1e-6) e1 = axis.cross(Vec3::UnitX());
  e1.normalize();
  const Vec3 e2 = axis.cross(e1).normalized();
  for (int s = 0; s < segments; ++s) {
    const double a0 = 2 * kPi * s / segments, a1 = 2 * kPi * (s + 1) / segments;
    const Vec3 r0 = radius_m * (std::cos(a0) * e1 + std::sin(a0) * e2);
    const Vec3 r1 = radius_m * (std::cos(a1) * e1 + std::sin(a1) * e2);
    triangle(base + r0, base + r1, apex);
    if (cap) triangle(base, base + r1, base + r0);
  }
}

Result<Scene> buildScene(const std::string& name_or_path, const SceneOptions& options) {
  Scene scene;
  if (isBuiltInScene(name_or_path)) {
    std::uint64_t name_hash = 0xCBF29CE484222325ULL;  // FNV-1a: the same on every platform
    for (unsigned char ch : name_or_path) name_hash = (name_hash ^ ch) * 0x100000001B3ULL;
    SplitMix64 rng(options.seed * 0x2545F4914F6CDD1DULL ^ name_hash);
    MeshBuilder m;
    Vec3 home = Vec3::Zero();
    double unused_deck = 0;
    if (name_or_path == "arch_bridge") archBridge(m, rng, home);
    else if (name_or_path == "covered_bridge") coveredBridge(m, rng, home);
    else if (name_or_path == "box_girder_bridge") boxGirderBridge(m, rng, home);
    else if (name_or_path == "truss_bridge") trussBridge(m, rng, home);
    else if (name_or_path == "steel_bridge_hills") steelBridgeHills(m, rng, home, unused_deck);
    else if (name_or_path == "silo") silo(m, rng, home);
    else chemicalPlant(m, rng, home);
    scene.name = name_or_path;
    scene.source = "procedural";
    // The generators place surfaces on whole metres; real structures are not aligned with the
    // map's voxel grid, and a surface lying exactly on a voxel boundary would put LiDAR returns
    // (2 mm range steps) on either side of it at random. Shift the structure (not the ground) off
    // the grid by a fixed fraction of a metre.
    for (Triangle& t : m.triangles()) {
      t.a_enu_m += kProceduralOffsetM;
      t.b_enu_m += kProceduralOffsetM;
      t.c_enu_m += kProceduralOffsetM;
    }
    home += Vec3(kProceduralOffsetM.x(), kProceduralOffsetM.y(), 0.0);
    scene.world.addTriangles(m.triangles());
    scene.ground_z_m = 0.0;
    scene.world.addGroundPlane(0.0, options.ground_margin_m);
    scene.home_enu_m = home;
  } else {
    Result<LoadedMesh> mesh = loadMeshFile(name_or_path, options.up, options.limits);
    if (!mesh) {
      if (!std::filesystem::exists(name_or_path)) {
        std::string names;
        for (const SceneInfo& s : kScenes) names += (names.empty() ? "" : ", ") + std::string(s.name);
        return Result<Scene>::failure("unknown scene '" + name_or_path + "': not a built-in scene (" + names +
                                      ") and not a mesh file");
      }
      return Result<Scene>::failure(name_or_path + ": " + mesh.error());
    }
    scene.name = std::filesystem::path(name_or_path).stem().string();
    scene.source = mesh->format;
    scene.world.addTriangles(mesh->triangles);
    if (scene.world.triangles().empty()) return Result<Scene>::failure(name_or_path + ": no usable triangle");
    scene.ground_z_m = scene.world.aabb().min_enu_m.z();
    scene.world.addGroundPlane(scene.ground_z_m, options.ground_margin_m);
    const Aabb& b = scene.world.infrastructureAabb();
    scene.home_enu_m = Vec3(b.min_enu_m.x() - 8.0, b.centre_enu_m().y(), scene.ground_z_m);
  }
  scene.world.build();
  return Result<Scene>::success(std::move(scene));
}

}  // namespace gatsbi::sitl
