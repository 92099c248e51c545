#pragma once
// The semantic occupancy map: OctoMap occupancy with the paper's labels (F, O, BN, BI) and six
// face-inspected bits per infrastructure voxel, fed by deskewed scans, bounded in memory, queried by
// the planner. Platform-free; never throws (allocation failures are caught and counted).
// Design, budget and failure modes: core/map/README.md.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/map/segmentation.hpp"
#include "core/map/semantic_octree.hpp"
#include "core/map/voxel.hpp"

namespace gatsbi::map {

struct MapConfig {
  static constexpr double kMinResolutionM = 0.1;
  static constexpr double kMaxResolutionM = 2.0;
  static constexpr double kMaxRangeLimitM = 1000.0;

  double resolution_m = 1.0;
  double max_range_m = 100.0;   // returns beyond carve free space up to here, are not inserted
  double min_range_m = 0.1;     // closer returns (the sensor origin itself included) are rejected
  // OctoMap's sensor model and clamping (defaults are OctoMap's).
  double prob_hit = 0.7;
  double prob_miss = 0.4;
  double clamp_min = 0.1192;
  double clamp_max = 0.971;
  double occupancy_threshold = 0.5;
  // Surface pinning (0 = off, OctoMap's semantics): an infrastructure voxel hit in this many scans
  // net (log-odds ≥ n · hit) stays occupied, misses no longer lower it. At 1, any hit pins it,
  // however many misses came before (its log-odds is raised to one hit's worth). A 1 m voxel that a thin or
  // curved surface only crosses lets most rays through, so under OctoMap's rule it flickers
  // between occupied and free, and the faces beside it appear and vanish. A static structure does
  // not move; a hit means surface inside the voxel.
  int pin_infrastructure_hits = 0;
  // The same for obstacle voxels (0 = off): trees, terrain and walls are as thin or curved, and a
  // flickering one lets paths through it. Something that moves (traffic on a deck) leaves pinned
  // voxels behind it: blocked space, never a path through something solid.
  int pin_obstacle_hits = 0;
  // Surface reach (0 = off, OctoMap's semantics): when a scan's hits in a voxel come closer than
  // this fraction of its edge to a face (rounded to sixteenths) and spread along that face's axis
  // by two sixteenths or more (a surface running through the face, not lying flat beside it), the face
  // is marked, and the neighbour across a marked face of an occupied voxel is blocked for
  // clearance (isKnownFree, surfaceFaces for the collision snapshot) while it is free. A surface
  // that crosses only an edge or a corner of a voxel is carved free by the rays passing beside it
  // before one lands on it, and the VLP-16 never sees the part of a deck straight above it; the
  // hits next to the face are where the surface goes on. At most 0.5.
  double surface_face_band = 0.0;

  double memory_mib = 64.0;     // the map's share of the arena: tree + scratch, never exceeded
  // Scratch inside the share (taken at construction): the free-space bitset and the update batch.
  double ray_bitset_mib = 4.0;
  std::size_t batch_updates = 1u << 18;
  std::size_t max_points_per_pass = 1u << 17;
  // Of the tree's part, MiB taken from the heap at construction and touched page by page, so that
  // scans growing the tree make neither heap calls nor first-touch page faults (a real-time
  // choice: the share is the map's anyway). More than the tree's part takes all of it; 0 = none
  // (the pool takes 64 KiB chunks as the tree grows).
  double tree_reserve_mib = 0.0;
  // Walk rays eight at a time in AVX-512 lanes when the CPU has them (x86-64); the result is the
  // scalar walk's, bit for bit. false forces the scalar walk (tests compare the two).
  bool vector_walk = true;

  // Mission volume: under memory pressure what lies outside is dropped and no longer inserted.
  std::optional<AabbEnu> mission_volume_enu_m;
  // Coarsening and dropping never touch space within this distance of the vehicle.
  double keep_radius_m = 30.0;
  // Fractions of the tree's part of the share: above high, reduce down to low.
  double high_water = 0.90;
  double low_water = 0.60;

