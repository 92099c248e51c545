#include "core/inspect/viewpoints.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <limits>

namespace gatsbi::inspect {
namespace {

constexpr PositionKey kEmptyKey = ~PositionKey{0};

std::size_t pow2AtLeast(std::size_t n) {
  std::size_t p = 16;
  while (p < n) p <<= 1;
  return p;
}

std::size_t hashKey(PositionKey key) { return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 17); }

// Max-heap order: larger key first, then the lower cell index (the first in enumeration order).
struct HeapLess {
  template <class E>
  bool operator()(const E& a, const E& b) const {
    return a.key < b.key || (a.key == b.key && a.cell > b.cell);
  }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// KeySet

KeySet::KeySet(std::size_t capacity) : capacity_(capacity) {
  slots_.assign(pow2AtLeast(2 * capacity + 1), kEmptyKey);
  mask_ = slots_.size() - 1;
}

std::size_t KeySet::slotOf(PositionKey key) const {
  std::size_t s = hashKey(key) & mask_;
  while (slots_[s] != kEmptyKey && slots_[s] != key) s = (s + 1) & mask_;
  return s;
}

bool KeySet::insert(PositionKey key) {
  if (key == kEmptyKey) return false;
  const std::size_t s = slotOf(key);
  if (slots_[s] == key) return true;
  if (size_ >= capacity_) {
    ++rejected_;
    return false;
  }
  slots_[s] = key;
  ++size_;
  return true;
}

bool KeySet::contains(PositionKey key) const { return key != kEmptyKey && slots_[slotOf(key)] == key; }

void KeySet::clear() {
  std::fill(slots_.begin(), slots_.end(), kEmptyKey);
  size_ = 0;
}

// ---------------------------------------------------------------------------------------------
// ViewpointGenerator: construction

CandidateConfig normalizedConfig(const CandidateConfig& config) {
  CandidateConfig c = config;
  c.max_per_face = std::max<std::int32_t>(c.max_per_face, 1);
  c.max_polar_per_face = std::max<std::int32_t>(c.max_polar_per_face, 1);
  c.max_voxels = std::max<std::size_t>(c.max_voxels, 1);
  if (c.max_faces == 0) c.max_faces = 3 * c.max_voxels;
  if (c.max_candidates == 0) c.max_candidates = std::min<std::size_t>(c.max_faces * static_cast<std::size_t>(c.max_per_face), std::size_t{1} << 17);
  c.max_positions = std::max<std::size_t>(c.max_positions, 1);
  c.max_shots = std::max<std::size_t>(c.max_shots, 1);
  if (c.max_shot_members == 0) c.max_shot_members = 2 * (c.max_candidates + c.max_cover_pairs);
  c.max_cells_per_face = std::max<std::size_t>(c.max_cells_per_face, 1);
  c.observe_per_voxel = std::clamp<std::int32_t>(c.observe_per_voxel, 0, 16);
  if (c.max_observations == 0) c.max_observations = c.max_voxels * static_cast<std::size_t>(c.observe_per_voxel);
  if (!c.coverage) c.observe_per_voxel = 0;
  return c;
}

ViewpointGenerator::ViewpointGenerator(const CandidateConfig& config) : config_(normalizedConfig(config)), polar_on_(config_.polar_fallback) {
  res_m_ = config_.resolution_m;
  plan_view_ = config_.planView();

  // Cells of one face's cone/band box, from the geometry (capped by max_cells_per_face).
  std::size_t cells = 1;
  if (res_m_ > 0 && std::isfinite(res_m_) && plan_view_.valid()) {
    const double lateral = plan_view_.max_m * std::sin(plan_view_.cone_rad);
    const double depth = plan_view_.max_m - plan_view_.min_m * std::cos(plan_view_.cone_rad);
    // The half-voxel lattice has twice the points per axis.
    const double div = config_.half_voxel_fallback ? 2.0 : 1.0;
    const double n_lat = std::floor(2.0 * lateral * div / res_m_) + 2.0, n_dep = std::floor(depth * div / res_m_) + 2.0;
    cells = static_cast<std::size_t>(std::min(n_lat * n_lat * n_dep, static_cast<double>(config_.max_cells_per_face)));
    const double c_vox = std::ceil(2.0 * config_.clearance_m / res_m_) + 1.0;
    clearance_cost_ = static_cast<std::uint64_t>(std::min(c_vox * c_vox * c_vox, 1e9));
  }
  cells = std::max<std::size_t>(cells, config_.polar_fallback ? std::size_t{kPolarSamplesMax} : std::size_t{1});
  max_kept_ = config_.max_candidates;

  infra_.reserve(config_.max_voxels);
  voxels_.resize(config_.max_voxels);
  faces_.resize(config_.max_faces);
  pairs_.resize(max_kept_ + config_.max_cover_pairs);
  positions_.resize(config_.max_positions);
  position_slots_.assign(pow2AtLeast(2 * config_.max_positions + 1), -1);
  position_mask_ = position_slots_.size() - 1;
  shots_.resize(config_.max_shots);
  shot_members_.resize(config_.max_shot_members);
  shot_voxels_.resize(config_.max_shot_members);
  voxel_shots_.resize(config_.max_shot_members);
  home_shot_.assign(max_kept_, -1);
  cells_.resize(cells);
  heap_.reserve(cells);
  pos_pair_start_.assign(config_.max_positions + 1, 0);
  pos_pairs_.assign(pairs_.size(), 0);
  assigned_.assign(pairs_.size(), 0);
  stamp_.assign(config_.max_voxels, -1);
  off_centre_kept_.resize(config_.half_voxel_fallback || config_.polar_fallback ? std::min<std::size_t>(config_.max_positions, 4096) : 0);
  observe_pairs_.resize(config_.max_observations);
  observe_order_.resize(config_.observe_per_voxel > 0 ? config_.max_voxels : 0);
  observe_chosen_.resize(config_.observe_per_voxel > 0 ? 256 : 0);
}

BeginStatus ViewpointGenerator::begin(const map::SemanticMap& map, const Eigen::Vector3d& vehicle_enu_m, const ViewpointBlacklist* blacklist,
                                      const KeySet* observed, const KeySet* skip_voxels) {
  phase_ = GeneratorPhase::kIdle;
  voxel_n_ = face_n_ = pair_n_ = kept_n_ = position_n_ = shot_n_ = shot_member_n_ = shot_voxel_n_ = observe_n_ = 0;
  observed_ = observed;
  observe_chosen_n_ = 0;
  off_centre_n_ = 0;
  vehicle_enu_m_ = vehicle_enu_m.allFinite() ? vehicle_enu_m : Eigen::Vector3d::Zero();
  std::fill(position_slots_.begin(), position_slots_.end(), -1);
  counters_ = CandidateCounters{};
  cursor_ = 0;
  work_ = 0;
  map_ = nullptr;
  if (!plan_view_.valid() || !config_.view.valid() || !(res_m_ > 0) || !std::isfinite(config_.clearance_m) || config_.clearance_m < 0) {
    return BeginStatus::kBadConfig;
  }
  if (std::fabs(map.resolutionM() - res_m_) > 1e-9 * res_m_) return BeginStatus::kResolutionMismatch;
  map_ = &map;
  blacklist_ = blacklist;

  map::InfraQuery q;
  q.uninspected_only = true;
  q.require_exposed = true;
  q.exposure = map::FaceExposure::kNeighbourKnownFree;
  q.max_voxels = config_.max_voxels;
  if (config_.horizon_m > 0 && vehicle_enu_m.allFinite()) {
    q.region_enu_m = map::AabbEnu{vehicle_enu_m - Eigen::Vector3d::Constant(config_.horizon_m),
                                  vehicle_enu_m + Eigen::Vector3d::Constant(config_.horizon_m)};
  }
  infra_.clear();
  const std::size_t got = map.infrastructureVoxels(q, infra_);
  if (got >= config_.max_voxels) counters_.voxels_truncated = 1;
  for (const map::InfraVoxel& iv : infra_) {
    if (voxel_n_ >= voxels_.size()) break;
    if (skip_voxels != nullptr && skip_voxels->contains(positionKey(iv.index))) {
      ++counters_.skipped_voxels;
      continue;
    }
    VoxelCandidates& v = voxels_[voxel_n_];
    v = VoxelCandidates{};
    v.index = iv.index;
    v.exposed_faces = iv.exposed_faces;
    v.face_begin = static_cast<std::int32_t>(face_n_);
    for (int f = 0; f < 6; ++f) {
      if (!(iv.exposed_faces & (1u << f))) continue;
      if (face_n_ >= faces_.size()) {
        ++counters_.faces_overflow;
        continue;
      }
      FaceCandidates& fc = faces_[face_n_++];
      fc = FaceCandidates{};
      fc.ref = FaceRef{iv.index, static_cast<map::Face>(f)};
      fc.voxel = static_cast<std::int32_t>(voxel_n_);
    }
    v.face_count = static_cast<std::int32_t>(face_n_) - v.face_begin;
    ++voxel_n_;
  }
  counters_.voxels = voxel_n_;
  counters_.faces = face_n_;
  phase_ = GeneratorPhase::kCandidates;
  return BeginStatus::kOk;
}

// ---------------------------------------------------------------------------------------------
// The run

GeneratorPhase ViewpointGenerator::step(exec::Budget& budget) {
  if (map_ == nullptr) return phase_;
  bool first = true;  // every call makes progress on at least one unit
  auto stop = [&]() {
    budget.charge(work_);
    work_ = 0;
    if (first) {
      first = false;
      return false;
    }
    return budget.exhausted();
  };
  while (phase_ != GeneratorPhase::kDone && phase_ != GeneratorPhase::kIdle) {
    if (phase_ == GeneratorPhase::kCandidates) {
      if (cursor_ >= voxel_n_) {
        phase_ = config_.coverage ? GeneratorPhase::kCoverage : GeneratorPhase::kDone;
        cursor_ = 0;
        continue;
      }
      if (stop()) break;
      candidatesForVoxel(cursor_++);
    } else if (phase_ == GeneratorPhase::kCoverage) {
      if (cursor_ >= voxel_n_) {
        phase_ = GeneratorPhase::kShots;
        cursor_ = 0;
        if (!prepareShots()) phase_ = GeneratorPhase::kDone;
        continue;
      }
      if (stop()) break;
      coverageForVoxel(cursor_++);
    } else if (phase_ == GeneratorPhase::kShots) {
      if (cursor_ >= position_n_) {
        cursor_ = 0;
        if (config_.observe_per_voxel > 0) {
          orderObservations();
          phase_ = GeneratorPhase::kObserve;
        } else {
          finishShots();
          phase_ = GeneratorPhase::kDone;
        }
        continue;
      }
      if (stop()) break;
      shotsForPosition(cursor_++);
    } else if (phase_ == GeneratorPhase::kObserve) {
      if (cursor_ >= observe_order_n_) {
        finishObservations();
        finishShots();
        phase_ = GeneratorPhase::kDone;
        continue;
      }
      if (stop()) break;
      observeVoxel(static_cast<std::size_t>(observe_order_[cursor_++]));
    }
  }
  budget.charge(work_);
  work_ = 0;
  return phase_;
}

bool ViewpointGenerator::blacklisted(PositionKey key, map::VoxelIndex v) const {
  if (blacklist_ == nullptr) return false;
  if (blacklist_->contains(key)) return true;
  if (isPolarKey(key) ? blacklist_->contains(polarRegionKey(v)) : blacklist_->contains(latticeRegionKey(v))) return true;
  const PositionKey block = neighbourhoodBlockKey(key);
  if (block == 0) return false;
  return blacklist_->contains(block) || (halfStepsOfKey(key) != 0 && blacklist_->contains(positionKey(v)));
}

std::size_t ViewpointGenerator::enumerateCells(const FaceRef& face, bool for_coverage, Lattice lattice) {
  if (lattice == Lattice::kPolar) return enumeratePolarCells(face);
  const bool half_lattice = lattice == Lattice::kHalf;
  const int a = faceAxis(face.face), s = faceSign(face.face);
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  const Eigen::Vector3d centre = faceCentre(face, res_m_);
  const double near = plan_view_.min_m * std::cos(plan_view_.cone_rad), far = plan_view_.max_m;
  const double lateral = plan_view_.max_m * std::sin(plan_view_.cone_rad);
  // Lattice points (h / div + 0.5) r inside [lo, hi] on one axis: div 1 the voxel centres, div 2
  // the half-voxel lattice (odd h: half a voxel above the centre of voxel floor(h / 2)).
  const std::int64_t div = half_lattice ? 2 : 1;
  auto range = [&](double lo, double hi, std::int64_t& i0, std::int64_t& i1) {
    i0 = static_cast<std::int64_t>(std::ceil(static_cast<double>(div) * (lo / res_m_ - 0.5)));
    i1 = static_cast<std::int64_t>(std::floor(static_cast<double>(div) * (hi / res_m_ - 0.5)));
  };
  std::int64_t a0, a1, b0, b1, c0, c1;
  if (s > 0) range(centre[a] + near, centre[a] + far, a0, a1);
  else range(centre[a] - far, centre[a] - near, a0, a1);
  range(centre[b] - lateral, centre[b] + lateral, b0, b1);
  range(centre[c] - lateral, centre[c] + lateral, c0, c1);
  std::size_t n = 0;
  const std::int64_t count_a = a1 - a0 + 1;
  for (std::int64_t t = 0; t < count_a; ++t) {
    const std::int64_t ha = s > 0 ? a0 + t : a1 - t;  // nearest the face first
    for (std::int64_t hb = b0; hb <= b1; ++hb) {
      for (std::int64_t hc = c0; hc <= c1; ++hc) {
        std::int64_t h[3];
        h[a] = ha;
        h[b] = hb;
        h[c] = hc;
        std::int64_t idx[3];
        std::uint8_t half = 0;
        for (int k = 0; k < 3; ++k) {
          // Floor division (h may be negative); the remainder is the half step.
          idx[k] = h[k] >= 0 ? h[k] / div : -((-h[k] + div - 1) / div);
          if (h[k] - idx[k] * div != 0) half = static_cast<std::uint8_t>(half | (1u << k));
        }
        if (half_lattice && half == 0) continue;  // a voxel centre: the first pass had it
        ++counters_.cells;
        charge(1);
        if (idx[0] < map::kMinIndex || idx[0] > map::kMaxIndex || idx[1] < map::kMinIndex || idx[1] > map::kMaxIndex ||
            idx[2] < map::kMinIndex || idx[2] > map::kMaxIndex) {
          continue;
        }
        const map::VoxelIndex v{static_cast<std::int32_t>(idx[0]), static_cast<std::int32_t>(idx[1]), static_cast<std::int32_t>(idx[2])};
        offerCell(face, centre, v, positionKey(v, half), positionOf(v, half, res_m_), for_coverage, n);
      }
    }
  }
  return n;
}

std::size_t ViewpointGenerator::enumeratePolarCells(const FaceRef& face) {
  const Eigen::Vector3d centre = faceCentre(face, res_m_);
  std::size_t n_cells = 0;
  forEachPolarSample(face, plan_view_, config_.margin_position_m, res_m_, [&](std::uint32_t sample, const Eigen::Vector3d& q_m) {
    ++counters_.cells;
    charge(1);
    if (const auto idx = map::indexAt(q_m, res_m_)) offerCell(face, centre, *idx, polarKey(face.voxel, static_cast<int>(face.face), sample), q_m, false, n_cells);
  });
  return n_cells;
}

void ViewpointGenerator::offerCell(const FaceRef& face, const Eigen::Vector3d& centre, map::VoxelIndex v, PositionKey key,
                                   const Eigen::Vector3d& q_m, bool for_coverage, std::size_t& n) {
  if (!withinBandAndCone(plan_view_, res_m_, face, q_m)) return;  // before the camera is aimed
  const CameraPose pose = aimCamera(config_.camera, q_m, centre);
  const ViewCheck chk = checkViewGeometry(plan_view_, res_m_, face, q_m, pose.axis_enu);
  if (!chk.inspected() || !withinPositionMargin(chk)) return;
  ++counters_.cells_geometric;
  if (for_coverage) {
    const std::int32_t p = lookupPosition(key);
    if (p < 0 || !positions_[static_cast<std::size_t>(p)].kept) return;
  } else if (blacklisted(key, v)) {
    ++counters_.blacklisted;
    return;
  }
  if (n >= cells_.size()) {
    ++counters_.cells_overflow;
    return;
  }
  Cell& cell = cells_[n++];
  cell.index = v;
  cell.key = key;
  cell.q_m = q_m;
  cell.pose = pose;
  cell.check = chk;
  cell.mind2 = 0.0;
  cell.state = 0;
}

void ViewpointGenerator::candidatesForVoxel(std::size_t vi) {
  VoxelCandidates& v = voxels_[vi];
  std::int32_t total = 0;
  for (std::int32_t f = v.face_begin; f < v.face_begin + v.face_count; ++f) {
    candidatesForFace(static_cast<std::size_t>(f));
    total += faces_[static_cast<std::size_t>(f)].pair_count;
  }
  v.candidates = total;
  v.processed = true;
  if (total == 0) ++counters_.uninspectable_voxels;
}

void ViewpointGenerator::candidatesForFace(std::size_t fi) {
  FaceCandidates& fc = faces_[fi];
  fc.pair_begin = static_cast<std::int32_t>(kept_n_);
  fc.pair_count = 0;
  fc.cells = 0;
  bool squeezed = candidatesOnLattice(fi, Lattice::kCentres);
  // Only where the centres fail for want of a place between mapped surfaces: unmapped space in
  // front of a face is no better on a finer lattice (it waits for the LiDAR).
  if (fc.pair_count != 0 || !(config_.half_voxel_fallback || polar_on_)) return;
  if (!squeezed) {
    ++counters_.half_voxel_skipped;
    return;
  }
  if (config_.half_voxel_fallback) {
    ++counters_.half_voxel_faces;
    squeezed = candidatesOnLattice(fi, Lattice::kHalf);
    counters_.half_voxel_kept += static_cast<std::uint64_t>(fc.pair_count);
    if (fc.pair_count != 0 || !squeezed) return;
  }
  if (polar_on_) {
    ++counters_.polar_faces;
    candidatesOnLattice(fi, Lattice::kPolar);
    counters_.polar_kept += static_cast<std::uint64_t>(fc.pair_count);
  }
}

bool ViewpointGenerator::candidatesOnLattice(std::size_t fi, Lattice lattice) {
  FaceCandidates& fc = faces_[fi];
  const std::size_t n = enumerateCells(fc.ref, false, lattice);
  fc.cells += static_cast<std::int32_t>(n);
  if (n == 0) return true;
  const Eigen::Vector3d centre = faceCentre(fc.ref, res_m_);
  const Eigen::Vector3d ideal = centre + faceNormal(fc.ref.face) * (0.5 * (config_.view.min_m + config_.view.max_m));

  // Verification of one cell (clearance, then occlusion); the position enters the table.
  auto verify = [&](Cell& cell) -> std::int32_t {
    ++counters_.verified;
    std::int32_t p = lookupPosition(cell.key);
    if (p < 0) p = insertPosition(cell.index, cell.key, cell.q_m);
    if (p < 0) {
      ++counters_.positions_overflow;
      return -1;
    }
    if (!clearanceOk(p)) {
      ++counters_.clearance_failed;
      return -1;
    }
    if (!lineOfSight(fc.ref, cell.q_m)) {
      ++counters_.occluded;
      return -1;
    }
    return p;
  };
  auto pick = [&](std::size_t ci, std::int32_t p) -> bool {
    if (kept_n_ >= max_kept_) {
      ++counters_.candidates_overflow;
      return false;
    }
    Cell& cell = cells_[ci];
    cell.state = 2;
    ViewPair& pr = pairs_[kept_n_++];
    pair_n_ = kept_n_;
    pr.position = p;
    pr.face = static_cast<std::int32_t>(fi);
    pr.pose = cell.pose;
    pr.distance_m = static_cast<float>(cell.check.distance_m);
    pr.cone_angle_rad = static_cast<float>(cell.check.cone_angle_rad);
    CandidatePosition& pos = positions_[static_cast<std::size_t>(p)];
    if (!pos.kept && (halfStepsOfKey(pos.key) != 0 || isPolarKey(pos.key)) && off_centre_n_ < off_centre_kept_.size()) off_centre_kept_[off_centre_n_++] = p;
    pos.kept = true;
    ++fc.pair_count;
    ++counters_.kept;
    for (std::size_t i = 0; i < n; ++i) {
      if (cells_[i].state != 0) continue;
      const double d2 = (cells_[i].q_m - cell.q_m).squaredNorm();
      cells_[i].mind2 = fc.pair_count == 1 ? d2 : std::min(cells_[i].mind2, d2);
    }
    charge(n);
    return true;
  };

  // First pick: nearest the ideal point (heap on minus the distance²).
  heap_.clear();
  for (std::size_t i = 0; i < n; ++i) heap_.push_back({-(cells_[i].q_m - ideal).squaredNorm(), static_cast<std::int32_t>(i)});
  std::make_heap(heap_.begin(), heap_.end(), HeapLess{});
  bool have_first = false;
  while (!heap_.empty() && !have_first) {
    std::pop_heap(heap_.begin(), heap_.end(), HeapLess{});
    const std::size_t ci = static_cast<std::size_t>(heap_.back().cell);
    heap_.pop_back();
    const std::int32_t p = verify(cells_[ci]);
    if (p < 0) {
      cells_[ci].state = 1;
      continue;
    }
    if (!pick(ci, p)) return false;
    have_first = true;
  }
  if (!have_first) {
    // Every cell failed. A finer lattice may help if one failed the clearance on mapped surfaces
    // only; after the polar samples (the last lattice) nobody asks.
    if (lattice == Lattice::kPolar) return false;
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t p = lookupPosition(cells_[i].key);
      if (p >= 0 && squeezedAt(p)) return true;
    }
    return false;
  }
  // Farthest-point sampling over the rest, with a lazy max-heap: keys only go stale downwards
  // (mind2 only shrinks), so a popped entry whose key equals its cell's mind2 is the true maximum.
  heap_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (cells_[i].state == 0) heap_.push_back({cells_[i].mind2, static_cast<std::int32_t>(i)});
  }
  std::make_heap(heap_.begin(), heap_.end(), HeapLess{});
  const std::int32_t cap = lattice == Lattice::kPolar ? std::min(config_.max_per_face, config_.max_polar_per_face) : config_.max_per_face;
  while (!heap_.empty() && fc.pair_count < cap) {
    std::pop_heap(heap_.begin(), heap_.end(), HeapLess{});
    const HeapEntry top = heap_.back();
    heap_.pop_back();
    Cell& cell = cells_[static_cast<std::size_t>(top.cell)];
    charge(1);
    if (cell.state != 0) continue;
    if (top.key > cell.mind2) {
      heap_.push_back({cell.mind2, top.cell});
      std::push_heap(heap_.begin(), heap_.end(), HeapLess{});
      continue;
    }
    const std::int32_t p = verify(cell);
    if (p < 0) {
      cell.state = 1;
      continue;
    }
    if (!pick(static_cast<std::size_t>(top.cell), p)) return false;
  }
  return false;
}

