// Staying inside the share. Near the cap, in this order until the tree is below the low-water mark:
//  1. prune (merge equal siblings) everywhere;
//  2. drop what lies outside the mission volume, and stop inserting there;
//  3. coarsen blocks far from the vehicle (2, 4, ... 64 voxels a side): occupied anywhere in the
//     block -> one occupied leaf (maximum log-odds, conservative for collision); fully known and
//     free -> one free leaf; partly unknown and otherwise free -> dropped (unknown is not free);
//  4. drop known space beyond 8, 4, 2, 1 times keep_radius_m;
//  5. otherwise the map is saturated: updates of existing voxels go on, new nodes are refused.
// Everything dropped is counted in MapCounters.
#include <algorithm>
#include <cmath>

#include "core/map/semantic_map.hpp"

namespace gatsbi::map {
namespace {

std::uint64_t blockVoxels(unsigned depth) { return 1ull << (3u * (kTreeDepth - depth)); }

void childLo(const std::int64_t lo[3], std::int64_t half, unsigned c, std::int64_t out[3]) {
  out[0] = lo[0] + ((c & 1) ? half : 0);
  out[1] = lo[1] + ((c & 2) ? half : 0);
  out[2] = lo[2] + ((c & 4) ? half : 0);
}

struct Summary {
  float max_log = -std::numeric_limits<float>::infinity();
  std::uint8_t occupied_semantic = 0;
  std::uint64_t known_voxels = 0;
};

void summarize(const SemanticNode* node, unsigned depth, float occ_log, Summary& s) {
  if (!node->hasAnyChild()) {
    s.max_log = std::max(s.max_log, node->getLogOdds());
    if (node->getLogOdds() >= occ_log) s.occupied_semantic |= node->semantic();
    s.known_voxels += blockVoxels(depth);
    return;
  }
  for (unsigned i = 0; i < 8; ++i) {
    if (const SemanticNode* c = node->child(i)) summarize(c, depth + 1, occ_log, s);
  }
}

}  // namespace

double SemanticMap::distanceToBlockVox(const std::int64_t lo[3], std::int64_t size) const {
  const double v[3] = {vehicle_enu_m_.x() * inv_res_ + kKeyOffset, vehicle_enu_m_.y() * inv_res_ + kKeyOffset,
                       vehicle_enu_m_.z() * inv_res_ + kKeyOffset};
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double l = static_cast<double>(lo[a]), h = static_cast<double>(lo[a] + size);
    const double d = v[a] < l ? l - v[a] : (v[a] > h ? v[a] - h : 0.0);
    d2 += d * d;
  }
  return std::sqrt(d2);
}

std::uint64_t SemanticMap::uncountSubtree(const SemanticNode* node, unsigned depth) {
  LabelCounts lc;
  subtreeCounts(node, depth, lc);
  addCounts(Label::kFree, lc.free, -1);
  addCounts(Label::kObstacle, lc.obstacle, -1);
  addCounts(Label::kInfraUninspected, lc.infra_uninspected, -1);
  addCounts(Label::kInfraInspected, lc.infra_inspected, -1);
  return lc.free + lc.obstacle + lc.infra_uninspected + lc.infra_inspected;
}

void SemanticMap::removeChild(SemanticNode* parent, unsigned c, unsigned child_depth, std::uint64_t& dropped_known) {
  const SemanticNode* child = parent->child(c);
  if (child == nullptr) return;
  dropped_known += uncountSubtree(child, child_depth);
  tree_.deleteChildSubtree(parent, c);
}

std::size_t SemanticMap::pruneAll(SemanticNode* node) {
  if (node == nullptr) return 0;
  const std::size_t before = tree_.nodeCount();
  struct Rec {
    SemanticOcTree& tree;
    void run(SemanticNode* n) {
      if (!n->hasAnyChild()) return;
      for (unsigned i = 0; i < 8; ++i) {
        if (SemanticNode* c = n->child(i)) run(c);
      }
      tree.pruneIfCollapsible(n);
    }
  };
  Rec{tree_}.run(node);
  return before - tree_.nodeCount();
}

bool SemanticMap::dropOutsideMission(SemanticNode* node, unsigned depth, const std::int64_t lo[3]) {
  const std::int64_t half = (std::int64_t{1} << (kTreeDepth - depth)) / 2;
  for (unsigned c = 0; c < 8; ++c) {
    SemanticNode* child = node->child(c);
    if (child == nullptr) continue;
    std::int64_t clo[3];
    childLo(lo, half, c, clo);
    bool inside = true, disjoint = false;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t chi = clo[a] + half - 1;
      inside = inside && clo[a] >= mission_box_.lo[a] && chi <= mission_box_.hi[a];
      disjoint = disjoint || chi < mission_box_.lo[a] || clo[a] > mission_box_.hi[a];
    }
    if (inside) continue;
    if (disjoint) {
      removeChild(node, c, depth + 1, counters_.dropped_outside_mission_voxels);
    } else if (child->hasAnyChild() && dropOutsideMission(child, depth + 1, clo)) {
      tree_.deleteChildSubtree(node, c);
    }
  }
  if (!node->hasAnyChild()) return true;
  finalizeInner(node);
  return false;
}