  SegmentationConfig segmentation;
};

struct ScanInput {
  Eigen::Vector3d origin_enu_m = Eigen::Vector3d::Zero();
  std::span<const Eigen::Vector3f> points_enu_m;  // deskewed, world frame
  std::span<const PointClass> classes;           // empty, or one per point
};

enum class ScanStatus : std::uint8_t {
  kOk = 0,
  kEmpty,            // zero points (nothing to do)
  kRejectedPose,     // origin non-finite or outside the map
  kPartial,          // integrated, but some updates were dropped (memory) or the scan was split
  kOutOfMemory,      // the arena refused an allocation; the map stopped this scan where it was
};

struct ScanStats {
  ScanStatus status = ScanStatus::kOk;
  std::size_t points = 0;
  std::size_t points_used = 0;           // rays traced
  std::size_t rejected_nonfinite = 0;
  std::size_t rejected_near_origin = 0;
  std::size_t beyond_max_range = 0;      // traced free to max range, not inserted
  std::size_t no_return = 0;             // PointClass::kNoReturn beams: traced free, not inserted
  std::size_t clipped_at_boundary = 0;   // traced free to the map's edge, not inserted
  std::size_t ground_points = 0;
  std::size_t infrastructure_points = 0;
  std::size_t free_updates = 0;          // distinct voxels updated as free
  std::size_t occupied_updates = 0;      // distinct voxels updated as occupied
  std::size_t dropped_updates = 0;       // refused for memory or outside the mission volume
  std::size_t passes = 0;                // bitset passes (1 unless the scan's box was too big)
  std::size_t splits = 0;                // extra point batches (more points than max_points_per_pass)
};

// Totals since construction (always on; for logs and telemetry).
struct MapCounters {
  std::uint64_t scans = 0;
  std::uint64_t scans_rejected_pose = 0;
  std::uint64_t scans_empty = 0;
  std::uint64_t points = 0;
  std::uint64_t rejected_nonfinite = 0;
  std::uint64_t rejected_near_origin = 0;
  std::uint64_t beyond_max_range = 0;
  std::uint64_t no_return = 0;
  std::uint64_t clipped_at_boundary = 0;
  std::uint64_t class_size_mismatch = 0;  // scans whose classes span did not match the points
  std::uint64_t free_updates = 0;
  std::uint64_t occupied_updates = 0;
  std::uint64_t dropped_updates_memory = 0;
  std::uint64_t dropped_updates_outside_mission = 0;
  std::uint64_t scan_splits = 0;
  std::uint64_t reductions = 0;           // memory-pressure episodes
  std::uint64_t pruned_nodes = 0;
  std::uint64_t dropped_outside_mission_voxels = 0;
  std::uint64_t coarsened_blocks = 0;
  std::uint64_t dropped_far_voxels = 0;   // known voxels turned unknown to stay in budget
  std::uint64_t alloc_failures = 0;       // std::bad_alloc caught (scratch at construction only)
  std::uint64_t pool_refusals = 0;        // tree pool requests refused (cap reached or heap refused a chunk)
  std::uint64_t pinned_voxels = 0;        // voxels pinned occupied (pin_infrastructure_hits, pin_obstacle_hits)
  std::uint64_t pinned_misses = 0;        // miss updates a pinned voxel ignored
};

struct MemoryStats {
  std::size_t share_bytes = 0;      // memory_mib
  std::size_t scratch_bytes = 0;    // taken at construction
  std::size_t tree_cap_bytes = 0;   // share - scratch
  std::size_t tree_bytes = 0;       // the tree's pool: 64 KiB chunks taken from the heap
  std::size_t reserved_bytes = 0;   // of tree_bytes, reserved chunks not in use yet
  std::size_t live_bytes = 0;       // nodes × 16 + child arrays × 64 in use inside the pool
  std::size_t peak_tree_bytes = 0;
  std::size_t peak_used_tree_bytes = 0;  // peak of tree_bytes - reserved_bytes (chunks in use)
  std::size_t nodes = 0;
  std::size_t child_arrays = 0;
  bool saturated = false;           // at the cap with nothing left to shed: no new nodes
  std::size_t totalBytes() const { return scratch_bytes + tree_bytes; }
  std::size_t peakBytes() const { return scratch_bytes + peak_tree_bytes; }
};

// Voxel counts per label at the finest resolution (a coarse leaf counts every voxel it covers).
struct LabelCounts {
  std::uint64_t free = 0, obstacle = 0, infra_uninspected = 0, infra_inspected = 0;
  std::uint64_t of(Label l) const;
  friend bool operator==(const LabelCounts&, const LabelCounts&) = default;
};

enum class FaceExposure : std::uint8_t {
  kNeighbourKnownFree = 0,   // the planner's view: a face you can look at from mapped free space
  kNeighbourNotOccupied = 1, // CONTRACT.md's inspection rule: unknown neighbours count as exposed
};

struct InfraQuery {
  bool uninspected_only = true;   // BN only (else BN and BI)
  bool require_exposed = true;    // skip voxels with no exposed face
  bool include_coarse = false;    // voxels of coarsened far blocks are summaries, skipped by default
  FaceExposure exposure = FaceExposure::kNeighbourKnownFree;
  std::optional<AabbEnu> region_enu_m;
  std::size_t max_voxels = 1u << 20;
};

struct InfraVoxel {
  VoxelIndex index;
  std::uint8_t exposed_faces = 0;    // bit per Face
  std::uint8_t inspected_faces = 0;
};

struct RegionBox {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
  bool unknown = false;  // true: unmapped space; false: occupied
};

enum class RegionStatus : std::uint8_t { kComplete = 0, kTruncated, kBadRegion };

enum class MarkResult : std::uint8_t { kMarked = 0, kNoChange, kNotInfrastructure, kOutOfMemory, kBadIndex };

struct PlyOptions {
  bool include_free = false;
  bool binary = false;           // binary_little_endian instead of ASCII
  std::optional<AabbEnu> region_enu_m;
};

class SemanticMap {
 public:
  static constexpr double kNoObstacle = std::numeric_limits<double>::infinity();
  static constexpr std::size_t kMaxQueryVoxels = 1u << 21;  // bound on any single query's voxel walk

