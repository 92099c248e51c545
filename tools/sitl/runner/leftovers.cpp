#include "tools/sitl/runner/leftovers.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/inspect/viewpoints.hpp"
#include "core/map/voxel.hpp"

namespace gatsbi::sitl {
namespace {

map::VoxelIndex toMap(const VoxelKey& v) { return {v.i, v.j, v.k}; }

// Stages a face can reach, in order; a voxel keeps the furthest of its faces.
enum Stage : int { kFaceNotFree = 0, kWitnessOccupied, kWitnessUnknown, kSightBlocked, kGridOnlyOff, kUnreachable, kMapRefused, kMapOk };

// The free space the vehicle can get to in the truth: a lattice (step_m) over the grid's region,
// a node free when the truth keeps the clearance round it, flooded through its 26 neighbours from
// the free nodes on the region's boundary (outside the region the world is open). Two free nodes
// at most 0.87 step apart cannot have structure between them that comes within the clearance of
// neither, so no wall is crossed; a passage too tight for any node of the lattice counts as shut.
class TruthReach {
 public:
  static constexpr std::size_t kMaxNodes = 40u << 20;  // beyond: not built, every position counts as reached

  TruthReach(const VoxelGrid& truth, double clearance_m, double step_m) : step_m_(step_m) {
    const double r = truth.resolution_m();
    const VoxelKey lo = truth.regionMin(), hi = truth.regionMax();
    origin_ = Vec3(lo.i * r, lo.j * r, lo.k * r) + Vec3::Constant(0.5 * step_m);
    const Vec3 extent((hi.i - lo.i + 1) * r, (hi.j - lo.j + 1) * r, (hi.k - lo.k + 1) * r);
    for (int a = 0; a < 3; ++a) n_[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(extent[a] / step_m)));
    const auto nodes = static_cast<std::size_t>(n_[0] * n_[1] * n_[2]);
    if (nodes > kMaxNodes) return;
    // 0 blocked, 1 free, 2 reached; the free nodes on the boundary are reached from outside.
    state_.assign(nodes, 0);
    std::vector<std::uint32_t> queue;
    auto visit = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
      std::uint8_t& s = state_[index(i, j, k)];
      if (s != 1) return;
      s = 2;
      queue.push_back(static_cast<std::uint32_t>(index(i, j, k)));
    };
    for (std::int64_t k = 0; k < n_[2]; ++k)
      for (std::int64_t j = 0; j < n_[1]; ++j)
        for (std::int64_t i = 0; i < n_[0]; ++i) {
          if (!truth.positionFree(node(i, j, k), clearance_m)) continue;
          state_[index(i, j, k)] = 1;
          if (i == 0 || j == 0 || k == 0 || i == n_[0] - 1 || j == n_[1] - 1 || k == n_[2] - 1) visit(i, j, k);
        }
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::int64_t at = queue[head];
      const std::int64_t i = at % n_[0], j = (at / n_[0]) % n_[1], k = at / (n_[0] * n_[1]);
      for (std::int64_t dk = -1; dk <= 1; ++dk)
        for (std::int64_t dj = -1; dj <= 1; ++dj)
          for (std::int64_t di = -1; di <= 1; ++di) {
            const std::int64_t a = i + di, b = j + dj, c = k + dk;
            if (a >= 0 && b >= 0 && c >= 0 && a < n_[0] && b < n_[1] && c < n_[2]) visit(a, b, c);
          }
    }
  }

  // Position p (itself free with the clearance) is reached when a corner of its lattice cell is,
  // or when it lies outside the lattice (open air), or when the lattice was too large to build.
  bool reaches(const Vec3& p) const {
    if (state_.empty()) return true;
    const Vec3 f = (p - origin_) / step_m_;
    std::int64_t c0[3];
    for (int a = 0; a < 3; ++a) {
      c0[a] = static_cast<std::int64_t>(std::floor(f[a]));
      if (c0[a] < -1 || c0[a] >= n_[a]) return true;
    }
    for (int corner = 0; corner < 8; ++corner) {
      const std::int64_t i = c0[0] + (corner & 1), j = c0[1] + (corner >> 1 & 1), k = c0[2] + (corner >> 2 & 1);
      if (i < 0 || j < 0 || k < 0 || i >= n_[0] || j >= n_[1] || k >= n_[2]) continue;
      if (state_[index(i, j, k)] == 2) return true;
    }
    return false;
  }

 private:
  Vec3 node(std::int64_t i, std::int64_t j, std::int64_t k) const { return origin_ + step_m_ * Vec3(i, j, k); }
  std::size_t index(std::int64_t i, std::int64_t j, std::int64_t k) const { return static_cast<std::size_t>((k * n_[1] + j) * n_[0] + i); }
  double step_m_;
  Vec3 origin_ = Vec3::Zero();
  std::int64_t n_[3] = {1, 1, 1};
  std::vector<std::uint8_t> state_;
};

