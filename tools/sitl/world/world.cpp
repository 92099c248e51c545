#include "tools/sitl/world/world.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>

namespace gatsbi::sitl {
namespace {
constexpr std::uint32_t kLeafTriangles = 4;
constexpr int kSahBins = 16;
constexpr int kMaxDepth = 60;   // the traversal stack below holds kMaxDepth + a few
constexpr int kStackDepth = 64;
constexpr double kMinArea_m2 = 1e-12;
constexpr double kMaxPieceEdge_m = 1e9;  // measured: splitting long triangles made rays slower
// Triangles whose box spans more than this fraction of the world's box diagonal (the ground
// plane) stay out of the BVH: they would widen every node they land in. Each ray tests them first,
// which also gives the BVH walk a near bound to cull with.
constexpr double kBigTriangleFraction = 0.3;
constexpr std::size_t kMaxPieces = 20'000'000;

double surfaceArea(const Aabb& b) {
  if (b.empty()) return 0;
  const Vec3 s = b.size_m();
  return 2.0 * (s.x() * s.y() + s.y() * s.z() + s.z() * s.x());
}

void putLe32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putFloat(std::vector<std::uint8_t>& out, double v) {
  const float f = static_cast<float>(v);
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  putLe32(out, u);
}
}  // namespace

const char* toString(SurfaceTag tag) {
  switch (tag) {
    case SurfaceTag::kNone: return "none";
    case SurfaceTag::kInfrastructure: return "infrastructure";
    case SurfaceTag::kObstacle: return "obstacle";
  }
  return "?";
}

Vec3 Triangle::normal() const {
  const Vec3 n = (b_enu_m - a_enu_m).cross(c_enu_m - a_enu_m);
  const double len = n.norm();
  return len > 0 ? Vec3(n / len) : Vec3::Zero();
}

double Triangle::area_m2() const { return 0.5 * (b_enu_m - a_enu_m).cross(c_enu_m - a_enu_m).norm(); }

void World::addTriangle(const Triangle& t) {
  if (!t.a_enu_m.allFinite() || !t.b_enu_m.allFinite() || !t.c_enu_m.allFinite() || !(t.area_m2() > kMinArea_m2)) {
    ++dropped_;
    return;
  }
  triangles_.push_back(t);
  aabb_.extend(t.a_enu_m);
  aabb_.extend(t.b_enu_m);
  aabb_.extend(t.c_enu_m);
  if (t.tag == SurfaceTag::kInfrastructure) {
    infra_aabb_.extend(t.a_enu_m);
    infra_aabb_.extend(t.b_enu_m);
    infra_aabb_.extend(t.c_enu_m);
  }
  built_ = false;
}

void World::addTriangles(std::span<const Triangle> ts) {
  triangles_.reserve(triangles_.size() + ts.size());
  for (const Triangle& t : ts) addTriangle(t);
}

void World::addGroundPlane(double ground_z_m, double margin_m) {
  Aabb b = aabb_;
  if (b.empty()) b.extend(Vec3(0, 0, ground_z_m));
  const double x0 = b.min_enu_m.x() - margin_m, x1 = b.max_enu_m.x() + margin_m;
  const double y0 = b.min_enu_m.y() - margin_m, y1 = b.max_enu_m.y() + margin_m;
  const Vec3 p00(x0, y0, ground_z_m), p10(x1, y0, ground_z_m), p11(x1, y1, ground_z_m), p01(x0, y1, ground_z_m);
  addTriangle({p00, p10, p11, SurfaceTag::kObstacle});
  addTriangle({p00, p11, p01, SurfaceTag::kObstacle});
}

std::size_t World::countTagged(SurfaceTag tag) const {
  return static_cast<std::size_t>(
      std::count_if(triangles_.begin(), triangles_.end(), [tag](const Triangle& t) { return t.tag == tag; }));
}

void World::build() {
  nodes_.clear();
  prepared_.clear();
  prepared_index_.clear();
  // Long triangles (a 50 m deck, the ground plane) have boxes that overlap everything and defeat
  // the BVH: the BVH holds pieces no longer than kMaxPieceEdge_m, each naming its triangle.
  struct Piece {
    Vec3 a, b, c;
    std::uint32_t parent;
  };
  std::vector<Piece> pieces;
  pieces.reserve(triangles_.size());
  std::vector<Piece> work;
  for (std::uint32_t i = 0; i < triangles_.size(); ++i) {
    const Triangle& t = triangles_[i];
    work.push_back({t.a_enu_m, t.b_enu_m, t.c_enu_m, i});
    while (!work.empty()) {
      Piece q = work.back();
      work.pop_back();
      const double ab = (q.b - q.a).squaredNorm(), bc = (q.c - q.b).squaredNorm(), ca = (q.a - q.c).squaredNorm();
      const double longest = std::max({ab, bc, ca});
      if (longest <= kMaxPieceEdge_m * kMaxPieceEdge_m || pieces.size() + work.size() >= kMaxPieces) {
        pieces.push_back(q);
        continue;
      }
      // Split the longest edge at its midpoint; both halves keep the winding.
      if (longest == ab) {
        const Vec3 m = 0.5 * (q.a + q.b);
        work.push_back({q.a, m, q.c, q.parent});
        work.push_back({m, q.b, q.c, q.parent});
      } else if (longest == bc) {
        const Vec3 m = 0.5 * (q.b + q.c);
        work.push_back({q.a, q.b, m, q.parent});
        work.push_back({q.a, m, q.c, q.parent});
      } else {
        const Vec3 m = 0.5 * (q.c + q.a);
        work.push_back({q.a, q.b, m, q.parent});
        work.push_back({m, q.b, q.c, q.parent});
      }
    }
  }
  std::vector<Piece> big;
  const double diagonal = aabb_.size_m().norm();
  std::erase_if(pieces, [&](const Piece& q) {
    Aabb b;
    b.extend(q.a);
    b.extend(q.b);
    b.extend(q.c);
    if (b.size_m().norm() <= kBigTriangleFraction * diagonal) return false;
    big.push_back(q);
    return true;
  });
  const auto n = static_cast<std::uint32_t>(pieces.size());
  std::vector<std::uint32_t> order(n);
  std::vector<Aabb> boxes(n);
  std::vector<Vec3> centres(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    order[i] = i;
    boxes[i].extend(pieces[i].a);
    boxes[i].extend(pieces[i].b);
    boxes[i].extend(pieces[i].c);
    centres[i] = boxes[i].centre_enu_m();
  }
  nodes_.reserve(n > 0 ? 2 * n : 1);
  if (n == 0) {
    Node empty{};
    for (int a = 0; a < 3; ++a) {
      empty.lo[a] = 1.0f;
      empty.hi[a] = -1.0f;
    }
    nodes_.push_back(empty);
  } else {
    buildNode(order, boxes, centres, 0, n, 0);
  }
  bvh_count_ = n;
  normals_.resize(triangles_.size());
  for (std::size_t i = 0; i < triangles_.size(); ++i) normals_[i] = triangles_[i].normal();
  for (const Piece& q : big) pieces.push_back(q);
  const auto total = static_cast<std::uint32_t>(pieces.size());
  prepared_.resize(total);
  prepared_index_.resize(total);
  for (std::uint32_t s = 0; s < total; ++s) {
    const Piece& t = s < n ? pieces[order[s]] : pieces[s];
    prepared_index_[s] = t.parent;
    Prepared& p = prepared_[s];
    for (int a = 0; a < 3; ++a) {
      p.v0[a] = t.a[a];
      p.e1[a] = t.b[a] - t.a[a];
      p.e2[a] = t.c[a] - t.a[a];
    }
  }
  built_ = true;
}

std::uint32_t World::buildNode(std::vector<std::uint32_t>& order, std::vector<Aabb>& boxes, std::vector<Vec3>& centres,
                               std::uint32_t begin, std::uint32_t end, int depth) {
  const auto index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back(Node{});
  Aabb bounds, centre_bounds;
  for (std::uint32_t i = begin; i < end; ++i) {
    bounds.extend(boxes[order[i]]);
    centre_bounds.extend(centres[order[i]]);
  }
  auto setBox = [&](Node& node) {
    for (int a = 0; a < 3; ++a) {
      // Round outwards so float boxes never cut off a double triangle.
      node.lo[a] = std::nextafter(static_cast<float>(bounds.min_enu_m[a]), -INFINITY);
      node.hi[a] = std::nextafter(static_cast<float>(bounds.max_enu_m[a]), INFINITY);
    }
  };
  setBox(nodes_[index]);
  const std::uint32_t count = end - begin;
  auto makeLeaf = [&]() {
    nodes_[index].first = begin;
    nodes_[index].count = static_cast<std::uint16_t>(count);
    return index;
  };
  if (count <= kLeafTriangles || depth >= kMaxDepth) {
    if (count <= 0xFFFF) return makeLeaf();
  }
  // Binned SAH over the widest centre axis.
  const Vec3 extent = centre_bounds.size_m();
  int axis = 0;
  if (extent.y() > extent[axis]) axis = 1;
  if (extent.z() > extent[axis]) axis = 2;
  std::uint32_t mid = begin;
  if (extent[axis] <= 0) {
    mid = begin + count / 2;  // all centres coincide: split the list in half
  } else {
    std::array<Aabb, kSahBins> bin_box;
    std::array<std::uint32_t, kSahBins> bin_count{};
    const double lo = centre_bounds.min_enu_m[axis];
    const double scale = kSahBins / extent[axis];
    auto binOf = [&](std::uint32_t tri) {
      int b = static_cast<int>((centres[tri][axis] - lo) * scale);
      return std::clamp(b, 0, kSahBins - 1);
    };
    for (std::uint32_t i = begin; i < end; ++i) {
      const int b = binOf(order[i]);
      ++bin_count[b];
      bin_box[b].extend(boxes[order[i]]);
    }
    std::array<double, kSahBins> right_cost{};
    Aabb acc;
    std::uint32_t acc_n = 0;
    for (int b = kSahBins - 1; b > 0; --b) {
      acc.extend(bin_box[b]);
      acc_n += bin_count[b];
      right_cost[b] = surfaceArea(acc) * acc_n;
    }
    double best = 1e300;
    int best_split = -1;
    acc = Aabb{};
    acc_n = 0;
    for (int b = 0; b < kSahBins - 1; ++b) {
      acc.extend(bin_box[b]);
      acc_n += bin_count[b];
      if (acc_n == 0 || acc_n == count) continue;
      const double cost = surfaceArea(acc) * acc_n + right_cost[b + 1];
      if (cost < best) {
        best = cost;
        best_split = b;
      }
    }
    const double leaf_cost = surfaceArea(bounds) * count;
    if (best_split < 0 || (best >= leaf_cost && count <= kLeafTriangles * 4)) {
      if (best_split < 0) {
        mid = begin + count / 2;
        std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                         [&](std::uint32_t a, std::uint32_t b) { return centres[a][axis] < centres[b][axis]; });
      } else {
        return makeLeaf();
      }
    } else {
      auto it = std::partition(order.begin() + begin, order.begin() + end,
                               [&](std::uint32_t tri) { return binOf(tri) <= best_split; });
      mid = static_cast<std::uint32_t>(it - order.begin());
    }
  }
  if (mid == begin || mid == end) mid = begin + count / 2;
  nodes_[index].axis = static_cast<std::uint16_t>(axis);
  buildNode(order, boxes, centres, begin, mid, depth + 1);
  const std::uint32_t right = buildNode(order, boxes, centres, mid, end, depth + 1);
  nodes_[index].first = right;
  nodes_[index].count = 0;
  return index;
}