void ViewpointGenerator::coverageForVoxel(std::size_t vi) {
  const VoxelCandidates& v = voxels_[vi];
  for (std::int32_t f = v.face_begin; f < v.face_begin + v.face_count; ++f) {
    const FaceCandidates& fc = faces_[static_cast<std::size_t>(f)];
    const std::size_t n = enumerateCells(fc.ref, true, Lattice::kCentres);
    for (std::size_t i = 0; i < n; ++i) {
      const Cell& cell = cells_[i];
      addCoverPair(lookupPosition(cell.key), f, cell.pose, cell.check);
    }
    coverageOffCentre(f);
  }
}

void ViewpointGenerator::coverageOffCentre(std::int32_t f) {
  // The kept off-centre positions are few (faces that had no centre): each is tried directly.
  const FaceRef& ref = faces_[static_cast<std::size_t>(f)].ref;
  const Eigen::Vector3d centre = faceCentre(ref, res_m_);
  for (std::size_t k = 0; k < off_centre_n_; ++k) {
    const std::int32_t p = off_centre_kept_[k];
    const Eigen::Vector3d q = positionEnuM(p);
    charge(1);
    if ((q - centre).squaredNorm() > plan_view_.max_m * plan_view_.max_m) continue;
    const CameraPose pose = aimCamera(config_.camera, q, centre);
    const ViewCheck chk = checkViewGeometry(plan_view_, res_m_, ref, q, pose.axis_enu);
    if (!chk.inspected() || !withinPositionMargin(chk)) continue;
    addCoverPair(p, f, pose, chk);
  }
}

