// The planner's queries. All are read-only walks with bounded work (kMaxQueryVoxels) and no heap
// use beyond the caller's output vector.
#include <algorithm>
#include <cmath>

#include "core/map/semantic_map.hpp"

namespace gatsbi::map {
namespace {

constexpr double kMaxDistanceSearchM = 50.0;
constexpr double kMaxClearanceM = 20.0;

// Distance² from p to the box [lo, lo + size) (all in voxel units).
double boxDistance2(const double p[3], const std::int64_t lo[3], std::int64_t size) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double l = static_cast<double>(lo[a]), h = static_cast<double>(lo[a] + size);
    const double d = p[a] < l ? l - p[a] : (p[a] > h ? p[a] - h : 0.0);
    d2 += d * d;
  }
  return d2;
}

void childLo(const std::int64_t lo[3], std::int64_t half, unsigned c, std::int64_t out[3]) {
  out[0] = lo[0] + ((c & 1) ? half : 0);
  out[1] = lo[1] + ((c & 2) ? half : 0);
  out[2] = lo[2] + ((c & 4) ? half : 0);
}

}  // namespace

namespace {

// Down the key's path from `node` at `depth` to the node that holds it (a leaf, or a pruned block),
// or nullptr where the path ends (unknown); depth is left at that node's. visit(node, depth) sees
// each node on the way above the finest level.
template <class Visit>
const SemanticNode* descend(const SemanticNode* node, unsigned& depth, const octomap::OcTreeKey& key, Visit&& visit) {
  for (; depth < kTreeDepth; ++depth) {
    visit(node, depth);
    if (!node->hasAnyChild()) break;
    const SemanticNode* c = node->child(octomap::computeChildIdx(key, static_cast<int>(kTreeDepth - 1 - depth)));
    if (c == nullptr) return nullptr;
    node = c;
  }
  return node;
}

}  // namespace

const SemanticNode* SemanticMap::findLeaf(const octomap::OcTreeKey& key, unsigned* depth_out) const {
  const SemanticNode* node = tree_.rootNode();
  if (node == nullptr) return nullptr;
  unsigned depth = 0;
  node = descend(node, depth, key, [](const SemanticNode*, unsigned) {});
  if (node != nullptr && depth_out != nullptr) *depth_out = depth;
  return node;
}

const SemanticNode* SemanticMap::LeafFinger::find(const octomap::OcTreeKey& key) {
  const SemanticNode* node = map_.tree_.rootNode();
  unsigned depth = 0;
  if (node_ != nullptr) {
    const unsigned shift = kTreeDepth - depth_;  // the bits below depth_'s cube
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside = inside && ((key[a] ^ key_[a]) >> shift) == 0;
    if (inside) {
      node = node_;
      depth = depth_;
    }
  }
  if (node == nullptr) return nullptr;
  node_ = nullptr;
  return descend(node, depth, key, [&](const SemanticNode* n, unsigned d) {
    if (d > kFingerDepth) return;
    node_ = n;
    depth_ = d;
    key_ = key;
  });
}

Label SemanticMap::label(VoxelIndex v) const {
  if (!indexInMap(v)) return Label::kUnknown;
  return classify(findLeaf(keyOf(v), nullptr));
}

void SemanticMap::labelRun(VoxelIndex start, std::int32_t n, Label* out) const {
  LeafFinger finger(*this);
  for (std::int32_t i = 0; i < n; ++i) {
    const VoxelIndex v{start.i + i, start.j, start.k};
    out[i] = indexInMap(v) ? classify(finger.find(keyOf(v))) : Label::kUnknown;
  }
}

Label SemanticMap::labelAt(const Eigen::Vector3d& p_enu_m) const {
  const auto v = indexAt(p_enu_m);
  return v ? label(*v) : Label::kUnknown;
}

std::optional<float> SemanticMap::logOdds(VoxelIndex v) const {
  if (!indexInMap(v)) return std::nullopt;
  const SemanticNode* n = findLeaf(keyOf(v), nullptr);
  if (n == nullptr) return std::nullopt;
  return n->getLogOdds();
}