template <bool kAnyHit>
bool World::traverse(const Vec3& o, const Vec3& d, double t_min, double& t_best, std::uint32_t& tri_best) const {
  if (prepared_.empty()) return false;
  double inv[3];
  for (int a = 0; a < 3; ++a) inv[a] = 1.0 / d[a];  // ±inf for an axis-parallel ray: slabs still work
  // Sign from the sign bit, as 1/d has it: a −0 component gives −inf and must count as negative.
  const bool neg[3] = {std::signbit(d[0]), std::signbit(d[1]), std::signbit(d[2])};
  // Entry distance of the ray into a node's box, or +inf when it misses within (t_min, t_best].
  auto enter = [&](const Node& node) {
    double t0 = t_min, t1 = t_best;
    for (int a = 0; a < 3; ++a) {
      const double lo = (static_cast<double>(neg[a] ? node.hi[a] : node.lo[a]) - o[a]) * inv[a];
      const double hi = (static_cast<double>(neg[a] ? node.lo[a] : node.hi[a]) - o[a]) * inv[a];
      // NaN (0 × inf) happens only when the origin lies on a slab plane of a parallel ray: keep it.
      if (lo > t0) t0 = lo;
      if (hi < t1) t1 = hi;
    }
    return t0 <= t1 ? t0 : INFINITY;
  };
  struct Entry {
    std::uint32_t node;
    double t;
  };
  Entry stack[kStackDepth];
  int sp = 0;
  bool found = false;
  // Möller–Trumbore, two-sided; true when prepared_[s] is hit nearer than the best so far.
  auto test = [&](std::uint32_t s) {
    const Prepared& p = prepared_[s];
    const double px = d[1] * p.e2[2] - d[2] * p.e2[1];
    const double py = d[2] * p.e2[0] - d[0] * p.e2[2];
    const double pz = d[0] * p.e2[1] - d[1] * p.e2[0];
    const double det = p.e1[0] * px + p.e1[1] * py + p.e1[2] * pz;
    if (det == 0.0) return false;
    const double inv_det = 1.0 / det;
    const double tx = o[0] - p.v0[0], ty = o[1] - p.v0[1], tz = o[2] - p.v0[2];
    const double u = (tx * px + ty * py + tz * pz) * inv_det;
    if (u < 0.0 || u > 1.0) return false;
    const double qx = ty * p.e1[2] - tz * p.e1[1];
    const double qy = tz * p.e1[0] - tx * p.e1[2];
    const double qz = tx * p.e1[1] - ty * p.e1[0];
    const double v = (d[0] * qx + d[1] * qy + d[2] * qz) * inv_det;
    if (v < 0.0 || u + v > 1.0) return false;
    const double t = (p.e2[0] * qx + p.e2[1] * qy + p.e2[2] * qz) * inv_det;
    if (!(t > t_min && t <= t_best)) return false;
    t_best = t;
    tri_best = s;
    found = true;
    return true;
  };
  for (auto s = static_cast<std::uint32_t>(bvh_count_); s < prepared_.size(); ++s)
    if (test(s) && kAnyHit) return true;
  if (bvh_count_ == 0 || enter(nodes_[0]) == INFINITY) return found;
  std::uint32_t node_index = 0;
  for (;;) {
    const Node& node = nodes_[node_index];
    if (node.count > 0) {
      for (std::uint32_t s = node.first; s < node.first + node.count; ++s)
        if (test(s) && kAnyHit) return true;
    } else {
      // Test both children here; go to the nearer, keep the farther with its entry distance.
      const std::uint32_t left = node_index + 1, right = node.first;
      const double tl = enter(nodes_[left]), tr = enter(nodes_[right]);
      if (tl != INFINITY && tr != INFINITY) {
        const bool left_first = tl <= tr;
        if (sp < kStackDepth) stack[sp++] = {left_first ? right : left, left_first ? tr : tl};
        node_index = left_first ? left : right;
        continue;
      }
      if (tl != INFINITY) {
        node_index = left;
        continue;
      }
      if (tr != INFINITY) {
        node_index = right;
        continue;
      }
    }
    // Pop the next node that can still hold something nearer than the best hit.
    bool next = false;
    while (sp > 0) {
      const Entry e = stack[--sp];
      if (e.t <= t_best) {
        node_index = e.node;
        next = true;
        break;
      }
    }
    if (!next) break;
  }
  return found;
}