// What the onboard map says of a position the generator could offer for a face: known free with
// the clearance (and kept reach_clearance_m from where a mapped surface may run on, as the
// generator's isKnownFree does), the face centre in sight.
struct OnboardCheck {
  const map::SemanticMap& map;
  double clearance_m;
  double reach_clearance_m;
  const TruthReach* reach = nullptr;  // null: every truth-passing position counts as reachable
  bool accepts(const VoxelGrid& truth, const VoxelFace& f, const Vec3& p) const {
    return map.isKnownFree(p, clearance_m, reach_clearance_m) && map.lineOfSight(p, truth.faceCentre(f), toMap(f.voxel));
  }
};

// Position p, camera aimed at the face centre c, inspects face f in the truth with the clearance.
bool inspectsFrom(const VoxelGrid& truth, const VoxelFace& f, const Vec3& c, const Vec3& p, const ViewParams& view, double clearance_m) {
  const double d = (p - c).norm();
  return d > 0 && faceInspectedBy(truth, f, p, (c - p) / d, view) && truth.positionFree(p, clearance_m);
}

// How far the positions the viewpoint generator can offer for face f get: kMapOk when one passes
// the rule in the truth (camera aimed at the face centre, with the clearance), can be got to, and
// the onboard map accepts it; kMapRefused when some pass in the truth and can be got to but the map
// refuses each; kUnreachable when those that pass lie in space the vehicle cannot get into;
// kGridOnlyOff when none passes in the truth. `best` carries the furthest from earlier sets.
int offeredStage(const VoxelGrid& truth, const VoxelFace& f, const Vec3& c, const Vec3& p, const ViewParams& view, double clearance_m,
                 const OnboardCheck& onboard, int best) {
  if (best == kMapOk || !inspectsFrom(truth, f, c, p, view, clearance_m)) return best;
  if (onboard.reach != nullptr && !onboard.reach->reaches(p)) return std::max(best, static_cast<int>(kUnreachable));
  return onboard.accepts(truth, f, p) ? kMapOk : kMapRefused;
}

// The voxel centres (or with half_lattice the points of the half-voxel lattice, its fallback)
// within the band of face f.
int latticeWitness(const VoxelGrid& truth, const VoxelFace& f, const ViewParams& view, double clearance_m, bool half_lattice,
                   const OnboardCheck& onboard, int best) {
  const double r = truth.resolution_m();
  const int div = half_lattice ? 2 : 1;
  const double h = r / div;
  const Vec3 c = truth.faceCentre(f);
  const int reach = div * (static_cast<int>(std::ceil(view.max_m / r)) + 1);
  const Vec3 base = truth.centreOf(truth.keyOf(c));
  for (int dk = -reach; dk <= reach; ++dk)
    for (int dj = -reach; dj <= reach; ++dj)
      for (int di = -reach; di <= reach; ++di) {
        const Vec3 p = base + h * Vec3(di, dj, dk);
        const double d = (p - c).norm();
        if (d < view.min_m || d > view.max_m) continue;  // cheap first
        best = offeredStage(truth, f, c, p, view, clearance_m, onboard, best);
        if (best == kMapOk) return best;
      }
  return best;
}

