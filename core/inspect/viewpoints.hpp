#pragma once
// Candidate viewpoints for the uninspected (BN) infrastructure voxels of the map (the paper's
// "View Point Generation"), with everything the two GTSP reductions need.
//
// Per exposed face (neighbour known free) of every BN voxel: the free voxel centres q inside the
// face's cone and distance band (with a planning margin: the cone, band and FOV are shrunk a little,
// so a viewpoint flown slightly off still passes the exact rule), the camera aimed at the face
// centre as the mount allows (the half-FOV condition checked), not blacklisted, known free with
// clearance (map.isKnownFree(q, vehicle radius + margin)) and with line of sight under THE rule
// (checkFaceView against the map, unknown space blocking). At most max_per_face are kept, spread by
// farthest-point sampling: first the one nearest the ideal point (normal, middle of the band), then
// each next the one farthest from those kept; ties go to the first in the fixed enumeration order
// (normal distance, then the two lateral axes ascending). Only the picked ones are verified (lazy
// verification gives exactly FPS over the valid set), so occlusion tests stay near cap per face.
// A face with no valid voxel centre tries the other points of the half-voxel lattice the same way
// (half_voxel_fallback): a face seen only from a thin shell, between an arch and its deck, often
// has valid positions only off the centres.
//
// Covering: after all voxels, a second pass finds for every kept position every other (voxel, face)
// it inspects; the pairs of a position are grouped into shots (one picture each: a pose and the
// faces it inspects under the rule), which become the covering vertices.
//
// Anytime: begin() takes a snapshot of the BN voxels; step(budget) works voxel by voxel (a voxel
// always completes once started) through the phases candidates -> coverage -> shots -> done and
// resumes where it stopped. The map must not change between begin() and the end of the run.
// Memory: everything is allocated in the constructor for CandidateConfig's capacities; begin() and
// step() do not allocate. Overflow of any capacity is rejected and counted (CandidateCounters).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/exec/budget.hpp"
#include "core/inspect/camera.hpp"
#include "core/inspect/view.hpp"
#include "core/map/semantic_map.hpp"