// A coverage pair (position p inspects face f), unless it is one of the face's kept candidates or
// the line of sight is blocked (a full pair table counts it as overflow).
void ViewpointGenerator::addCoverPair(std::int32_t p, std::int32_t f, const CameraPose& pose, const ViewCheck& chk) {
  const FaceCandidates& fc = faces_[static_cast<std::size_t>(f)];
  for (std::int32_t k = fc.pair_begin; k < fc.pair_begin + fc.pair_count; ++k) {
    if (pairs_[static_cast<std::size_t>(k)].position == p) return;
  }
  if (!lineOfSight(fc.ref, positionEnuM(p))) return;
  if (pair_n_ >= pairs_.size()) {
    ++counters_.cover_pairs_overflow;
    return;
  }
  ViewPair& pr = pairs_[pair_n_++];
  pr.position = p;
  pr.face = f;
  pr.pose = pose;
  pr.distance_m = static_cast<float>(chk.distance_m);
  pr.cone_angle_rad = static_cast<float>(chk.cone_angle_rad);
  ++counters_.cover_pairs;
}

bool ViewpointGenerator::prepareShots() {
  // CSR: position -> its pairs, in pair order (kept pairs first).
  std::fill(pos_pair_start_.begin(), pos_pair_start_.begin() + static_cast<std::ptrdiff_t>(position_n_ + 1), 0);
  for (std::size_t i = 0; i < pair_n_; ++i) ++pos_pair_start_[static_cast<std::size_t>(pairs_[i].position) + 1];
  for (std::size_t p = 0; p < position_n_; ++p) pos_pair_start_[p + 1] += pos_pair_start_[p];
  // Fill with a moving cursor per position, then shift the starts back.
  for (std::size_t i = 0; i < pair_n_; ++i) {
    const std::size_t p = static_cast<std::size_t>(pairs_[i].position);
    pos_pairs_[static_cast<std::size_t>(pos_pair_start_[p]++)] = static_cast<std::int32_t>(i);
  }
  for (std::size_t p = position_n_; p > 0; --p) pos_pair_start_[p] = pos_pair_start_[p - 1];
  pos_pair_start_[0] = 0;
  std::fill(assigned_.begin(), assigned_.begin() + static_cast<std::ptrdiff_t>(pair_n_), 0);
  std::fill(home_shot_.begin(), home_shot_.begin() + static_cast<std::ptrdiff_t>(kept_n_), -1);
  std::fill(stamp_.begin(), stamp_.begin() + static_cast<std::ptrdiff_t>(voxel_n_), -1);
  return true;
}

