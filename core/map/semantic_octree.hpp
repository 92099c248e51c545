#pragma once
// One OctoMap tree whose node carries, beside OctoMap's log-odds occupancy, a semantic byte:
// six face-inspected bits (+x -x +y -y +z -z) and an infrastructure bit. Obstacle = occupied
// without the infrastructure bit, so the paper's four labels (F, O, BN, BI) come from one lookup.
// The node stays 16 bytes (the bytes sit in the tail padding of octomap::OcTreeNode).
//
// Memory: nodes (16 B) and child arrays (8 pointers, 64 B) come from the tree's own pool of
// 64 KiB chunks, taken from the global heap (the arena in flight) up to a cap. The pool's
// footprint is the map's memory; allocation past the cap or a refused chunk returns nullptr,
// never throws. Because OctoMap would free nodes with delete, every structural change goes through
// the helpers below; OctoMap's virtual mutators (expandNode, pruneNode, clear) are routed to them,
// and its non-virtual inserting calls (updateNode, insertPointCloud, deleteNode) must not be used.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <octomap/OccupancyOcTreeBase.h>
#include <octomap/OcTreeNode.h>

namespace gatsbi::map {

class SemanticNode : public octomap::OcTreeNode {
 public:
  static constexpr std::uint8_t kFaceMask = 0x3F;   // faces inspected
  static constexpr std::uint8_t kInfraBit = 0x80;   // infrastructure (BN / BI when occupied)
  static constexpr std::uint8_t kPinnedBit = 0x40;  // surface pinned occupied (MapConfig::pin_infrastructure_hits)
  static constexpr std::uint8_t kCoarseFlag = 0x01; // value is a conservative summary of a coarsened block

  std::uint8_t semantic() const { return semantic_; }
  void setSemantic(std::uint8_t s) { semantic_ = s; }
  std::uint8_t flags() const { return flags_; }
  void setFlags(std::uint8_t f) { flags_ = f; }
  // Faces (bit per map::Face) that a hit in this voxel came within MapConfig::surface_face_band
  // of: the surface crosses into the neighbour there, hit or not (read while occupied only).
  std::uint8_t surfaceFaces() const { return surface_; }
  void setSurfaceFaces(std::uint8_t f) { surface_ = f; }
  bool isInfrastructure() const { return (semantic_ & kInfraBit) != 0; }

  // OctoMap's pruning merges eight children only when they compare equal and copies the data of
  // the first into the parent; both therefore include the semantic byte (templated on NODE, so
  // these hide the base versions statically).
  bool operator==(const SemanticNode& rhs) const {
    return value == rhs.value && semantic_ == rhs.semantic_ && flags_ == rhs.flags_ && surface_ == rhs.surface_;
  }
  void copyData(const SemanticNode& from) {
    value = from.value;
    semantic_ = from.semantic_;
    flags_ = from.flags_;
    surface_ = from.surface_;
  }

  bool hasChildArray() const { return children != nullptr; }
  const void* childArrayAddress() const { return children; }  // for prefetching (may be null)
  SemanticNode* child(unsigned i) const { return children != nullptr ? static_cast<SemanticNode*>(children[i]) : nullptr; }
  bool hasAnyChild() const {
    if (children == nullptr) return false;
    for (unsigned i = 0; i < 8; ++i) {
      if (children[i] != nullptr) return true;
    }
    return false;
  }

 private:
  friend class SemanticOcTree;
  octomap::AbstractOcTreeNode** childArray() const { return children; }
  void setChildArray(octomap::AbstractOcTreeNode** a) { children = a; }
  void setChild(unsigned i, SemanticNode* c) { children[i] = c; }

  std::uint8_t semantic_ = 0;
  std::uint8_t flags_ = 0;
  std::uint8_t surface_ = 0;
};

class SemanticOcTree final : public octomap::OccupancyOcTreeBase<SemanticNode> {
 public:
  static constexpr std::size_t kNodeBytes = 16;        // pool slot of a node
  static constexpr std::size_t kChildArrayBytes = 64;  // pool slot of AbstractOcTreeNode*[8]
  static constexpr std::size_t kChunkBytes = 64 * 1024;

  explicit SemanticOcTree(double resolution_m);
  ~SemanticOcTree() override;
  SemanticOcTree(const SemanticOcTree&) = delete;
  SemanticOcTree& operator=(const SemanticOcTree&) = delete;
  // Required by OctoMap's factory interface; the copy is an empty tree (its pool is its own).
  SemanticOcTree* create() const override { return new SemanticOcTree(resolution); }
  // The binary (.bt) stream carries occupancy only, and octovis / octomap::OcTree read it only
  // when it says "OcTree"; this tree is never written as .ot, so it does not register a type.
  std::string getTreeType() const override { return "OcTree"; }

