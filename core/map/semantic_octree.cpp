#include "core/map/semantic_octree.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <new>

namespace gatsbi::map {

SemanticOcTree::SemanticOcTree(double resolution_m) : octomap::OccupancyOcTreeBase<SemanticNode>(resolution_m) {
  // OctoMap keeps a 100 000-key buffer (600 KB) for its own ray casting, which this tree never
  // uses (gatsbi::map traces rays itself); OctoMap's computeRay / insert* must not be called on it.
  clearKeyRays();
}

SemanticOcTree::~SemanticOcTree() {
  // Every node lives in a chunk: releasing the chunks releases the tree, without walking it.
  // The root is forgotten first so that OctoMap's base destructor finds nothing to delete.
  root = nullptr;
  tree_size = 0;
  for (const Chunk& c : chunks_) ::operator delete(c.base);
  for (std::uint8_t* b : reserve_) ::operator delete(b);
  reserve_.clear();
  chunks_.clear();
  by_base_.clear();
}

void SemanticOcTree::setCapBytes(std::size_t cap_bytes) {
  cap_bytes_ = cap_bytes;
  const std::size_t total = cap_bytes / kChunkBytes;
  kind_cap_chunks_[0] = static_cast<std::size_t>(static_cast<double>(total) * kNodeShare);
  kind_cap_chunks_[1] = total - kind_cap_chunks_[0];
  // The tables are sized once so that growing the pool never reallocates them.
  const std::size_t max_chunks = cap_bytes / kChunkBytes + 1;
  try {
    if (chunks_.capacity() < max_chunks) chunks_.reserve(max_chunks);
    if (by_base_.capacity() < max_chunks) by_base_.reserve(max_chunks);
    if (reserve_.capacity() < max_chunks) reserve_.reserve(max_chunks);
    for (auto& p : partial_) {
      if (p.capacity() < max_chunks) p.reserve(max_chunks);
    }
  } catch (const std::bad_alloc&) {
    ++refused_;
  }
}

std::size_t SemanticOcTree::tableBytes() const {
  return chunks_.capacity() * sizeof(Chunk) + by_base_.capacity() * sizeof(ChunkRef) + reserve_.capacity() * sizeof(std::uint8_t*) +
         (partial_[0].capacity() + partial_[1].capacity()) * sizeof(std::uint32_t);
}

std::size_t SemanticOcTree::findChunk(const void* p) const {
  const auto* a = static_cast<const std::uint8_t*>(p);
  // The last chunk whose base is not above p, by a branch-free bisection (a slot's chunk is as
  // good as random, so a branch here would mispredict half the time).
  const ChunkRef* lo = by_base_.data();
  std::size_t len = by_base_.size();
  while (len > 1) {
    const std::size_t half = len / 2;
    lo = lo[half].base <= a ? lo + half : lo;
    len -= half;
  }
  return lo->index;
}

double SemanticOcTree::fill() const {
  double f = 0;
  const std::size_t live[2] = {tree_size, child_arrays_};
  for (unsigned k = 0; k < 2; ++k) {
    const double cap = static_cast<double>(kind_cap_chunks_[k] * slotsPerChunk(k));
    f = std::max(f, cap > 0 ? static_cast<double>(live[k]) / cap : 1.0);
  }
  return f;
}

bool SemanticOcTree::canAllocate(std::size_t nodes, std::size_t arrays) const {
  const std::size_t need[2] = {nodes, arrays};
  for (unsigned k = 0; k < 2; ++k) {
    if (need[k] <= free_slots_[k]) continue;
    const std::size_t chunks = (need[k] - free_slots_[k] + slotsPerChunk(k) - 1) / slotsPerChunk(k);
    const std::size_t headroom = kind_cap_chunks_[k] - std::min(kind_cap_chunks_[k], kind_chunks_[k]);
    const std::size_t obtainable = (chunks_.capacity() - chunk_count_) + empty_chunks_[1 - k];
    if (chunks > headroom || chunks > obtainable) return false;
  }
  return true;
}

bool SemanticOcTree::chunkFor(unsigned kind) {
  const unsigned other = 1 - kind;
  if (kind_chunks_[kind] >= kind_cap_chunks_[kind]) return false;
  // An empty chunk of the other kind changes kind first (no new memory).
  if (empty_chunks_[other] > 0) {
    for (std::uint32_t ci = 0; ci < chunks_.size(); ++ci) {
      Chunk& c = chunks_[ci];
      if (c.kind != other || c.live != 0) continue;
      auto& op = partial_[other];
      for (std::size_t i = 0; i < op.size(); ++i) {
        if (op[i] == ci) {
          op[i] = op.back();
          op.pop_back();
          break;
        }
      }
      free_slots_[other] -= slotsPerChunk(other);
      --empty_chunks_[other];
      c.kind = static_cast<std::uint8_t>(kind);
      --kind_chunks_[other];
      ++kind_chunks_[kind];
      c.free = nullptr;
      c.free_count = 0;
      c.bump = 0;
      c.in_partial = true;
      partial_[kind].push_back(ci);
      free_slots_[kind] += slotsPerChunk(kind);
      ++empty_chunks_[kind];
      return true;
    }
  }
  if (chunk_count_ >= chunks_.capacity()) return false;
  std::uint8_t* base = nullptr;
  if (!reserve_.empty()) {
    base = reserve_.back();  // taken and counted already
    reserve_.pop_back();
  } else {
    if (footprintBytes() + kChunkBytes > cap_bytes_) return false;
    base = static_cast<std::uint8_t*>(::operator new(kChunkBytes, std::nothrow));
    if (base == nullptr) return false;
  }
  Chunk c;
  c.base = base;
  c.kind = static_cast<std::uint8_t>(kind);
  c.in_partial = true;
  // Capacity is reserved: neither push nor insert allocates.
  const auto index = static_cast<std::uint32_t>(chunks_.size());
  chunks_.push_back(c);
  const auto at = std::upper_bound(by_base_.begin(), by_base_.end(), base, [](const std::uint8_t* b, const ChunkRef& r) { return b < r.base; });
  by_base_.insert(at, ChunkRef{base, index});
  ++chunk_count_;
  ++kind_chunks_[kind];
  partial_[kind].push_back(index);
  free_slots_[kind] += slotsPerChunk(kind);
  ++empty_chunks_[kind];
  return true;
}

std::size_t SemanticOcTree::reserve(std::size_t bytes) {
  std::size_t done = 0;
  const std::size_t before = reserve_.size();
  while (done + kChunkBytes <= bytes && footprintBytes() + kChunkBytes <= cap_bytes_ && chunk_count_ + reserve_.size() < chunks_.capacity() &&
         reserve_.size() < reserve_.capacity()) {
    auto* base = static_cast<std::uint8_t*>(::operator new(kChunkBytes, std::nothrow));
    if (base == nullptr) break;
    std::memset(base, 0, kChunkBytes);  // first touch now, not while a scan grows the tree
    reserve_.push_back(base);
    done += kChunkBytes;
  }
  // Handed out last-taken first; the heap usually gives ascending addresses, so reverse to use
  // them in address order (neighbouring chunks for nodes made one after the other).
  std::reverse(reserve_.begin() + static_cast<std::ptrdiff_t>(before), reserve_.end());
  return done;
}

void* SemanticOcTree::takeSlot(unsigned kind) {
  auto& partial = partial_[kind];
  for (;;) {
    if (partial.empty() && !chunkFor(kind)) {
      ++refused_;
      return nullptr;
    }
    Chunk& c = chunks_[partial.back()];
    void* p = nullptr;
    if (c.free != nullptr) {
      FreeSlot* s = c.free;
      c.free = s->next;
      // The free list runs through freed slots scattered over the chunk: reading the next link is
      // a cache miss on the following take unless it is asked for now.
      __builtin_prefetch(c.free, 1);
      --c.free_count;
      p = s;
    } else if (c.bump < slotsPerChunk(kind)) {
      p = c.base + static_cast<std::size_t>(c.bump) * kSlotBytes[kind];
      ++c.bump;
    }
    if (c.free == nullptr && c.bump == slotsPerChunk(kind)) {
      c.in_partial = false;
      partial.pop_back();
    }
    if (p == nullptr) continue;
    if (c.live++ == 0) --empty_chunks_[kind];
    --free_slots_[kind];
    return p;
  }
}

void SemanticOcTree::giveSlot(unsigned kind, void* p) {
  const std::size_t ci = findChunk(p);
  Chunk& c = chunks_[ci];
  auto* s = static_cast<FreeSlot*>(p);
  s->next = c.free;
  c.free = s;
  ++c.free_count;
  ++free_slots_[kind];
  if (--c.live == 0) ++empty_chunks_[kind];
  if (!c.in_partial) {
    c.in_partial = true;
    partial_[kind].push_back(static_cast<std::uint32_t>(ci));
  }
}

SemanticNode* SemanticOcTree::makeNode() {
  void* p = takeSlot(0);
  if (p == nullptr) return nullptr;
  ++tree_size;
  size_changed = true;
  return new (p) SemanticNode();
}

void SemanticOcTree::destroyNode(SemanticNode* n) {
  n->~SemanticNode();
  giveSlot(0, n);
  --tree_size;
  size_changed = true;
}

octomap::AbstractOcTreeNode** SemanticOcTree::makeArray() {
  void* p = takeSlot(1);
  if (p == nullptr) return nullptr;
  auto** a = static_cast<octomap::AbstractOcTreeNode**>(p);
  for (unsigned i = 0; i < 8; ++i) a[i] = nullptr;
  ++child_arrays_;
  return a;
}

void SemanticOcTree::destroySubtree(SemanticNode* n) {
  if (octomap::AbstractOcTreeNode** a = n->childArray()) {
    for (unsigned i = 0; i < 8; ++i) {
      if (a[i] != nullptr) destroySubtree(static_cast<SemanticNode*>(a[i]));
    }
    n->setChildArray(nullptr);
    giveSlot(1, a);
    --child_arrays_;
  }
  destroyNode(n);
}

SemanticNode* SemanticOcTree::ensureRoot() {
  if (root == nullptr) root = makeNode();
  return root;
}

SemanticNode* SemanticOcTree::newChild(SemanticNode* parent, unsigned i) {
  // Free slots at hand (the usual case) need no look at the caps.
  const bool at_hand = free_slots_[0] > 0 && (parent->hasChildArray() || free_slots_[1] > 0);
  if (!at_hand && !canAllocate(1, parent->hasChildArray() ? 0 : 1)) {
    ++refused_;
    return nullptr;
  }
  // canAllocate checks the cap; the heap may still refuse a chunk, so undo on failure.
  octomap::AbstractOcTreeNode** made = nullptr;
  if (!parent->hasChildArray()) {
    made = makeArray();
    if (made == nullptr) return nullptr;
    parent->setChildArray(made);
  }
  SemanticNode* c = makeNode();
  if (c == nullptr) {
    if (made != nullptr) {
      parent->setChildArray(nullptr);
      giveSlot(1, made);
      --child_arrays_;
    }
    return nullptr;
  }
  parent->setChild(i, c);
  return c;
}

bool SemanticOcTree::expandLeaf(SemanticNode* node) {
  if (node->hasChildArray() || !canAllocate(8, 1)) {
    ++refused_;
    return false;
  }
  octomap::AbstractOcTreeNode** a = makeArray();
  if (a == nullptr) return false;
  node->setChildArray(a);
  for (unsigned i = 0; i < 8; ++i) {
    SemanticNode* c = makeNode();
    if (c == nullptr) {  // all or nothing
      for (unsigned j = 0; j < i; ++j) destroyNode(node->child(j));
      node->setChildArray(nullptr);
      giveSlot(1, a);
      --child_arrays_;
      return false;
    }
    c->copyData(*node);
    node->setChild(i, c);
  }
  return true;
}

bool SemanticOcTree::pruneIfCollapsible(SemanticNode* node) {
  const SemanticNode* first = node->child(0);
  if (first == nullptr || first->hasAnyChild()) return false;
  for (unsigned i = 1; i < 8; ++i) {
    const SemanticNode* c = node->child(i);
    if (c == nullptr || c->hasAnyChild() || !(*c == *first)) return false;
  }
  node->copyData(*first);
  octomap::AbstractOcTreeNode** a = node->childArray();
  for (unsigned i = 0; i < 8; ++i) destroyNode(static_cast<SemanticNode*>(a[i]));  // leaves
  node->setChildArray(nullptr);
  giveSlot(1, a);
  --child_arrays_;
  return true;
}

void SemanticOcTree::deleteChildSubtree(SemanticNode* parent, unsigned i) {
  SemanticNode* c = parent->child(i);
  if (c == nullptr) return;
  parent->setChild(i, nullptr);
  destroySubtree(c);
  if (!parent->hasAnyChild()) {
    octomap::AbstractOcTreeNode** a = parent->childArray();
    parent->setChildArray(nullptr);
    giveSlot(1, a);
    --child_arrays_;
  }
}

void SemanticOcTree::deleteRoot() { clear(); }

void SemanticOcTree::clear() {
  if (root != nullptr) {
    destroySubtree(root);
    root = nullptr;
  }
  tree_size = 0;
  size_changed = true;
}

void SemanticOcTree::countSubtree(const SemanticNode* node, std::size_t& nodes, std::size_t& arrays) const {
  ++nodes;
  if (!node->hasChildArray()) return;
  ++arrays;
  for (unsigned i = 0; i < 8; ++i) {
    if (const SemanticNode* c = node->child(i)) countSubtree(c, nodes, arrays);
  }
}

bool SemanticOcTree::countsConsistent() const {
  std::size_t nodes = 0, arrays = 0;
  if (root != nullptr) countSubtree(root, nodes, arrays);
  std::size_t live[2] = {0, 0};
  for (const Chunk& c : chunks_) live[c.kind] += c.live;
  return nodes == tree_size && arrays == child_arrays_ && live[0] == nodes && live[1] == arrays &&
         (live[0] + free_slots_[0]) * kNodeBytes + (live[1] + free_slots_[1]) * kChildArrayBytes == chunk_count_ * kChunkBytes;
}

}  // namespace gatsbi::map