bool ViewpointGenerator::fovOk(const CameraPose& pose, std::int32_t position, std::int32_t face) const {
  const Eigen::Vector3d q = positionEnuM(position);
  const Eigen::Vector3d c = faceCentre(faces_[static_cast<std::size_t>(face)].ref, res_m_);
  const Eigen::Vector3d w = c - q;
  const double angle = std::atan2(pose.axis_enu.cross(w).norm(), pose.axis_enu.dot(w));
  return angle + positionMarginRad(w.norm()) <= plan_view_.half_fov_rad;
}

double ViewpointGenerator::positionMarginRad(double distance_m) const {
  const double t = config_.margin_position_m;
  if (!(t > 0)) return 0.0;
  return distance_m > t ? std::asin(t / distance_m) : std::numbers::pi / 2;
}

bool ViewpointGenerator::withinPositionMargin(const ViewCheck& chk) const {
  const double t = config_.margin_position_m;
  if (!(t > 0)) return true;
  if (chk.distance_m < plan_view_.min_m + t || chk.distance_m > plan_view_.max_m - t) return false;
  const double m = positionMarginRad(chk.distance_m);
  return chk.cone_angle_rad + m <= plan_view_.cone_rad && chk.axis_angle_rad + m <= plan_view_.half_fov_rad;
}