// With the polar fallback, the generator's own polar samples of face f (its planning view and
// capture tolerance) are offered too.
int polarWitness(const VoxelGrid& truth, const VoxelFace& f, const ViewParams& view, double clearance_m, const PolarSampling& polar,
                 const OnboardCheck& onboard, int best) {
  const inspect::FaceRef ref{toMap(f.voxel), static_cast<map::Face>(static_cast<int>(f.dir))};
  const Vec3 c = truth.faceCentre(f);
  inspect::forEachPolarSample(ref, polar.plan_view, polar.margin_position_m, truth.resolution_m(), [&](std::uint32_t, const Eigen::Vector3d& p) {
    best = offeredStage(truth, f, c, p, view, clearance_m, onboard, best);
  });
  return best;
}

int faceStage(const VoxelGrid& truth, const VoxelFace& f, const Vec3& witness, const map::SemanticMap& onboard,
              const ViewParams& view, double clearance_m, double reach_clearance_m, bool half_lattice, const PolarSampling* polar,
              const TruthReach* reach) {
  const map::VoxelIndex across = map::neighbour(toMap(f.voxel), static_cast<int>(f.dir));
  if (onboard.label(across) != map::Label::kFree) return kFaceNotFree;
  int occupied = 0, unknown = 0;
  map::forEachVoxelInBall(witness, clearance_m, onboard.resolutionM(), [&](map::VoxelIndex v) {
    const map::Label l = onboard.label(v);
    if (l == map::Label::kUnknown) ++unknown;
    else if (l != map::Label::kFree) ++occupied;
    return true;
  });
  if (occupied > 0) return kWitnessOccupied;
  if (unknown > 0) return kWitnessUnknown;
  if (!onboard.lineOfSight(witness, truth.faceCentre(f), toMap(f.voxel))) return kSightBlocked;
  const OnboardCheck check{onboard, clearance_m, reach_clearance_m, reach};
  const int lattice = latticeWitness(truth, f, view, clearance_m, half_lattice, check, kGridOnlyOff);
  return polar == nullptr ? lattice : polarWitness(truth, f, view, clearance_m, *polar, check, lattice);
}

}  // namespace

LeftoverReasons classifyLeftovers(const VoxelGrid& truth, std::span<const VoxelFace> faces,
                                  std::span<const FaceInspectability> inspectable, std::span<const std::uint8_t> voxel_done,
                                  std::span<const std::int32_t> face_voxel, const map::SemanticMap& onboard,
                                  const ViewParams& view, double clearance_m, bool half_lattice, const PolarSampling* polar,
                                  double reach_clearance_m) {
  LeftoverReasons out;
  std::optional<TruthReach> reach;  // built for the first leftover that needs it
  for (std::size_t f = 0; f < faces.size();) {
    std::size_t end = f;
    while (end < faces.size() && faces[end].voxel == faces[f].voxel) ++end;
    const auto id = static_cast<std::size_t>(face_voxel[f]);
    const bool bn = onboard.label(toMap(faces[f].voxel)) == map::Label::kInfraUninspected;
    if (bn && voxel_done[id] == 0) {
      int best = -1;
      for (std::size_t g = f; g < end; ++g) {
        if (!inspectable[g].inspectable) continue;
        if (!reach) reach.emplace(truth, clearance_m, 0.5 * truth.resolution_m());
        best = std::max(best, faceStage(truth, faces[g], inspectable[g].witness_enu_m, onboard, view, clearance_m, reach_clearance_m,
                                        half_lattice, polar, &*reach));
      }
      switch (best) {
        case kFaceNotFree: ++out.face_not_free; break;
        case kWitnessOccupied: ++out.witness_occupied; break;
        case kWitnessUnknown: ++out.witness_unknown; break;
        case kSightBlocked: ++out.sight_blocked; break;
        case kGridOnlyOff: ++out.grid_only_off; break;
        case kUnreachable: ++out.unreachable; break;
        case kMapRefused: ++out.map_refused; break;
        case kMapOk: ++out.map_ok; break;
        default: break;  // not inspectable in the truth
      }
    }
    f = end;
  }
  return out;
}

}  // namespace gatsbi::sitl