  // Out-of-range settings are clamped to their allowed range and listed in configProblems().
  explicit SemanticMap(const MapConfig& config);
  ~SemanticMap();
  SemanticMap(const SemanticMap&) = delete;
  SemanticMap& operator=(const SemanticMap&) = delete;

  const MapConfig& config() const { return config_; }
  const std::string& configProblems() const { return config_problems_; }
  double resolutionM() const { return res_m_; }
  std::optional<VoxelIndex> indexAt(const Eigen::Vector3d& p_enu_m) const { return map::indexAt(p_enu_m, res_m_); }
  Eigen::Vector3d centerOf(VoxelIndex v) const { return map::centerOf(v, res_m_); }

  // --- input ---
  ScanStats integrateScan(const ScanInput& scan);
  // Where the vehicle is (coarsening spares its surroundings); each scan origin also sets it.
  void setVehiclePosition(const Eigen::Vector3d& p_enu_m);

  // --- queries ---
  Label label(VoxelIndex v) const;
  // label() of the n voxels start, start + (1, 0, 0), ... into out: one descent from the root
  // for the run, the rest from the last path (a collision snapshot copies its box row by row).
  void labelRun(VoxelIndex start, std::int32_t n, Label* out) const;
  Label labelAt(const Eigen::Vector3d& p_enu_m) const;
  // Log-odds of the leaf holding v (nullopt when unknown).
  std::optional<float> logOdds(VoxelIndex v) const;
  // Every voxel meeting the ball (p, clearance_m) is known and not occupied, and no surface runs
  // into one meeting the ball (p, reach_clearance_m) (MapConfig::surface_face_band; negative: the
  // same ball, at most clearance_m). Unknown is not free.
  bool isKnownFree(const Eigen::Vector3d& p_enu_m, double clearance_m, double reach_clearance_m = -1.0) const;
  // Every voxel the segment a→b passes through (both ends included) is known free; `ignore` (e.g.
  // the target face's own voxel) is skipped.
  bool lineOfSight(const Eigen::Vector3d& a_enu_m, const Eigen::Vector3d& b_enu_m,
                   std::optional<VoxelIndex> ignore = std::nullopt) const;
  // Faces of v that a hit came within surface_face_band of (bit per Face), 0 unless occupied.
  std::uint8_t surfaceFaces(VoxelIndex v) const;
  // Euclidean distance from p to the nearest point of an occupied voxel, searching max_radius_m
  // (capped at 50 m); kNoObstacle when there is none within it. 0 inside an occupied voxel.
  double distanceToNearestOccupied(const Eigen::Vector3d& p_enu_m, double max_radius_m) const;
  // Infrastructure voxels (BN by default) with their exposed and inspected faces. Returns how many
  // were appended to out (bounded by query.max_voxels).
  std::size_t infrastructureVoxels(const InfraQuery& query, std::vector<InfraVoxel>& out) const;
  // Occupied and unknown space inside box as axis-aligned boxes (clipped to box, coarse where the
  // tree is coarse), for collision checking. Appends at most max_boxes.
  RegionStatus extractRegion(const AabbEnu& box_enu_m, std::size_t max_boxes, std::vector<RegionBox>& out) const;
  const LabelCounts& counts() const { return counts_; }
  // Recounts by walking the tree (tests check it against counts()).
  LabelCounts recountLabels() const;