  // The pool may hold at most cap_bytes of chunks; nodes may take kNodeShare of it and child
  // arrays the rest (trees built from scans measure about 60 / 40 in bytes). A fixed split keeps one
  // kind from starving the other through chunks that are mostly, but not entirely, free.
  static constexpr double kNodeShare = 0.6;
  void setCapBytes(std::size_t cap_bytes);
  // The chunk tables, sized by setCapBytes (their owner counts them as scratch).
  std::size_t tableBytes() const;
  // The fuller of the two kinds, as a fraction of its part of the cap (1 = that kind is full).
  double fill() const;
  std::size_t capBytes() const { return cap_bytes_; }
  // Heap taken by the pool: chunks in use plus the reserve not handed out yet.
  std::size_t footprintBytes() const { return (chunk_count_ + reserve_.size()) * kChunkBytes; }
  std::size_t reserveBytes() const { return reserve_.size() * kChunkBytes; }
  // Takes up to `bytes` of chunks from the heap now (within the cap) and touches every page, so
  // that the tree grows later without heap calls or first-touch page faults. Returns the bytes
  // reserved (less if the heap refuses; a refusal here is not counted as a pool refusal).
  std::size_t reserve(std::size_t bytes);
  std::size_t liveBytes() const { return tree_size * kNodeBytes + child_arrays_ * kChildArrayBytes; }
  std::size_t nodeCount() const { return tree_size; }
  std::size_t childArrayCount() const { return child_arrays_; }
  std::uint64_t refusedAllocations() const { return refused_; }
  // True when the pool can serve this many more nodes and child arrays without passing the cap.
  bool canAllocate(std::size_t nodes, std::size_t arrays) const;

  SemanticNode* rootNode() const { return root; }
  // Structural helpers; nullptr / false when the pool cannot serve (the tree is unchanged).
  SemanticNode* ensureRoot();
  SemanticNode* newChild(SemanticNode* parent, unsigned i);
  // Gives a childless node eight children carrying its data; all or nothing.
  bool expandLeaf(SemanticNode* node);
  // Merges eight equal childless children into their parent; true if it did.
  bool pruneIfCollapsible(SemanticNode* node);
  // Deletes the child subtree i of parent (releases parent's child array if it becomes empty).
  void deleteChildSubtree(SemanticNode* parent, unsigned i);
  void deleteRoot();
  // Walks the tree and checks the node and array counts (tests).
  bool countsConsistent() const;

  // OctoMap's virtual mutators, routed to the pool.
  void clear() override;
  void expandNode(SemanticNode* node) override { expandLeaf(node); }
  bool pruneNode(SemanticNode* node) override { return pruneIfCollapsible(node); }

 private:
  // A slab allocator: 64 KiB chunks, each holding slots of one kind (node or child array) with its
  // own free list. A chunk whose slots are all free can change kind, so the split between nodes
  // and arrays follows the tree instead of freezing where the cap was first reached.
  struct FreeSlot {
    FreeSlot* next;
  };
  struct Chunk {
    std::uint8_t* base = nullptr;
    FreeSlot* free = nullptr;
    std::uint32_t free_count = 0;  // on the free list
    std::uint32_t bump = 0;        // slots never handed out start here
    std::uint32_t live = 0;
    std::uint8_t kind = 0;
    bool in_partial = false;
  };
  static constexpr std::uint32_t kSlotBytes[2] = {kNodeBytes, kChildArrayBytes};
  static std::uint32_t slotsPerChunk(unsigned kind) { return static_cast<std::uint32_t>(kChunkBytes / kSlotBytes[kind]); }
  void* takeSlot(unsigned kind);
  void giveSlot(unsigned kind, void* p);
  bool chunkFor(unsigned kind);
  std::size_t findChunk(const void* p) const;
  SemanticNode* makeNode();
  void destroyNode(SemanticNode* n);
  void destroySubtree(SemanticNode* n);
  octomap::AbstractOcTreeNode** makeArray();
  void countSubtree(const SemanticNode* node, std::size_t& nodes, std::size_t& arrays) const;

  // Chunks in the order they were taken (an index never changes), and the same chunks sorted by
  // base address (giving a slot back finds its chunk by bisection). Taking a slot goes through the
  // partial list, which holds indices: no search on the allocation path.
  struct ChunkRef {
    std::uint8_t* base;
    std::uint32_t index;
  };
  std::vector<Chunk> chunks_;
  std::vector<ChunkRef> by_base_;
  std::vector<std::uint8_t*> reserve_;      // chunks taken and touched, not yet given a kind
  std::vector<std::uint32_t> partial_[2];  // chunks (by index) that may have free slots, per kind
  std::size_t chunk_count_ = 0;
  std::size_t free_slots_[2] = {0, 0};    // free-list plus never-used slots, per kind
  std::size_t empty_chunks_[2] = {0, 0};  // chunks of this kind with no live slot
  std::size_t kind_chunks_[2] = {0, 0};
  std::size_t kind_cap_chunks_[2] = {0, 0};
  std::size_t cap_bytes_ = 0;
  std::size_t child_arrays_ = 0;
  std::uint64_t refused_ = 0;
};

static_assert(sizeof(SemanticNode) <= SemanticOcTree::kNodeBytes, "the node must fit its pool slot");
static_assert(sizeof(octomap::AbstractOcTreeNode*) * 8 <= SemanticOcTree::kChildArrayBytes, "the child array must fit its pool slot");

}  // namespace gatsbi::map