namespace gatsbi::inspect {

// A viewpoint position is a free voxel centre, or a point of the half-voxel lattice (the centre
// moved by half a voxel along some axes: a face centre, an edge midpoint or a corner of the grid).
// Its key is the voxel index packed into 48 bits and the half steps in bits 48..50 (bit 48 + a: half
// a voxel toward +a), so a voxel centre's key is its voxel's.
using PositionKey = std::uint64_t;
inline PositionKey positionKey(map::VoxelIndex v, std::uint8_t half_steps = 0) {
  return (static_cast<PositionKey>(half_steps & 7u) << 48) |
         (static_cast<PositionKey>(static_cast<std::uint16_t>(v.i + map::kKeyOffset)) << 32) |
         (static_cast<PositionKey>(static_cast<std::uint16_t>(v.j + map::kKeyOffset)) << 16) |
         static_cast<PositionKey>(static_cast<std::uint16_t>(v.k + map::kKeyOffset));
}
inline std::uint8_t halfStepsOfKey(PositionKey key) { return static_cast<std::uint8_t>((key >> 48) & 7u); }
// A blacklist entry for all seven half-lattice points of a voxel (bit 51): one of them proven
// unreachable, its neighbours half a voxel away in the same tight spot are not tried one by one.
inline PositionKey halfLatticeBlockKey(PositionKey key) { return (key & ((PositionKey{1} << 48) - 1)) | (PositionKey{1} << 51); }
// A polar position (polar_fallback) is off every lattice: a point on a face's own sample set
// (distances across the band times directions in the cone, as the SITL's inspectability check
// samples them). Its key is the face's voxel in the low 48 bits, bit 52, the face in bits 53..55
// and the sample in bits 56..63 (0..254; 255 is the block entry of all the face's samples).
inline constexpr PositionKey kPolarBit = PositionKey{1} << 52;
inline constexpr std::uint32_t kPolarBlockSample = 255;
inline PositionKey polarKey(map::VoxelIndex v, int face, std::uint32_t sample) {
  return positionKey(v) | kPolarBit | (static_cast<PositionKey>(face & 7) << 53) | (static_cast<PositionKey>(sample & 0xFFu) << 56);
}
inline bool isPolarKey(PositionKey key) { return (key & kPolarBit) != 0; }
// The blacklist entry that stands for a tight spot's neighbours: all half-lattice points of the
// voxel, or all polar samples of the face; 0 for a voxel centre (it stands for itself).
inline PositionKey neighbourhoodBlockKey(PositionKey key) {
  if (isPolarKey(key)) return (key & ~(PositionKey{0xFF} << 56)) | (PositionKey{kPolarBlockSample} << 56);
  if (halfStepsOfKey(key) != 0) return halfLatticeBlockKey(key);
  return 0;
}
// The block of kRegionVoxels^3 voxels a voxel lies in (rounded down, negative indices too): the
// unit the blacklist gives up pockets in.
inline constexpr std::int32_t kRegionVoxels = 4;
inline map::VoxelIndex regionOf(map::VoxelIndex v) {
  auto down = [](std::int32_t i) { return i >= 0 ? i / kRegionVoxels : -((-i + kRegionVoxels - 1) / kRegionVoxels); };
  return {down(v.i), down(v.j), down(v.k)};
}
// The blacklist entry for every face's polar samples inside one block (bits 51 and 52), from the
// voxel a sample lies in. A polar sample no path reaches sits in a pocket (inside a covered
// bridge, behind a truss) where the samples of the faces around it have no path either; the
// face's own block entry alone lets the next face's be tried, and each try costs a leg plan that
// fails.
inline PositionKey polarRegionKey(map::VoxelIndex containing) {
  return positionKey(regionOf(containing)) | (PositionKey{1} << 51) | kPolarBit;
}
// The same block's entry for every lattice position (voxel centres and half-lattice points) in it
// (bit 53 without bit 52: no polar or half-lattice key has that). The mission blacklists it when
// two of the block's lattice stops have been proven to have no path (a pocket the LiDAR saw into
// through gaps the vehicle does not fit: the space under an arch bridge's deck), so that the
// block's other lattice points are not tried one failing leg at a time.
inline PositionKey latticeRegionKey(map::VoxelIndex containing) { return positionKey(regionOf(containing)) | (PositionKey{1} << 53); }
// The position: the voxel's centre moved half a voxel along each axis whose bit is set.
inline Eigen::Vector3d positionOf(map::VoxelIndex v, std::uint8_t half_steps, double resolution_m) {
  Eigen::Vector3d q = map::centerOf(v, resolution_m);
  for (int a = 0; a < 3; ++a)
    if (half_steps & (1u << a)) q[a] += 0.5 * resolution_m;
  return q;
}
inline map::VoxelIndex voxelOfKey(PositionKey key) {
  return {static_cast<std::int32_t>((key >> 32) & 0xFFFF) - map::kKeyOffset, static_cast<std::int32_t>((key >> 16) & 0xFFFF) - map::kKeyOffset,
          static_cast<std::int32_t>(key & 0xFFFF) - map::kKeyOffset};
}

// The polar sample set of face `face` (polar_fallback), in sample order: fn(sample, q_m) for
// each of at most kPolarDistances distances across plan_view's band with margin_position_m taken
// off both ends (pulled in by 1 mm; half a voxel apart or more, both ends included) times the
// normal and kPolarRings rings of kPolarRingAzimuths x ring directions, in the cone left at that
// distance once asin(margin_position_m / d) is taken off (x 0.999). Sample numbers run on
// through skipped directions, so a number always names the same point.
inline constexpr int kPolarDistances = 13, kPolarRings = 2, kPolarRingAzimuths = 6;
inline constexpr int kPolarDirections = 1 + kPolarRingAzimuths * kPolarRings * (kPolarRings + 1) / 2;
inline constexpr int kPolarSamplesMax = kPolarDistances * kPolarDirections;
static_assert(kPolarSamplesMax < 255, "a sample number fits 8 bits, 255 is the block entry");
template <class Fn>
void forEachPolarSample(const FaceRef& face, const ViewModel& plan_view, double margin_position_m, double resolution_m, Fn&& fn) {
  const double t = margin_position_m > 0 ? margin_position_m : 0.0;
  const double lo = plan_view.min_m + t + 1e-3, hi = plan_view.max_m - t - 1e-3;
  if (!(hi >= lo)) return;
  const double step = std::max(0.5 * resolution_m, (hi - lo) / (kPolarDistances - 1));
  const int a = faceAxis(face.face);
  const Eigen::Vector3d n = faceNormal(face.face);
  Eigen::Vector3d t1 = Eigen::Vector3d::Zero(), t2 = Eigen::Vector3d::Zero();
  t1[(a + 1) % 3] = 1.0;
  t2[(a + 2) % 3] = 1.0;
  const Eigen::Vector3d centre = faceCentre(face, resolution_m);
  std::uint32_t sample = 0;
  for (int di = 0; di < kPolarDistances; ++di) {
    const double d = di == kPolarDistances - 1 || lo + di * step >= hi ? hi : lo + di * step;
    const double margin = t > 0 ? (d > t ? std::asin(t / d) : std::numbers::pi / 2) : 0.0;
    const double cone = 0.999 * (plan_view.cone_rad - margin);
    for (int q = 0; q <= kPolarRings; ++q) {
      const int m = q == 0 ? 1 : q * kPolarRingAzimuths;
      const double theta = cone * q / kPolarRings;
      for (int k = 0; k < m; ++k, ++sample) {
        if (q > 0 && !(cone > 0)) continue;
        const double phi = 2.0 * std::numbers::pi * k / m;
        fn(sample, Eigen::Vector3d(centre + d * (std::cos(theta) * n + std::sin(theta) * (std::cos(phi) * t1 + std::sin(phi) * t2))));
      }
    }
    if (d >= hi) break;
  }
}

// Fixed-capacity set of position keys (open addressing, no allocation after construction).
class KeySet {
 public:
  explicit KeySet(std::size_t capacity);
  bool insert(PositionKey key);  // false when full (counted in rejected())
  bool contains(PositionKey key) const;
  void clear();
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  std::uint64_t rejected() const { return rejected_; }