  // --- inspection bookkeeping ---
  // Sets face bits on an infrastructure voxel; BN becomes BI once any face is inspected.
  MarkResult markFacesInspected(VoxelIndex v, std::uint8_t face_mask);
  // Clears them (kMarked when any was set): BI becomes BN again once none is left. For a face
  // the map has since seen covered (its neighbour occupied), which no longer counts.
  MarkResult clearFacesInspected(VoxelIndex v, std::uint8_t face_mask);

  // --- memory ---
  MemoryStats memory() const;
  // Sheds memory now, as near the cap (tests and the executive's idle time may call it).
  void reduceMemory(std::size_t target_tree_bytes);

  // --- exports (to a caller's stream; false on a stream error) ---
  bool writeBinaryTree(std::ostream& out) const;   // OctoMap .bt (opens in octovis)
  bool writePly(std::ostream& out, const PlyOptions& options = {}) const;

  const MapCounters& counters() const { return counters_; }
  const SemanticOcTree& tree() const { return tree_; }

 private:
  MarkResult setFaceBits(VoxelIndex v, std::uint8_t face_mask, bool set);
  struct Ray {
    float end[3];
    std::uint32_t flags;
  };
  struct Box {
    std::int32_t lo[3];
    std::int32_t hi[3];  // inclusive
  };
  static constexpr std::uint32_t kRayHit = 1, kRayInfra = 2;

  void applyConfig(const MapConfig& config);
  void allocateScratch();
  ScanStats integrateImpl(const ScanInput& scan);
  void integratePass(const Eigen::Vector3d& origin, std::size_t ray_count, const Box& bbox, ScanStats& stats);
  bool integratePassTiled(const Eigen::Vector3d& origin, std::size_t ray_count, const Box& bbox, ScanStats& stats);
  void traceRaysTiled(const Eigen::Vector3d& origin, std::size_t ray_count, const Box& sub, bool clip);
  void integrateSparse(const Eigen::Vector3d& origin, std::size_t ray_count, ScanStats& stats);
  // packed_keys: endpoints_ still holds the end keys integrateImpl packed (false after the sparse
  // path, which reuses the buffer).
  void applyEndpoints(std::size_t ray_count, ScanStats& stats, bool packed_keys = true);
  // Sorted, distinct endpoint codes (occupied flag, infrastructure flag if any of its points is)
  // into endpoints_; returns how many.
  std::size_t collectEndpoints(std::size_t ray_count, bool packed_keys);
  void dropUpdates(const std::uint64_t* b, const std::uint64_t* e);
  void traceRaysInBox(const Eigen::Vector3d& origin, std::size_t ray_count, const Box& sub, bool clip);
  void flushBatch(std::size_t& n, ScanStats& stats, bool sorted = false);
  // Both return whether the node changed as its parent sees it (value, semantic byte, flags, leaf
  // or not): a parent none of whose children changed so keeps its maximum and pruning state and
  // is not finalized again.
  bool applySorted(SemanticNode* node, unsigned depth, bool just_created, const std::uint64_t* b, const std::uint64_t* e);
  bool applyLeaf(SemanticNode* node, bool just_created, std::uint64_t code, std::uint64_t voxels);
  bool rangeIsNoOp(const SemanticNode* node, const std::uint64_t* b, const std::uint64_t* e) const;
  // Returns whether the node's own summary (maximum, infrastructure bit, flags, pruned) changed.
  bool finalizeInner(SemanticNode* node);
  void noteTreeBytes();
  void maybeReduce();
  bool insideMission(std::int32_t x, std::int32_t y, std::int32_t z) const;

  Label classify(const SemanticNode* node) const {
    if (node == nullptr) return Label::kUnknown;
    if (!(node->getLogOdds() >= occ_log_)) return Label::kFree;
    if (!node->isInfrastructure()) return Label::kObstacle;
    return (node->semantic() & SemanticNode::kFaceMask) ? Label::kInfraInspected : Label::kInfraUninspected;
  }
  const SemanticNode* findLeaf(const octomap::OcTreeKey& key, unsigned* depth) const;
  // findLeaf for a run of nearby keys within one query (the tree does not change meanwhile): each
  // descent starts at the deepest node, at most kFingerDepth, of the last one's path whose cube
  // holds the key. The voxels of a clearance ball share all but the last levels of their paths,
  // and most of the time went into the 16-level descents (inspection_world's viewpoint generation:
  // a third of it in isKnownFree's lookups).
  class LeafFinger {
   public:
    explicit LeafFinger(const SemanticMap& map) : map_(map) {}
    const SemanticNode* find(const octomap::OcTreeKey& key);