namespace {
// Squared distance from p to the triangle (a, a + e1, a + e2): the closest point by the Voronoi
// regions of its vertices, edges and face (Ericson, Real-Time Collision Detection, 5.1.5).
double pointTriangleDistance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (ap - ab * (d1 / (d1 - d3))).squaredNorm();
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (ap - ac * (d2 / (d2 - d6))).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (bp - (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))).squaredNorm();
  const double denom = 1.0 / (va + vb + vc);
  return (ap - ab * (vb * denom) - ac * (vc * denom)).squaredNorm();
}
}  // namespace

double World::distanceToSurface(const Vec3& p, double max_m, SurfaceTag* tag) const {
  double best2 = max_m * max_m;
  std::uint32_t best_slot = 0;
  bool found = false;
  const auto test = [&](std::uint32_t s) {
    const Prepared& q = prepared_[s];
    const Vec3 a(q.v0[0], q.v0[1], q.v0[2]);
    const double d2 = pointTriangleDistance2(p, a, a + Vec3(q.e1[0], q.e1[1], q.e1[2]), a + Vec3(q.e2[0], q.e2[1], q.e2[2]));
    if (d2 < best2) best2 = d2, best_slot = s, found = true;
  };
  const auto box2 = [&](const Node& n) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double lo = n.lo[a], hi = n.hi[a];
      const double g = p[a] < lo ? lo - p[a] : (p[a] > hi ? p[a] - hi : 0.0);
      d2 += g * g;
    }
    return d2;
  };
  for (auto s = static_cast<std::uint32_t>(bvh_count_); s < prepared_.size(); ++s) test(s);
  if (bvh_count_ > 0 && box2(nodes_[0]) < best2) {
    std::uint32_t stack[2 * kStackDepth];  // depth-first, both children pushed: depth + 1 at most
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
      const Node& n = nodes_[stack[--sp]];
      if (box2(n) >= best2) continue;
      if (n.count > 0) {
        for (std::uint32_t s = n.first; s < n.first + n.count; ++s) test(s);
        continue;
      }
      const std::uint32_t index = static_cast<std::uint32_t>(&n - nodes_.data());
      if (sp + 2 <= 2 * kStackDepth) {
        stack[sp++] = n.first;
        stack[sp++] = index + 1;
      }
    }
  }
  if (tag != nullptr) *tag = found ? triangles_[prepared_index_[best_slot]].tag : SurfaceTag::kNone;
  return std::sqrt(best2);
}