bool SemanticMap::isKnownFree(const Eigen::Vector3d& p, double clearance_m, double reach_clearance_m) const {
  if (!p.allFinite() || !(clearance_m >= 0.0)) return false;
  const double c = std::min(clearance_m, kMaxClearanceM);
  const auto lo = indexAt(p - Eigen::Vector3d::Constant(c));
  const auto hi = indexAt(p + Eigen::Vector3d::Constant(c));
  if (!lo || !hi) return false;
  const std::int64_t n = static_cast<std::int64_t>(hi->i - lo->i + 1) * (hi->j - lo->j + 1) * (hi->k - lo->k + 1);
  if (n > static_cast<std::int64_t>(kMaxQueryVoxels)) return false;
  LeafFinger finger(*this);
  if (!forEachVoxelInBall(p, c, res_m_, [&](VoxelIndex v) { return classify(finger.find(keyOf(v))) == Label::kFree; })) {
    return false;
  }
  if (surface_band16_ == 0) return true;
  // Every voxel meeting the ball is free: is one meeting the reach ball entered by a surface from
  // an occupied face neighbour? Those neighbours lie within reach + r of p, outside that ball.
  const double reach = reach_clearance_m >= 0.0 ? std::min(reach_clearance_m, c) : c;
  const double c2 = reach * reach;
  const auto meetsBall = [&](VoxelIndex v) { return boxDistanceSq(p, v, res_m_) <= c2; };
  return forEachVoxelInBall(p, reach + res_m_, res_m_, [&](VoxelIndex n) {
    if (meetsBall(n)) return true;  // free, checked above (the reach ball is inside the first)
    const SemanticNode* leaf = finger.find(keyOf(n));
    if (leaf == nullptr || !(leaf->getLogOdds() >= occ_log_)) return true;
    const std::uint8_t faces = leaf->surfaceFaces();
    for (int f = 0; f < 6; ++f) {
      if ((faces & (1u << f)) && meetsBall(neighbour(n, f))) return false;
    }
    return true;
  });
}

std::uint8_t SemanticMap::surfaceFaces(VoxelIndex v) const {
  if (surface_band16_ == 0 || !indexInMap(v)) return 0;  // off: no lookup per occupied voxel
  const SemanticNode* n = findLeaf(keyOf(v), nullptr);
  return n != nullptr && n->getLogOdds() >= occ_log_ ? n->surfaceFaces() : 0;
}

bool SemanticMap::lineOfSight(const Eigen::Vector3d& a, const Eigen::Vector3d& b, std::optional<VoxelIndex> ignore) const {
  if (!a.allFinite() || !b.allFinite()) return false;
  const auto va = indexAt(a), vb = indexAt(b);
  if (!va || !vb) return false;
  std::int32_t cur[3] = {va->i, va->j, va->k};
  const std::int32_t end[3] = {vb->i, vb->j, vb->k};
  double dir[3] = {b.x() - a.x(), b.y() - a.y(), b.z() - a.z()};
  const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  double tmax[3], tdelta[3];
  std::int32_t rem[3], step[3];
  std::int64_t n = 0;
  for (int ax = 0; ax < 3; ++ax) {
    const std::int32_t diff = end[ax] - cur[ax];
    rem[ax] = std::abs(diff);
    step[ax] = diff > 0 ? 1 : -1;
    n += rem[ax];
    const double d = len > 0 ? dir[ax] / len : 0.0;
    if (rem[ax] == 0) {
      tmax[ax] = tdelta[ax] = std::numeric_limits<double>::infinity();
    } else if (d == 0.0) {
      tmax[ax] = 0.0;
      tdelta[ax] = std::numeric_limits<double>::infinity();
    } else {
      tmax[ax] = ((cur[ax] + (diff > 0 ? 1 : 0)) * res_m_ - a[ax]) / d;
      tdelta[ax] = res_m_ / std::fabs(d);
    }
  }
  if (n > static_cast<std::int64_t>(kMaxQueryVoxels)) return false;
  for (;;) {
    const VoxelIndex v{cur[0], cur[1], cur[2]};
    if (!(ignore && *ignore == v) && classify(findLeaf(keyOf(v), nullptr)) != Label::kFree) return false;
    if (n-- == 0) break;
    const int ax = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
    cur[ax] += step[ax];
    tmax[ax] = (--rem[ax] == 0) ? std::numeric_limits<double>::infinity() : tmax[ax] + tdelta[ax];
  }
  return true;
}