void ViewpointGenerator::shotsForPosition(std::size_t p) {
  CandidatePosition& pos = positions_[p];
  pos.shot_begin = static_cast<std::int32_t>(shot_n_);
  pos.shot_count = 0;
  const std::int32_t b = pos_pair_start_[p], e = pos_pair_start_[p + 1];
  if (b == e) return;
  const Eigen::Vector3d q = positionEnuM(static_cast<std::int32_t>(p));
  const std::int32_t pi = static_cast<std::int32_t>(p);
  for (std::int32_t s = b; s < e; ++s) {
    const std::int32_t seed = pos_pairs_[static_cast<std::size_t>(s)];
    if (assigned_[static_cast<std::size_t>(seed)]) continue;
    charge(static_cast<std::uint64_t>(3 * (e - b)));
    // Seed pose, then try the mean direction of what it sees: keep it if it loses nothing.
    CameraPose pose = pairs_[static_cast<std::size_t>(seed)].pose;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::int32_t k = b; k < e; ++k) {
      const std::int32_t g = pos_pairs_[static_cast<std::size_t>(k)];
      if (!fovOk(pose, pi, pairs_[static_cast<std::size_t>(g)].face)) continue;
      mean += (faceCentre(faces_[static_cast<std::size_t>(pairs_[static_cast<std::size_t>(g)].face)].ref, res_m_) - q).normalized();
    }
    if (mean.norm() > 1e-9) {
      const CameraPose alt = aimCamera(config_.camera, q, q + mean);
      bool keeps_all = true;
      for (std::int32_t k = b; k < e && keeps_all; ++k) {
        const std::int32_t g = pos_pairs_[static_cast<std::size_t>(k)];
        if (fovOk(pose, pi, pairs_[static_cast<std::size_t>(g)].face)) keeps_all = fovOk(alt, pi, pairs_[static_cast<std::size_t>(g)].face);
      }
      if (keeps_all) pose = alt;
    }
    // Count members first: a shot is stored whole or not at all.
    std::int32_t members = 0;
    for (std::int32_t k = b; k < e; ++k) {
      if (fovOk(pose, pi, pairs_[static_cast<std::size_t>(pos_pairs_[static_cast<std::size_t>(k)])].face)) ++members;
    }
    if (shot_n_ >= shots_.size() || shot_member_n_ + static_cast<std::size_t>(members) > shot_members_.size() ||
        shot_voxel_n_ + static_cast<std::size_t>(members) > shot_voxels_.size()) {
      ++counters_.shots_overflow;
      assigned_[static_cast<std::size_t>(seed)] = 1;
      continue;
    }
    const std::int32_t shot_id = static_cast<std::int32_t>(shot_n_);
    Shot& shot = shots_[shot_n_++];
    shot.position = pi;
    shot.pose = pose;
    shot.member_begin = static_cast<std::int32_t>(shot_member_n_);
    shot.voxel_begin = static_cast<std::int32_t>(shot_voxel_n_);
    for (std::int32_t k = b; k < e; ++k) {
      const std::int32_t g = pos_pairs_[static_cast<std::size_t>(k)];
      const std::int32_t face = pairs_[static_cast<std::size_t>(g)].face;
      if (!fovOk(pose, pi, face)) continue;
      shot_members_[shot_member_n_++] = g;
      assigned_[static_cast<std::size_t>(g)] = 1;
      if (static_cast<std::size_t>(g) < kept_n_ && home_shot_[static_cast<std::size_t>(g)] < 0) home_shot_[static_cast<std::size_t>(g)] = shot_id;
      const std::int32_t vox = faces_[static_cast<std::size_t>(face)].voxel;
      if (stamp_[static_cast<std::size_t>(vox)] != shot_id) {
        stamp_[static_cast<std::size_t>(vox)] = shot_id;
        shot_voxels_[shot_voxel_n_++] = vox;
      }
    }
    assigned_[static_cast<std::size_t>(seed)] = 1;  // (its own aim always passes; belt and braces)
    shot.member_count = static_cast<std::int32_t>(shot_member_n_) - shot.member_begin;
    shot.voxel_count = static_cast<std::int32_t>(shot_voxel_n_) - shot.voxel_begin;
    ++pos.shot_count;
    ++counters_.shots;
  }
}