   private:
    static constexpr unsigned kFingerDepth = kTreeDepth - 3;  // 8-voxel cubes
    const SemanticMap& map_;
    const SemanticNode* node_ = nullptr;  // on the last path, at depth_
    unsigned depth_ = 0;
    octomap::OcTreeKey key_;
  };
  void addCounts(Label l, std::uint64_t voxels, std::int64_t sign);
  void subtreeCounts(const SemanticNode* node, unsigned depth, LabelCounts& c) const;
  // Takes a subtree's known voxels out of the label counts (before it is removed or coarsened);
  // returns how many there were.
  std::uint64_t uncountSubtree(const SemanticNode* node, unsigned depth);

  // memory reduction (core/map/map_memory.cpp). The walkers return true when the node they were
  // given has lost all its children and must be deleted by its parent.
  std::size_t pruneAll(SemanticNode* node);
  bool dropOutsideMission(SemanticNode* node, unsigned depth, const std::int64_t lo[3]);
  bool coarsenFar(SemanticNode* node, unsigned depth, const std::int64_t lo[3], unsigned block_depth);
  bool dropFar(SemanticNode* node, unsigned depth, const std::int64_t lo[3], double radius_vox, unsigned min_depth);
  double distanceToBlockVox(const std::int64_t lo[3], std::int64_t size) const;
  void removeChild(SemanticNode* parent, unsigned c, unsigned child_depth, std::uint64_t& dropped_known);

  MapConfig config_;
  std::string config_problems_;
  double res_m_ = 1.0;
  double inv_res_ = 1.0;
  float hit_log_ = 0, miss_log_ = 0, clamp_min_log_ = 0, clamp_max_log_ = 0, occ_log_ = 0;
  float pin_log_ = std::numeric_limits<float>::infinity();  // pin_infrastructure_hits · hit, or never
  float pin_obstacle_log_ = std::numeric_limits<float>::infinity();  // pin_obstacle_hits · hit, or never
  bool pin_first_hit_ = false, pin_obstacle_first_hit_ = false;  // a pin of 1: any hit pins
  int surface_band16_ = 0;  // surface_face_band in sixteenths of the voxel (0: off)
  // collectEndpoints: a point's place in its voxel (4 bits an axis) rides in its code from here
  // until the codes of a voxel are merged.
  static constexpr unsigned kWhereShift = 52;
  static constexpr int kSurfaceSpread16 = 2;
  Segmenter segmenter_;
  SemanticOcTree tree_;

  // Scratch, allocated once at construction and charged to the share.
  std::vector<std::uint64_t> bits_;
  std::vector<std::uint64_t> batch_;
  std::vector<std::uint64_t> sort_tmp_;
  std::vector<std::uint32_t> radix_count_;
  std::vector<Ray> rays_;
  std::vector<std::uint64_t> endpoints_;
  // The tiled bitset (see integratePassTiled): per-axis bit offsets of a pass, and its tiles in
  // Morton order.
  std::vector<std::uint32_t> axis_bits_;
  std::int32_t axis_extent_[3] = {0, 0, 0};
  std::int64_t tile_mult_[3] = {1, 1, 1};  // tiles per step along each axis, this pass
  std::vector<std::uint64_t> tile_order_;

  std::size_t share_bytes_ = 0;
  std::size_t scratch_bytes_ = 0;
  std::size_t tree_cap_bytes_ = 0;
  std::size_t peak_tree_bytes_ = 0;
  std::size_t peak_used_tree_bytes_ = 0;
  bool saturated_ = false;
  std::size_t reduce_bytes_ = 0;            // tree bytes after the last reduction
  std::uint64_t refusals_at_reduce_ = 0;
  Eigen::Vector3d reduce_vehicle_enu_m_ = Eigen::Vector3d::Zero();
  bool mission_gate_ = false;   // true once pressure has made the mission volume a hard limit
  Box mission_box_{};
  bool has_mission_ = false;
  Eigen::Vector3d vehicle_enu_m_ = Eigen::Vector3d::Zero();

  // Per-batch state of the tree walk.
  std::size_t batch_dropped_ = 0;
  std::size_t batch_dropped_occupied_ = 0;

  LabelCounts counts_;
  MapCounters counters_;
};

}  // namespace gatsbi::map