 private:
  std::size_t slotOf(PositionKey key) const;
  std::vector<PositionKey> slots_;  // kEmptyKey marks a free slot
  std::size_t mask_ = 0;
  std::size_t capacity_ = 0;
  std::size_t size_ = 0;
  std::uint64_t rejected_ = 0;
};

// Viewpoint positions proven unreachable (e.g. no collision-free path): never offered again.
class ViewpointBlacklist {
 public:
  explicit ViewpointBlacklist(std::size_t capacity = 4096) : keys_(capacity) {}
  bool add(PositionKey key) { return keys_.insert(key); }
  bool contains(PositionKey key) const { return keys_.contains(key); }
  void clear() { keys_.clear(); }
  std::size_t size() const { return keys_.size(); }
  std::uint64_t rejected() const { return keys_.rejected(); }

 private:
  KeySet keys_;
};

struct CandidateConfig {
  double resolution_m = 1.0;  // must equal the map's
  ViewModel view;
  CameraModel camera;
  double clearance_m = 1.1;       // vehicle.radius_m + vehicle.safety_margin_m
  double reach_clearance_m = 1.1; // from voxels a surface runs into: vehicle.radius_m + vehicle.reach_margin_m
  std::int32_t max_per_face = 32; // planner.max_viewpoints_per_face
  // A face no voxel centre can inspect tries the half-voxel lattice (8 times the points) before it
  // counts as uninspectable: a face seen only from a thin shell (between an arch and its deck, a
  // deck and a roof) often has its only valid positions off the centres. Off by default: those
  // positions are in tight spots, and in clutter the legs to them fail (core/inspect/README.md).
  bool half_voxel_fallback = false;  // planner.half_voxel_viewpoints
  // A face no lattice point can inspect, for want of a place between mapped surfaces, tries its
  // own polar samples last: distances across the band (at most 13, 0.5 voxel apart) times the
  // cone's normal and two rings of 6 and 12 directions, each aimed straight at the face centre.
  // The SITL's inspectability check samples the same way, so a face it finds inspectable only
  // off the lattice gets a viewpoint too.
  bool polar_fallback = true;  // planner.polar_viewpoints
  // Polar candidates kept per face (and max_per_face): each kept one is an off-centre position the
  // coverage pass tries against every face, and a vertex of the instance.
  std::int32_t max_polar_per_face = 4;
  // Planning margin: candidates satisfy the rule shrunk by these (and so the exact rule too). The
  // flown position's error is margin_position_m's; these cover what is left, the pose estimate
  // against the truth (in the SITL: at most 0.014 m and 0.27 deg) and rounding.
  double margin_distance_m = 0.02;
  double margin_cone_rad = degToRad(0.5);
  double margin_fov_rad = degToRad(0.5);
  // How far off its viewpoint the camera may be when the picture is taken (the executive's capture
  // tolerance): the band shrinks by it and the cone and FOV by asin(margin / distance) more, so a
  // picture from anywhere in that ball still passes the exact rule.
  double margin_position_m = 0.0;
  // The view candidates are planned with: `view` shrunk by the three margins above.
  ViewModel planView() const { return view.shrunk(margin_distance_m, margin_cone_rad, margin_fov_rad); }
  UnknownSpace unknown = UnknownSpace::kBlocks;  // line of sight through unknown space
  bool coverage = true;           // run the coverage pass and build shots (the covering variant)
  // Only BN voxels inside the box of this half-size around the vehicle (0: the whole map).
  double horizon_m = 0.0;
  // Capacities (0: derived as noted).
  std::size_t max_voxels = 4096;
  std::size_t max_faces = 0;          // 3 * max_voxels
  std::size_t max_candidates = 0;     // min(max_faces * max_per_face, 1 << 17): kept (viewpoint, face) pairs
  std::size_t max_positions = 1 << 16;
  std::size_t max_cover_pairs = 1 << 17;
  std::size_t max_shots = 1 << 16;
  std::size_t max_shot_members = 0;   // 2 * (max_candidates + max_cover_pairs)
  std::size_t max_cells_per_face = 1 << 14;  // cone/band cells examined per face
  // Observation stops (covering variant only; observe_per_voxel 0 turns them off). A BN voxel with
  // no candidate because the space in front of a face is unmapped (a target cell there, at the
  // band's middle, end or start, has unknown but no occupied voxels within the clearance) gets up to
  // observe_per_voxel LiDAR observation positions: voxel centres known free with clearance, at
  // observe_ranges_m from the target, the ray to it within +-observe_max_elevation_rad of the
  // horizontal (an upright VLP-16 sees +-15 deg), through no occupied voxel, and going on to a known
  // occupied voxel or the ground (ground_z_m) within observe_range_m of the sensor: a scan from
  // there returns along that ray and so maps the target cell. Positions in the observed set given
  // to begin() are not offered again (each is flown once).
  std::int32_t observe_per_voxel = 0;
  std::int32_t observe_max_voxels = 32;  // per run, the voxels nearest the vehicle first
  double observe_max_elevation_rad = degToRad(10.0);
  double observe_ranges_m[3] = {5.0, 8.0, 11.0};
  double observe_range_m = 60.0;
  double ground_z_m = 0.0;
  std::size_t max_observations = 0;  // (position, voxel) pairs: max_voxels * observe_per_voxel
  // The voxel layer that holds the ground plane (ground_z_m) counts as occupied for the clearance
  // from the start: range noise puts ground returns on both sides of a plane lying on a voxel
  // boundary, and the map fills the layer above it voxel by voxel, so a position kept low over a
  // voxel not filled yet became a goal in collision later (truss_bridge: 6 legs a run, each
  // viewpoint blacklisted). Off: the map alone decides (the unit tests' scenes stand on z = 0).
  bool ground_layer_occupied = false;
};

// The configuration with every derived capacity (the 0s above) filled in and limits applied.
CandidateConfig normalizedConfig(const CandidateConfig& config);

// One viewpoint aimed at one face (a kept candidate, or a pair found by the coverage pass).
struct ViewPair {
  std::int32_t position = -1;  // index into positions
  std::int32_t face = -1;      // index into faces
  CameraPose pose;             // aimed at that face's centre
  float distance_m = 0.0f;
  float cone_angle_rad = 0.0f;
};

// CandidatePosition::clearance: not tested yet; known free with clearance; not, with unmapped
// space in the ball (or the ball leaves the map); not, only mapped surfaces in the ball (a squeeze).
inline constexpr std::uint8_t kClearanceUntested = 0, kClearanceFree = 1, kClearanceUnknown = 2, kClearanceSqueezed = 3,
                                 kClearanceBlocked = 4,   // not free, why not left unasked (no fallback)
                                 kClearanceNotAsked = 5;  // not free, why not asked when a face needs it (squeezedAt)

struct CandidatePosition {
  map::VoxelIndex index;
  PositionKey key = 0;
  Eigen::Vector3d q_m = Eigen::Vector3d::Zero();  // where it is (a lattice point or a polar sample)
  std::uint8_t clearance = 0;  // kClearance*: known free with clearance, or why not
  bool kept = false;           // kept by at least one face
  std::int32_t shot_begin = 0;
  std::int32_t shot_count = 0;
};

struct FaceCandidates {
  FaceRef ref;
  std::int32_t voxel = -1;       // index into voxels
  std::int32_t pair_begin = 0;   // kept candidates: pairs [pair_begin, pair_begin + pair_count)
  std::int32_t pair_count = 0;
  std::int32_t cells = 0;        // cone/band cells passing the geometry (before clearance, occlusion)
};

struct VoxelCandidates {
  map::VoxelIndex index;
  std::uint8_t exposed_faces = 0;
  std::int32_t face_begin = 0;
  std::int32_t face_count = 0;
  bool processed = false;         // candidates pass done for this voxel
  std::int32_t candidates = 0;    // kept candidates over its faces (0 once processed: uninspectable)
  std::int32_t shot_begin = 0;    // shots covering it: shotsOfVoxel()
  std::int32_t shot_count = 0;
};

// One picture: a pose at a kept position and the pairs (faces) it inspects under the rule.
struct Shot {
  std::int32_t position = -1;
  CameraPose pose;
  std::int32_t member_begin = 0;  // shotMembers(): pair indices
  std::int32_t member_count = 0;
  std::int32_t voxel_begin = 0;   // shotVoxels(): distinct voxel indices
  std::int32_t voxel_count = 0;
  bool observe = false;           // an observation stop: no picture, its voxels get mapped from there
};

struct CandidateCounters {
  std::uint64_t voxels = 0;
  std::uint64_t skipped_voxels = 0;     // in begin()'s skip_voxels
  std::uint64_t faces = 0;
  std::uint64_t cells = 0;              // cone/band cells examined
  std::uint64_t cells_geometric = 0;    // passing distance, cone and FOV (with margin)
  std::uint64_t blacklisted = 0;
  std::uint64_t verified = 0;           // clearance + occlusion tests made
  std::uint64_t clearance_failed = 0;
  std::uint64_t occluded = 0;
  std::uint64_t kept = 0;
  std::uint64_t half_voxel_faces = 0;   // faces that fell back to the half-voxel lattice
  std::uint64_t half_voxel_kept = 0;    // candidates kept from it
  std::uint64_t half_voxel_skipped = 0; // faces with no centre left to the LiDAR (unmapped space in front)
  std::uint64_t polar_faces = 0;        // faces that fell back to their polar samples
  std::uint64_t polar_kept = 0;         // candidates kept from them
  std::uint64_t uninspectable_voxels = 0;
  std::uint64_t cover_pairs = 0;
  std::uint64_t shots = 0;
  std::uint64_t observe_voxels = 0;     // uninspectable voxels given observation positions
  std::uint64_t observe_shots = 0;      // observation stops (one per distinct position)
  std::uint64_t observe_overflow = 0;
  // Overflow (rejected and counted):
  std::uint64_t voxels_truncated = 0;   // the BN query filled max_voxels (more may exist)
  std::uint64_t faces_overflow = 0;
  std::uint64_t cells_overflow = 0;
  std::uint64_t positions_overflow = 0;
  std::uint64_t candidates_overflow = 0;
  std::uint64_t cover_pairs_overflow = 0;
  std::uint64_t shots_overflow = 0;
};

enum class GeneratorPhase : std::uint8_t { kIdle = 0, kCandidates, kCoverage, kShots, kObserve, kDone };
enum class BeginStatus : std::uint8_t { kOk = 0, kResolutionMismatch, kBadConfig };

class ViewpointGenerator {
 public:
  explicit ViewpointGenerator(const CandidateConfig& config);