void ViewpointGenerator::finishShots() {
  // CSR: voxel -> shots covering it.
  for (std::size_t v = 0; v < voxel_n_; ++v) {
    voxels_[v].shot_begin = 0;
    voxels_[v].shot_count = 0;
  }
  for (std::size_t s = 0; s < shot_n_; ++s) {
    for (std::int32_t vox : shotVoxels(shots_[s])) ++voxels_[static_cast<std::size_t>(vox)].shot_count;
  }
  std::int32_t acc = 0;
  for (std::size_t v = 0; v < voxel_n_; ++v) {
    voxels_[v].shot_begin = acc;
    acc += voxels_[v].shot_count;
    voxels_[v].shot_count = 0;
  }
  for (std::size_t s = 0; s < shot_n_; ++s) {
    for (std::int32_t vox : shotVoxels(shots_[s])) {
      VoxelCandidates& v = voxels_[static_cast<std::size_t>(vox)];
      voxel_shots_[static_cast<std::size_t>(v.shot_begin + v.shot_count++)] = static_cast<std::int32_t>(s);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Observation stops (see CandidateConfig::observe_per_voxel)

void ViewpointGenerator::clearanceState(const Eigen::Vector3d& p, int& occupied, int& unknown) {
  occupied = unknown = 0;
  const bool inside = map::forEachVoxelInBall(p, config_.clearance_m, res_m_, [&](map::VoxelIndex v) {
    charge(1);
    const map::Label l = map_->label(v);
    if (l == map::Label::kUnknown) ++unknown;
    else if (l != map::Label::kFree) ++occupied;
    return true;
  });
  if (!inside) ++unknown;  // the ball leaves the map
}

bool ViewpointGenerator::rayOpen(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  const double len = (to - from).norm();
  const int steps = static_cast<int>(std::ceil(len / (0.5 * res_m_)));
  for (int i = 1; i < steps; ++i) {
    charge(1);
    const map::Label l = map_->labelAt(from + (to - from) * (static_cast<double>(i) / steps));
    if (l != map::Label::kFree && l != map::Label::kUnknown) return false;
  }
  return true;
}

bool ViewpointGenerator::rayReturns(const Eigen::Vector3d& from, const Eigen::Vector3d& dir, double range_m) {
  for (double t = 0.5 * res_m_; t <= range_m; t += 0.5 * res_m_) {
    const Eigen::Vector3d q = from + dir * t;
    if (q.z() <= config_.ground_z_m) return true;  // the ground returns
    charge(1);
    if (!map::indexAt(q, res_m_)) return false;
    const map::Label l = map_->labelAt(q);
    if (l != map::Label::kFree && l != map::Label::kUnknown) return true;
  }
  return false;
}

bool ViewpointGenerator::observes(const Eigen::Vector3d& sensor, const Eigen::Vector3d& target) {
  const Eigen::Vector3d w = target - sensor;
  const double d = w.norm();
  if (!(d > 0.5 * config_.observe_ranges_m[0]) || d > config_.observe_ranges_m[2] + res_m_) return false;
  if (std::fabs(std::asin(std::clamp(w.z() / d, -1.0, 1.0))) > config_.observe_max_elevation_rad) return false;
  return rayOpen(sensor, target) && rayReturns(target, w / d, config_.observe_range_m - d);
}

void ViewpointGenerator::orderObservations() {
  observe_order_n_ = 0;
  for (std::size_t v = 0; v < voxel_n_ && observe_order_n_ < observe_order_.size(); ++v) {
    if (voxels_[v].processed && voxels_[v].candidates == 0) observe_order_[observe_order_n_++] = static_cast<std::int32_t>(v);
  }
  charge(observe_order_n_);
  auto d2 = [&](std::int32_t v) { return (map::centerOf(voxels_[static_cast<std::size_t>(v)].index, res_m_) - vehicle_enu_m_).squaredNorm(); };
  const std::size_t keep = std::min<std::size_t>(observe_order_n_, static_cast<std::size_t>(std::max(config_.observe_max_voxels, 0)));
  std::partial_sort(observe_order_.begin(), observe_order_.begin() + static_cast<std::ptrdiff_t>(keep),
                    observe_order_.begin() + static_cast<std::ptrdiff_t>(observe_order_n_), [&](std::int32_t a, std::int32_t b) {
                      const double da = d2(a), db = d2(b);
                      return da < db || (da == db && a < b);
                    });
  observe_order_n_ = keep;
}

void ViewpointGenerator::observeVoxel(std::size_t vi) {
  const VoxelCandidates& v = voxels_[vi];
  if (v.candidates != 0) return;
  std::int32_t found = 0;
  const double mid = 0.5 * (plan_view_.min_m + plan_view_.max_m);
  const double depths[3] = {mid, plan_view_.max_m - 0.5 * res_m_, plan_view_.min_m + 0.5 * res_m_};
  for (std::int32_t f = v.face_begin; f < v.face_begin + v.face_count && found < config_.observe_per_voxel; ++f) {
    const FaceRef& ref = faces_[static_cast<std::size_t>(f)].ref;
    if (faces_[static_cast<std::size_t>(f)].cells == 0) continue;  // no cell in front of it passes the geometry
    const Eigen::Vector3d centre = faceCentre(ref, res_m_), normal = faceNormal(ref.face);
    // A target cell in front of the face that only unknown space keeps from being a viewpoint.
    std::optional<Eigen::Vector3d> target;
    for (const double d : depths) {
      const auto idx = map::indexAt(centre + normal * d, res_m_);
      if (!idx) continue;
      const Eigen::Vector3d c = map::centerOf(*idx, res_m_);
      int occupied = 0, unknown = 0;
      clearanceState(c, occupied, unknown);
      if (occupied == 0 && unknown > 0) {
        target = c;
        break;
      }
    }
    if (!target) continue;
    // Stops already chosen for other voxels first: one look maps a whole stretch of facade.
    for (std::size_t k = observe_chosen_n_; k > 0 && found < config_.observe_per_voxel; --k) {
      const std::int32_t p = observe_chosen_[k - 1];
      if (!observes(positionEnuM(p), *target)) continue;
      if (observe_n_ >= observe_pairs_.size()) {
        ++counters_.observe_overflow;
        return;
      }
      observe_pairs_[observe_n_++] = {p, static_cast<std::int32_t>(vi)};
      if (found++ == 0) ++counters_.observe_voxels;
    }
    if (found > 0) return;
    const double az0 = std::fabs(normal.z()) > 0.5 ? 0.0 : std::atan2(normal.y(), normal.x());
    const double emax = config_.observe_max_elevation_rad;
    const double elevations[6] = {-0.2 * emax, 0.2 * emax, -0.6 * emax, 0.6 * emax, -emax, emax};
    for (const double r : config_.observe_ranges_m) {
      if (found >= config_.observe_per_voxel) break;
      bool at_this_range = false;
      for (int ei = 0; ei < 6 && !at_this_range; ++ei) {
        const double e = elevations[ei];
        for (int ai = 0; ai < 12 && !at_this_range; ++ai) {
          // The sensor sits on the face's side first (azimuths alternate away from its normal).
          const double a = az0 + std::numbers::pi / 6.0 * ((ai + 1) / 2) * (ai % 2 == 0 ? 1.0 : -1.0);
          const Eigen::Vector3d dir(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));  // from the target outwards
          const auto sidx = map::indexAt(*target + dir * r, res_m_);
          if (!sidx) continue;
          const Eigen::Vector3d sc = map::centerOf(*sidx, res_m_);
          if (sc.z() < groundFloorZ() + config_.clearance_m) continue;
          const PositionKey key = positionKey(*sidx);
          if ((observed_ != nullptr && observed_->contains(key)) || (blacklist_ != nullptr && blacklist_->contains(key))) continue;
          std::int32_t p = lookupPosition(key);
          if (p < 0) p = insertPosition(*sidx, key, sc);
          if (p < 0) {
            ++counters_.positions_overflow;
            return;
          }
          if (!clearanceOk(p)) continue;
          if (!observes(sc, *target)) continue;
          if (observe_n_ >= observe_pairs_.size()) {
            ++counters_.observe_overflow;
            return;
          }
          observe_pairs_[observe_n_++] = {p, static_cast<std::int32_t>(vi)};
          if (observe_chosen_n_ < observe_chosen_.size()) observe_chosen_[observe_chosen_n_++] = p;
          if (found++ == 0) ++counters_.observe_voxels;
          at_this_range = true;
        }
      }
    }
  }
}

void ViewpointGenerator::finishObservations() {
  // One observation stop per distinct position, covering every voxel observed from it.
  std::sort(observe_pairs_.begin(), observe_pairs_.begin() + static_cast<std::ptrdiff_t>(observe_n_),
            [](const ObservePair& a, const ObservePair& b) { return a.position < b.position || (a.position == b.position && a.voxel < b.voxel); });
  for (std::size_t i = 0; i < observe_n_;) {
    std::size_t j = i;
    while (j < observe_n_ && observe_pairs_[j].position == observe_pairs_[i].position) ++j;
    const std::size_t n = j - i;
    if (shot_n_ >= shots_.size() || shot_voxel_n_ + n > shot_voxels_.size()) {
      ++counters_.observe_overflow;
      i = j;
      continue;
    }
    Shot& shot = shots_[shot_n_++];
    shot = Shot{};
    shot.position = observe_pairs_[i].position;
    const Eigen::Vector3d q = positionEnuM(shot.position);
    shot.pose = aimCamera(config_.camera, q, map::centerOf(voxels_[static_cast<std::size_t>(observe_pairs_[i].voxel)].index, res_m_));
    shot.member_begin = static_cast<std::int32_t>(shot_member_n_);
    shot.member_count = 0;
    shot.voxel_begin = static_cast<std::int32_t>(shot_voxel_n_);
    for (std::size_t k = i; k < j; ++k) {
      if (k > i && observe_pairs_[k].voxel == observe_pairs_[k - 1].voxel) continue;
      shot_voxels_[shot_voxel_n_++] = observe_pairs_[k].voxel;
    }
    shot.voxel_count = static_cast<std::int32_t>(shot_voxel_n_) - shot.voxel_begin;
    shot.observe = true;
    ++counters_.observe_shots;
    i = j;
  }
}

// ---------------------------------------------------------------------------------------------
// Position table and checks

std::int32_t ViewpointGenerator::lookupPosition(PositionKey key) const {
  std::size_t s = hashKey(key) & position_mask_;
  for (;;) {
    const std::int32_t p = position_slots_[s];
    if (p < 0) return -1;
    if (positions_[static_cast<std::size_t>(p)].key == key) return p;
    s = (s + 1) & position_mask_;
  }
}

std::int32_t ViewpointGenerator::insertPosition(map::VoxelIndex index, PositionKey key, const Eigen::Vector3d& q_m) {
  if (position_n_ >= positions_.size()) return -1;
  std::size_t s = hashKey(key) & position_mask_;
  while (position_slots_[s] >= 0) s = (s + 1) & position_mask_;
  const std::int32_t p = static_cast<std::int32_t>(position_n_++);
  position_slots_[s] = p;
  CandidatePosition& pos = positions_[static_cast<std::size_t>(p)];
  pos = CandidatePosition{};
  pos.index = index;
  pos.key = key;
  pos.q_m = q_m;
  return p;
}

std::size_t ViewpointGenerator::memoryBytes() const {
  auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return bytes(infra_) + bytes(voxels_) + bytes(faces_) + bytes(pairs_) + bytes(positions_) + bytes(position_slots_) + bytes(shots_) +
         bytes(shot_members_) + bytes(shot_voxels_) + bytes(voxel_shots_) + bytes(home_shot_) + bytes(cells_) + bytes(heap_) +
         bytes(pos_pair_start_) + bytes(pos_pairs_) + bytes(assigned_) + bytes(stamp_) + bytes(off_centre_kept_);
}

std::optional<std::int32_t> ViewpointGenerator::findPosition(PositionKey key) const {
  const std::int32_t p = lookupPosition(key);
  if (p < 0) return std::nullopt;
  return p;
}

double ViewpointGenerator::groundFloorZ() const {
  return config_.ground_layer_occupied ? (std::floor(config_.ground_z_m / res_m_) + 1.0) * res_m_ : config_.ground_z_m;
}

bool ViewpointGenerator::clearanceOk(std::int32_t position) {
  CandidatePosition& pos = positions_[static_cast<std::size_t>(position)];
  if (pos.clearance == kClearanceUntested) {
    charge(clearance_cost_);
    const Eigen::Vector3d q = positionEnuM(position);
    if (config_.ground_layer_occupied && q.z() < groundFloorZ() + config_.clearance_m) {
      pos.clearance = kClearanceBlocked;  // within the clearance of the ground's voxel layer
    } else if (map_->isKnownFree(q, config_.clearance_m, config_.reach_clearance_m)) {
      pos.clearance = kClearanceFree;
    } else if (!config_.half_voxel_fallback && !polar_on_) {
      pos.clearance = kClearanceBlocked;  // only the fallback asks why
    } else {
      pos.clearance = kClearanceNotAsked;  // squeezedAt asks why if a face needs to know
    }
  }
  return pos.clearance == kClearanceFree;
}

bool ViewpointGenerator::squeezedAt(std::int32_t position) {
  CandidatePosition& pos = positions_[static_cast<std::size_t>(position)];
  if (pos.clearance == kClearanceNotAsked) {
    // Why not: unmapped space in the ball (the first unknown voxel ends the walk), or only mapped
    // surfaces (a squeeze, which the half-voxel fallback may get around).
    bool unknown = false;
    const bool inside = map::forEachVoxelInBall(pos.q_m, config_.clearance_m, res_m_, [&](map::VoxelIndex v) {
      charge(1);
      unknown = map_->label(v) == map::Label::kUnknown;
      return !unknown;
    });
    pos.clearance = unknown || !inside ? kClearanceUnknown : kClearanceSqueezed;
  }
  return pos.clearance == kClearanceSqueezed;
}

bool ViewpointGenerator::lineOfSight(const FaceRef& face, const Eigen::Vector3d& q_m) {
  SegmentStats stats;
  const bool clear = faceSegmentClear(res_m_, face, q_m, MapOccupancy(*map_, config_.unknown), &stats);
  charge(stats.lookups + 1);
  return clear;
}

}  // namespace gatsbi::inspect