bool SemanticMap::coarsenFar(SemanticNode* node, unsigned depth, const std::int64_t lo[3], unsigned block_depth) {
  const std::int64_t half = (std::int64_t{1} << (kTreeDepth - depth)) / 2;
  const double keep_vox = config_.keep_radius_m * inv_res_;
  const unsigned cdepth = depth + 1;
  for (unsigned c = 0; c < 8; ++c) {
    SemanticNode* child = node->child(c);
    if (child == nullptr || !child->hasAnyChild()) continue;
    std::int64_t clo[3];
    childLo(lo, half, c, clo);
    const bool far = distanceToBlockVox(clo, half) > keep_vox;
    if (!far || cdepth < block_depth) {
      if (cdepth < block_depth && coarsenFar(child, cdepth, clo, block_depth)) tree_.deleteChildSubtree(node, c);
      continue;
    }
    Summary s;
    summarize(child, cdepth, occ_log_, s);
    const bool occupied = s.max_log >= occ_log_;
    if (occupied || s.known_voxels == blockVoxels(cdepth)) {
      uncountSubtree(child, cdepth);
      for (unsigned g = 0; g < 8; ++g) tree_.deleteChildSubtree(child, g);
      child->setLogOdds(s.max_log);
      child->setSemantic(occupied ? s.occupied_semantic : 0);
      child->setSurfaceFaces(0);  // a coarse block is blocked or free as a whole
      child->setFlags(SemanticNode::kCoarseFlag);
      addCounts(classify(child), blockVoxels(cdepth), +1);
      ++counters_.coarsened_blocks;
    } else {
      removeChild(node, c, cdepth, counters_.dropped_far_voxels);
    }
  }
  if (!node->hasAnyChild()) return true;
  finalizeInner(node);
  return false;
}

bool SemanticMap::dropFar(SemanticNode* node, unsigned depth, const std::int64_t lo[3], double radius_vox, unsigned min_depth) {
  const std::int64_t half = (std::int64_t{1} << (kTreeDepth - depth)) / 2;
  for (unsigned c = 0; c < 8; ++c) {
    SemanticNode* child = node->child(c);
    if (child == nullptr) continue;
    std::int64_t clo[3];
    childLo(lo, half, c, clo);
    if (depth + 1 >= min_depth && distanceToBlockVox(clo, half) > radius_vox) {
      removeChild(node, c, depth + 1, counters_.dropped_far_voxels);
    } else if (child->hasAnyChild() && dropFar(child, depth + 1, clo, radius_vox, min_depth)) {
      tree_.deleteChildSubtree(node, c);
    }
  }
  if (!node->hasAnyChild()) return true;
  finalizeInner(node);
  return false;
}

void SemanticMap::reduceMemory(std::size_t target) {
  ++counters_.reductions;
  saturated_ = false;
  const double low_fill = config_.low_water;
  const auto done = [&] { return tree_.liveBytes() <= target && tree_.fill() <= low_fill; };
  const std::int64_t lo0[3] = {0, 0, 0};
  const auto rootEmptied = [&](bool empty) {
    if (empty) tree_.deleteRoot();
  };
  reduce_vehicle_enu_m_ = vehicle_enu_m_;
  if (tree_.rootNode() != nullptr && tree_.rootNode()->hasAnyChild()) {
    counters_.pruned_nodes += pruneAll(tree_.rootNode());
    if (!done() && has_mission_) {
      mission_gate_ = true;
      rootEmptied(dropOutsideMission(tree_.rootNode(), 0, lo0));
    }
    for (unsigned bd = kTreeDepth - 1; bd >= kTreeDepth - 6 && !done() && tree_.rootNode() != nullptr; --bd) {
      rootEmptied(coarsenFar(tree_.rootNode(), 0, lo0, bd));  // prunes on its way back up
    }
    for (double f : {8.0, 4.0, 2.0, 1.0}) {
      if (done() || tree_.rootNode() == nullptr) break;
      rootEmptied(dropFar(tree_.rootNode(), 0, lo0, config_.keep_radius_m * f * inv_res_, 1));
    }
  }
  saturated_ = !done();
  reduce_bytes_ = tree_.liveBytes();
  refusals_at_reduce_ = tree_.refusedAllocations();
}

void SemanticMap::maybeReduce() {
  const std::size_t bytes = tree_.liveBytes();
  // Either kind of slot (nodes, child arrays) near its part of the cap starts a reduction; so does
  // a refusal, once the map has grown by a twentieth of the cap since the last one (a refusal can
  // come from fragmentation below the mark, and every reduction walks the whole tree).
  const bool refused = tree_.refusedAllocations() != refusals_at_reduce_ && bytes > reduce_bytes_ + tree_cap_bytes_ / 20;
  if (tree_.fill() <= config_.high_water && !refused) {
    saturated_ = false;
    return;
  }
  // After a reduction that could not reach the low-water mark, try again only once the map has
  // grown or the vehicle has moved.
  if (saturated_ && bytes <= reduce_bytes_ + tree_cap_bytes_ / 50 &&
      (vehicle_enu_m_ - reduce_vehicle_enu_m_).norm() < 0.25 * std::max(config_.keep_radius_m, 1.0)) {
    return;
  }
  reduceMemory(static_cast<std::size_t>(config_.low_water * static_cast<double>(tree_cap_bytes_)));
}

}  // namespace gatsbi::map
