#pragma once
// Why an inspectable voxel was left uninspected, told from the end-of-run onboard map and the
// ground truth (result.json `uninspected_bn_why`). For each such voxel the onboard map labels BN (the
// planner knew it and had not inspected it), every face the truth can inspect is tried from the
// truth's witness position (computeInspectable), and the voxel takes the most advanced stage any
// face reached:
//   face_not_free   the onboard map does not know the space across the face as free, so the face
//                   is not exposed for the viewpoint generator;
//   witness_occupied / witness_unknown
//                   the vehicle's clearance ball at the witness holds a voxel the onboard map calls
//                   occupied (blocked more than the truth) or does not know;
//   sight_blocked   the onboard map blocks the line of sight from the witness to the face centre;
//   grid_only_off   the witness passes everything in the onboard map, but no position the generator
//                   offers (voxel centres, and with half_lattice the half-voxel lattice it falls
//                   back to, planner.half_voxel_viewpoints; with polar its polar samples,
//                   planner.polar_viewpoints) passes the rule in the truth itself;
//   unreachable     such positions pass in the truth, but each lies in space the vehicle cannot get
//                   into from outside (a 0.5-voxel lattice of truth positions with the clearance,
//                   flooded from the grid's boundary: a spandrel bay behind gaps narrower than the
//                   vehicle with its clearance);
//   map_refused     such positions pass in the truth and can be got to, but the onboard map refuses every one of them
//                   as the generator would: not known free with the clearance, kept reach_clearance_m
//                   from a free voxel a mapped surface may run into (map.surface_face_band), or the
//                   face centre out of sight;
//   map_ok          such a position passes in the truth and in the onboard map: the planner could
//                   have planned it (given up, blacklisted, or out of time).
#include <cstdint>
#include <span>
#include <vector>

#include "core/inspect/view.hpp"
#include "core/map/semantic_map.hpp"
#include "tools/sitl/world/voxels.hpp"

namespace gatsbi::sitl {

struct LeftoverReasons {
  std::uint64_t face_not_free = 0;
  std::uint64_t witness_occupied = 0;
  std::uint64_t witness_unknown = 0;
  std::uint64_t sight_blocked = 0;
  std::uint64_t grid_only_off = 0;
  std::uint64_t unreachable = 0;
  std::uint64_t map_refused = 0;
  std::uint64_t map_ok = 0;
};

// The generator's polar samples (planner.polar_viewpoints): its planning view (the configured one
// shrunk by the planning margins) and its capture tolerance.
struct PolarSampling {
  inspect::ViewModel plan_view;
  double margin_position_m = 0.0;
};

// faces / inspectability as computeInspectable gave them (sorted by voxel); face_done[f] != 0 when
// face f's voxel was inspected. Only voxels the onboard map labels BN are counted. reach_clearance_m
// is the generator's (CandidateConfig::reach_clearance_m; negative: the clearance).
LeftoverReasons classifyLeftovers(const VoxelGrid& truth, std::span<const VoxelFace> faces,
                                  std::span<const FaceInspectability> inspectable, std::span<const std::uint8_t> voxel_done,
                                  std::span<const std::int32_t> face_voxel, const map::SemanticMap& onboard,
                                  const ViewParams& view, double clearance_m, bool half_lattice,
                                  const PolarSampling* polar = nullptr, double reach_clearance_m = -1.0);

}  // namespace gatsbi::sitl