  const CandidateConfig& config() const { return config_; }
  // Polar fallback at run time (only with config.polar_fallback; on from construction when that is
  // set): off, the generator offers what it would without it. Set between runs, not within one.
  void setPolarEnabled(bool on) { polar_on_ = on && config_.polar_fallback; }
  bool polarEnabled() const { return polar_on_; }
  // Snapshot of the BN voxels (within the horizon of the vehicle); forgets the previous run.
  // observed: positions already flown to as observation stops (not offered again); skip_voxels:
  // BN voxels (keyed by positionKey of their index) left out, e.g. given up after missed pictures.
  BeginStatus begin(const map::SemanticMap& map, const Eigen::Vector3d& vehicle_enu_m, const ViewpointBlacklist* blacklist = nullptr,
                    const KeySet* observed = nullptr, const KeySet* skip_voxels = nullptr);
  // Works until the budget is exhausted or the run is done (then returns kDone). Charges one work
  // unit per cell examined and per occupancy lookup; polls the budget before each voxel / position.
  GeneratorPhase step(exec::Budget& budget);
  GeneratorPhase phase() const { return phase_; }
  bool done() const { return phase_ == GeneratorPhase::kDone; }

  // --- results (valid for the processed part at any time) ---
  std::span<const VoxelCandidates> voxels() const { return {voxels_.data(), voxel_n_}; }
  std::span<const FaceCandidates> faces() const { return {faces_.data(), face_n_}; }
  std::span<const ViewPair> pairs() const { return {pairs_.data(), pair_n_}; }
  std::size_t keptPairCount() const { return kept_n_; }  // pairs [0, keptPairCount()) are kept candidates
  std::span<const CandidatePosition> positions() const { return {positions_.data(), position_n_}; }
  std::span<const Shot> shots() const { return {shots_.data(), shot_n_}; }
  std::span<const std::int32_t> shotMembers(const Shot& s) const { return {shot_members_.data() + s.member_begin, static_cast<std::size_t>(s.member_count)}; }
  std::span<const std::int32_t> shotVoxels(const Shot& s) const { return {shot_voxels_.data() + s.voxel_begin, static_cast<std::size_t>(s.voxel_count)}; }
  std::span<const std::int32_t> shotsOfVoxel(const VoxelCandidates& v) const { return {voxel_shots_.data() + v.shot_begin, static_cast<std::size_t>(v.shot_count)}; }
  // A shot containing kept pair p (-1 before the shots phase or if none was stored).
  std::int32_t homeShot(std::int32_t pair) const { return pair >= 0 && static_cast<std::size_t>(pair) < kept_n_ ? home_shot_[static_cast<std::size_t>(pair)] : -1; }
  Eigen::Vector3d positionEnuM(std::int32_t position) const { return positions_[static_cast<std::size_t>(position)].q_m; }
  std::optional<std::int32_t> findPosition(PositionKey key) const;
  const CandidateCounters& counters() const { return counters_; }
  // Heap taken at construction (all of it; nothing is allocated later).
  std::size_t memoryBytes() const;
  // Voxels processed with no candidate at all: uninspectable from the current map.
  std::size_t uninspectableCount() const { return static_cast<std::size_t>(counters_.uninspectable_voxels); }