RayHit World::raycast(const Vec3& origin_enu_m, const Vec3& dir_unit, double max_m, double min_m) const {
  RayHit hit;
  double t = max_m;
  std::uint32_t slot = 0;
  if (!traverse<false>(origin_enu_m, dir_unit, min_m, t, slot)) return hit;
  hit.hit = true;
  hit.distance_m = t;
  hit.triangle = prepared_index_[slot];
  hit.tag = triangles_[hit.triangle].tag;
  hit.point_enu_m = origin_enu_m + t * dir_unit;
  Vec3 n = normals_[hit.triangle];
  if (n.dot(dir_unit) > 0) n = -n;
  hit.normal_enu = n;
  return hit;
}

bool World::segmentBlocked(const Vec3& a_enu_m, const Vec3& b_enu_m) const {
  const Vec3 d = b_enu_m - a_enu_m;
  const double len = d.norm();
  if (len <= 0) return false;
  double t = len * (1.0 - 1e-9);
  std::uint32_t slot = 0;
  return traverse<true>(a_enu_m, d / len, 1e-9 * len, t, slot);
}

std::vector<std::uint8_t> binaryStl(std::span<const Triangle> triangles, const std::string& header) {
  std::vector<std::uint8_t> out(80, 0);
  std::memcpy(out.data(), header.data(), std::min<std::size_t>(header.size(), 79));
  putLe32(out, static_cast<std::uint32_t>(triangles.size()));
  out.reserve(84 + 50 * triangles.size());
  for (const Triangle& t : triangles) {
    const Vec3 n = t.normal();
    for (int a = 0; a < 3; ++a) putFloat(out, n[a]);
    for (const Vec3* v : {&t.a_enu_m, &t.b_enu_m, &t.c_enu_m})
      for (int a = 0; a < 3; ++a) putFloat(out, (*v)[a]);
    out.push_back(0);
    out.push_back(0);
  }
  return out;
}

std::vector<std::uint8_t> World::infrastructureStl() const {
  std::vector<Triangle> infra;
  for (const Triangle& t : triangles_)
    if (t.tag == SurfaceTag::kInfrastructure) infra.push_back(t);
  return binaryStl(infra, "gatsbi-sitl scene_infrastructure ENU metres");
}

Result<bool> World::writeInfrastructureStl(const std::string& path) const {
  const std::vector<std::uint8_t> bytes = infrastructureStl();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Result<bool>::failure("cannot open " + path + " for writing");
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) return Result<bool>::failure("write failed: " + path);
  return Result<bool>::success(true);
}

}  // namespace gatsbi::sitl