double SemanticMap::distanceToNearestOccupied(const Eigen::Vector3d& p, double max_radius_m) const {
  if (!p.allFinite() || !(max_radius_m >= 0.0) || tree_.rootNode() == nullptr) return kNoObstacle;
  const double radius_vox = std::min(max_radius_m, kMaxDistanceSearchM) * inv_res_;
  const double pk[3] = {p.x() * inv_res_ + kKeyOffset, p.y() * inv_res_ + kKeyOffset, p.z() * inv_res_ + kKeyOffset};
  double best2 = radius_vox * radius_vox;
  bool found = false;
  std::size_t visited = 0;
  // Branch and bound: inner nodes hold the maximum of their children, so a subtree whose node is
  // below the occupancy threshold holds nothing occupied.
  struct Walker {
    const SemanticMap& map;
    const double* pk;
    double& best2;
    bool& found;
    std::size_t& visited;
    void walk(const SemanticNode* node, unsigned depth, const std::int64_t lo[3]) {
      if (++visited > kMaxQueryVoxels) return;
      const std::int64_t size = std::int64_t{1} << (kTreeDepth - depth);
      const double d2 = boxDistance2(pk, lo, size);
      if (d2 > best2 || (found && d2 >= best2)) return;
      if (!(node->getLogOdds() >= map.occ_log_)) return;
      if (!node->hasAnyChild()) {
        best2 = d2;
        found = true;
        return;
      }
      // Visit the child holding p first: it gives a tight bound early.
      const std::int64_t half = size / 2;
      unsigned first = 0;
      for (int a = 0; a < 3; ++a) {
        if (pk[a] >= static_cast<double>(lo[a] + half)) first |= 1u << a;
      }
      for (unsigned t = 0; t < 8; ++t) {
        const unsigned c = t ^ first;
        if (const SemanticNode* ch = node->child(c)) {
          std::int64_t clo[3];
          childLo(lo, half, c, clo);
          walk(ch, depth + 1, clo);
        }
      }
    }
  };
  const std::int64_t lo[3] = {0, 0, 0};
  Walker{*this, pk, best2, found, visited}.walk(tree_.rootNode(), 0, lo);
  return found ? std::sqrt(best2) * res_m_ : kNoObstacle;
}

std::size_t SemanticMap::infrastructureVoxels(const InfraQuery& q, std::vector<InfraVoxel>& out) const {
  if (tree_.rootNode() == nullptr || q.max_voxels == 0) return 0;
  std::int64_t rlo[3] = {0, 0, 0}, rhi[3] = {65535, 65535, 65535};  // inclusive, key units
  if (q.region_enu_m) {
    if (!q.region_enu_m->valid()) return 0;
    for (int a = 0; a < 3; ++a) {
      rlo[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(q.region_enu_m->min_m[a] * inv_res_)) + kKeyOffset, 0, 65535);
      rhi[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(q.region_enu_m->max_m[a] * inv_res_)) + kKeyOffset, 0, 65535);
    }
  }
  const std::size_t start = out.size();
  std::size_t work = 0;
  auto exposed = [&](VoxelIndex v) {
    std::uint8_t mask = 0;
    for (int f = 0; f < 6; ++f) {
      const VoxelIndex nb = neighbour(v, f);
      const Label l = indexInMap(nb) ? classify(findLeaf(keyOf(nb), nullptr)) : Label::kUnknown;
      const bool ok = q.exposure == FaceExposure::kNeighbourKnownFree ? l == Label::kFree : (l == Label::kFree || l == Label::kUnknown);
      if (ok) mask |= static_cast<std::uint8_t>(1u << f);
    }
    return mask;
  };
  struct Walker {
    const SemanticMap& map;
    const InfraQuery& q;
    const std::int64_t* rlo;
    const std::int64_t* rhi;
    std::vector<InfraVoxel>& out;
    std::size_t start;
    std::size_t& work;
    decltype(exposed)& exposedOf;
    bool full() const { return out.size() - start >= q.max_voxels || work > kMaxQueryVoxels; }
    void walk(const SemanticNode* node, unsigned depth, const std::int64_t lo[3]) {
      if (full()) return;
      const std::int64_t size = std::int64_t{1} << (kTreeDepth - depth);
      for (int a = 0; a < 3; ++a) {
        if (lo[a] > rhi[a] || lo[a] + size - 1 < rlo[a]) return;
      }
      if (!(node->getLogOdds() >= map.occ_log_) || !node->isInfrastructure()) return;  // inner: max / OR of children
      if (node->hasAnyChild()) {
        const std::int64_t half = size / 2;
        for (unsigned c = 0; c < 8; ++c) {
          if (const SemanticNode* ch = node->child(c)) {
            std::int64_t clo[3];
            childLo(lo, half, c, clo);
            walk(ch, depth + 1, clo);
          }
        }
        return;
      }
      const std::uint8_t inspected = node->semantic() & SemanticNode::kFaceMask;
      if (q.uninspected_only && inspected != 0) return;
      if (!q.include_coarse && (node->flags() & SemanticNode::kCoarseFlag)) return;
      std::int64_t a0[3], a1[3];
      for (int a = 0; a < 3; ++a) {
        a0[a] = std::max(lo[a], rlo[a]);
        a1[a] = std::min(lo[a] + size - 1, rhi[a]);
      }
      for (std::int64_t z = a0[2]; z <= a1[2]; ++z) {
        for (std::int64_t y = a0[1]; y <= a1[1]; ++y) {
          for (std::int64_t x = a0[0]; x <= a1[0]; ++x) {
            if (full()) return;
            ++work;
            const VoxelIndex v{static_cast<std::int32_t>(x - kKeyOffset), static_cast<std::int32_t>(y - kKeyOffset),
                               static_cast<std::int32_t>(z - kKeyOffset)};
            const std::uint8_t ex = exposedOf(v);
            if (q.require_exposed && ex == 0) continue;
            try {
              out.push_back(InfraVoxel{v, ex, inspected});
            } catch (...) {  // the caller's vector could not grow: stop here, as when full
              work = kMaxQueryVoxels + 1;
              return;
            }
          }
        }
      }
    }
  };
  const std::int64_t lo[3] = {0, 0, 0};
  Walker{*this, q, rlo, rhi, out, start, work, exposed}.walk(tree_.rootNode(), 0, lo);
  return out.size() - start;
}