 private:
  struct Cell {
    map::VoxelIndex index;
    PositionKey key = 0;
    Eigen::Vector3d q_m;
    CameraPose pose;
    ViewCheck check;
    double mind2 = 0.0;
    std::uint8_t state = 0;  // 0 open, 1 rejected, 2 picked
  };
  struct HeapEntry {
    double key;
    std::int32_t cell;
  };

  // Where a face's cells come from: the voxel centres, the half-voxel lattice's other points, or
  // the face's own polar samples.
  enum class Lattice : std::uint8_t { kCentres, kHalf, kPolar };
  // Cells of the face's cone/band box that pass the geometry: voxel centres, or (kHalf) the
  // half-voxel lattice's other points.
  std::size_t enumerateCells(const FaceRef& face, bool for_coverage, Lattice lattice);
  // The face's polar samples that pass the geometry with the margins (kPolar).
  std::size_t enumeratePolarCells(const FaceRef& face);
  // One position for face f (a lattice point or a polar sample, in voxel v): aimed at the face
  // centre, kept in cells_ at n if it passes the geometry with the margins and is not blacklisted
  // (for_coverage: is a kept position); cells_overflow counts a full table.
  void offerCell(const FaceRef& face, const Eigen::Vector3d& centre, map::VoxelIndex v, PositionKey key, const Eigen::Vector3d& q_m,
                 bool for_coverage, std::size_t& n);
  // Blacklisted: the key, its voxel centre (half-lattice points) or its neighbourhood entry.
  bool blacklisted(PositionKey key, map::VoxelIndex v) const;
  // Kept off-centre positions that inspect face f (the coverage pass's half-lattice part).
  void coverageOffCentre(std::int32_t f);
  void addCoverPair(std::int32_t position, std::int32_t face, const CameraPose& pose, const ViewCheck& chk);
  void candidatesForVoxel(std::size_t v);
  void candidatesForFace(std::size_t f);
  // One lattice's selection for face f; true when it kept nothing and a finer lattice may help (no
  // cell passed the geometry, or one failed the clearance only on mapped surfaces).
  bool candidatesOnLattice(std::size_t f, Lattice lattice);
  void coverageForVoxel(std::size_t v);
  bool prepareShots();
  void shotsForPosition(std::size_t p);
  void finishShots();
  void orderObservations();
  void observeVoxel(std::size_t v);
  void finishObservations();
  // Occupied / unknown voxels meeting the clearance ball at p (like SemanticMap::isKnownFree).
  void clearanceState(const Eigen::Vector3d& p, int& occupied, int& unknown);
  bool rayOpen(const Eigen::Vector3d& from, const Eigen::Vector3d& to);       // no occupied voxel on it
  bool rayReturns(const Eigen::Vector3d& from, const Eigen::Vector3d& dir, double range_m);  // meets a surface
  // The LiDAR at sensor maps target: in its field, through no occupied voxel, returning beyond.
  bool observes(const Eigen::Vector3d& sensor, const Eigen::Vector3d& target);
  // Position table.
  std::int32_t lookupPosition(PositionKey key) const;
  std::int32_t insertPosition(map::VoxelIndex index, PositionKey key, const Eigen::Vector3d& q_m);
  // The height the clearance is kept from: the top of the ground's voxel layer
  // (ground_layer_occupied) or the ground plane itself.
  double groundFloorZ() const;
  bool clearanceOk(std::int32_t position);
  // A position not free for mapped surfaces only (kClearanceSqueezed), asked once a face found no
  // candidate and a finer lattice may follow: most positions that fail the clearance belong to faces
  // that keep another, or to polar samples (the last lattice), and asking each cost twice the test.
  bool squeezedAt(std::int32_t position);
  bool lineOfSight(const FaceRef& face, const Eigen::Vector3d& q_m);
  bool fovOk(const CameraPose& pose, std::int32_t position, std::int32_t face) const;
  double positionMarginRad(double distance_m) const;        // asin(margin_position_m / distance)
  bool withinPositionMargin(const ViewCheck& chk) const;    // the check still passes from the whole ball
  void charge(std::uint64_t units) { work_ += units; }

