#include "tools/sitl/runner/leftovers.hpp"

#include <algorithm>
#include <cmath>

#include "core/inspect/viewpoints.hpp"
#include "core/map/voxel.hpp"

namespace gatsbi::sitl {
namespace {

map::VoxelIndex toMap(const VoxelKey& v) { return {v.i, v.j, v.k}; }

// Stages a face can reach, in order; a voxel keeps the furthest of its faces.
enum Stage : int { kFaceNotFree = 0, kWitnessOccupied, kWitnessUnknown, kSightBlocked, kGridOnlyOff, kMapRefused, kMapOk };

// What the onboard map says of a position the generator could offer for a face: known free with
// the clearance (and kept reach_clearance_m from where a mapped surface may run on, as the
// generator's isKnownFree does), the face centre in sight.
struct OnboardCheck {
  const map::SemanticMap& map;
  double clearance_m;
  double reach_clearance_m;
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
// the rule in the truth (camera aimed at the face centre, with the clearance) and the onboard map
// accepts it, kMapRefused when some pass in the truth but the map refuses each, kGridOnlyOff when
// none passes in the truth. `best` carries the furthest from earlier position sets.
int offeredStage(const VoxelGrid& truth, const VoxelFace& f, const Vec3& c, const Vec3& p, const ViewParams& view, double clearance_m,
                 const OnboardCheck& onboard, int best) {
  if (best == kMapOk || !inspectsFrom(truth, f, c, p, view, clearance_m)) return best;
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
              const ViewParams& view, double clearance_m, double reach_clearance_m, bool half_lattice, const PolarSampling* polar) {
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
  const OnboardCheck check{onboard, clearance_m, reach_clearance_m};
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
  for (std::size_t f = 0; f < faces.size();) {
    std::size_t end = f;
    while (end < faces.size() && faces[end].voxel == faces[f].voxel) ++end;
    const auto id = static_cast<std::size_t>(face_voxel[f]);
    const bool bn = onboard.label(toMap(faces[f].voxel)) == map::Label::kInfraUninspected;
    if (bn && voxel_done[id] == 0) {
      int best = -1;
      for (std::size_t g = f; g < end; ++g)
        if (inspectable[g].inspectable)
          best = std::max(best, faceStage(truth, faces[g], inspectable[g].witness_enu_m, onboard, view, clearance_m, reach_clearance_m,
                                          half_lattice, polar));
      switch (best) {
        case kFaceNotFree: ++out.face_not_free; break;
        case kWitnessOccupied: ++out.witness_occupied; break;
        case kWitnessUnknown: ++out.witness_unknown; break;
        case kSightBlocked: ++out.sight_blocked; break;
        case kGridOnlyOff: ++out.grid_only_off; break;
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