RegionStatus SemanticMap::extractRegion(const AabbEnu& box, std::size_t max_boxes, std::vector<RegionBox>& out) const {
  if (!box.valid()) return RegionStatus::kBadRegion;
  // Query box in voxel-key units, [lo, hi) continuous.
  double qlo[3], qhi[3];
  for (int a = 0; a < 3; ++a) {
    qlo[a] = std::clamp(box.min_m[a] * inv_res_ + kKeyOffset, 0.0, 65536.0);
    qhi[a] = std::clamp(box.max_m[a] * inv_res_ + kKeyOffset, 0.0, 65536.0);
    if (qhi[a] <= qlo[a]) return RegionStatus::kBadRegion;
  }
  const std::size_t start = out.size();
  bool truncated = false;
  auto emit = [&](const std::int64_t lo[3], std::int64_t size, bool unknown) {
    if (out.size() - start >= max_boxes) {
      truncated = true;
      return;
    }
    RegionBox r;
    for (int a = 0; a < 3; ++a) {
      const double l = std::max(qlo[a], static_cast<double>(lo[a]));
      const double h = std::min(qhi[a], static_cast<double>(lo[a] + size));
      r.min_m[a] = (l - kKeyOffset) * res_m_;
      r.max_m[a] = (h - kKeyOffset) * res_m_;
    }
    r.unknown = unknown;
    try {
      out.push_back(r);
    } catch (...) {  // the caller's vector could not grow
      truncated = true;
    }
  };
  struct Walker {
    const SemanticMap& map;
    const double* qlo;
    const double* qhi;
    decltype(emit)& emitBox;
    bool& truncated;
    void walk(const SemanticNode* node, unsigned depth, const std::int64_t lo[3]) {
      if (truncated) return;
      const std::int64_t size = std::int64_t{1} << (kTreeDepth - depth);
      for (int a = 0; a < 3; ++a) {
        if (static_cast<double>(lo[a]) >= qhi[a] || static_cast<double>(lo[a] + size) <= qlo[a]) return;
      }
      if (node == nullptr) {
        emitBox(lo, size, true);
        return;
      }
      if (!node->hasAnyChild()) {
        if (node->getLogOdds() >= map.occ_log_) emitBox(lo, size, false);
        return;
      }
      const std::int64_t half = size / 2;
      for (unsigned c = 0; c < 8; ++c) {
        std::int64_t clo[3];
        childLo(lo, half, c, clo);
        walk(node->child(c), depth + 1, clo);
      }
    }
  };
  const std::int64_t lo[3] = {0, 0, 0};
  Walker{*this, qlo, qhi, emit, truncated}.walk(tree_.rootNode(), 0, lo);
  return truncated ? RegionStatus::kTruncated : RegionStatus::kComplete;
}

}  // namespace gatsbi::map