  CandidateConfig config_;
  bool polar_on_ = false;  // setPolarEnabled
  ViewModel plan_view_;
  double res_m_ = 1.0;
  const map::SemanticMap* map_ = nullptr;
  const ViewpointBlacklist* blacklist_ = nullptr;
  const KeySet* observed_ = nullptr;
  GeneratorPhase phase_ = GeneratorPhase::kIdle;
  std::size_t cursor_ = 0;
  std::uint64_t work_ = 0;
  std::uint64_t clearance_cost_ = 1;

  std::vector<map::InfraVoxel> infra_;
  std::vector<VoxelCandidates> voxels_;
  std::size_t voxel_n_ = 0;
  std::vector<FaceCandidates> faces_;
  std::size_t face_n_ = 0;
  std::vector<ViewPair> pairs_;
  std::size_t pair_n_ = 0;
  std::size_t kept_n_ = 0;
  std::size_t max_kept_ = 0;
  std::vector<CandidatePosition> positions_;
  std::size_t position_n_ = 0;
  std::vector<std::int32_t> position_slots_;
  std::size_t position_mask_ = 0;
  std::vector<Shot> shots_;
  std::size_t shot_n_ = 0;
  std::vector<std::int32_t> shot_members_;
  std::size_t shot_member_n_ = 0;
  std::vector<std::int32_t> shot_voxels_;
  std::size_t shot_voxel_n_ = 0;
  std::vector<std::int32_t> voxel_shots_;
  std::vector<std::int32_t> home_shot_;
  // Scratch.
  std::vector<Cell> cells_;
  std::vector<HeapEntry> heap_;
  std::vector<std::int32_t> pos_pair_start_;  // CSR position -> pairs (shots phase)
  std::vector<std::int32_t> pos_pairs_;
  std::vector<std::int32_t> group_;           // pairs of one position
  std::vector<std::uint8_t> assigned_;
  std::vector<std::int32_t> stamp_;           // per voxel, for distinct voxel lists
  std::vector<std::int32_t> off_centre_kept_;  // kept positions off the voxel centres
  std::size_t off_centre_n_ = 0;
  struct ObservePair {
    std::int32_t position;
    std::int32_t voxel;
  };
  std::vector<ObservePair> observe_pairs_;
  std::size_t observe_n_ = 0;
  std::vector<std::int32_t> observe_chosen_;  // distinct positions chosen this run (tried first: shared stops)
  std::size_t observe_chosen_n_ = 0;
  std::vector<std::int32_t> observe_order_;  // uninspectable voxels, nearest the vehicle first
  std::size_t observe_order_n_ = 0;
  Eigen::Vector3d vehicle_enu_m_ = Eigen::Vector3d::Zero();
  CandidateCounters counters_;
};

}  // namespace gatsbi::inspect
