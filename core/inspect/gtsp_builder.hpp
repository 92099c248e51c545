#pragma once
// GTSP instances from the candidate viewpoints (the paper's "GTSP-Based View Point Selection"), and
// the way back from a tour to viewpoints to fly.
//
//  Reduction::kPaper     the paper's reduction exactly: a vertex per (viewpoint position, BN voxel)
//                        pair (when one position is kept for two faces of a voxel, the pair with
//                        the smaller cone angle aims the camera), a cluster per BN voxel, Euclidean
//                        edges, a start vertex at the vehicle (a cluster of its own).
//  Reduction::kCovering  a vertex per shot (one picture: a kept position and a pose) covering every
//                        voxel that shot inspects; same start vertex and edges. Any paper tour maps
//                        to a covering tour no longer than it (coveringTourFromPaper()).
//
// Voxels without candidates (uninspectable from the current map) get no cluster, unless the
// covering reduction has an observation stop for them (a LiDAR look that maps the space in front
// of them, CandidateConfig::observe_per_voxel); the rest are reported. When the instance's capacity cannot take every voxel, voxels are taken nearest the
// vehicle first (ties: generator order) and the rest are reported as deferred (plan them in a later
// receding-horizon iteration). With open_path the tour is an open path from the vehicle (edges into
// the start cost 0). Memory: sized at construction; build() does not allocate.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/gtsp/instance.hpp"
#include "core/inspect/viewpoints.hpp"

namespace gatsbi::inspect {

enum class Reduction : std::uint8_t { kPaper = 0, kCovering = 1 };

struct BuildConfig {
  Reduction reduction = Reduction::kPaper;
  bool open_path = true;
  // Cost of one stop in metres (Instance::addVisitCost): the time a picture takes (arrive, settle,
  // trigger) at cruise speed. 0: the paper's pure distance.
  double visit_cost_m = 0.0;
  // Covering: when the instance cannot hold the pictures of every voxel (the nearest voxels fill
  // it and the rest is deferred), it is built again with at most this many pictures per voxel,
  // those covering the most voxels, so that the tour reaches further round the structure instead
  // of ending where the capacity did. 0: never (the nearest voxels with all their pictures).
  std::int32_t crowded_shots_per_voxel = 0;
};

enum class BuildStatus : std::uint8_t {
  kOk = 0,
  kNotReady,          // covering before the generator's shots phase finished (or coverage off)
  kNothingToInspect,  // no voxel has a candidate: nothing to plan (see the report's counts)
  kBadStart,          // non-finite vehicle position
  kInstanceError,     // the instance refused a vertex (report.instance_status says why)
  kCapacityMismatch,  // the generator was configured bigger than this builder
};
const char* toString(BuildStatus s);

struct BuildReport {
  BuildStatus status = BuildStatus::kNotReady;
  gtsp::Status instance_status = gtsp::Status::kOk;  // validate() of the built instance
  std::int32_t clusters = 0;       // voxel clusters (the start's own cluster not counted)
  std::int32_t vertices = 0;       // including the start vertex
  std::int32_t uninspectable_voxels = 0;
  std::int32_t deferred_voxels = 0;  // had candidates but did not fit the capacity
  bool crowded = false;              // built again with crowded_shots_per_voxel (covering)
  std::int32_t pending_voxels = 0;   // not yet processed by the generator (anytime, paper only)
};

enum class VertexKind : std::uint8_t { kNone = 0, kStart, kPair, kShot };

// A vertex of the instance as something to fly to.
struct Viewpoint {
  gtsp::VertexId vertex = gtsp::kNoVertex;
  VertexKind kind = VertexKind::kNone;
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  PositionKey position_key = 0;     // 0 for the start
  CameraPose pose;
  std::span<const std::int32_t> pairs;  // generator pair indices: the faces it is planned to inspect
  bool observe = false;                 // an observation stop (no picture): CandidateConfig::observe_per_voxel
  std::span<const std::int32_t> observed_voxels;  // generator voxel indices it maps (observation stops)
};

class GtspBuilder {
 public:
  // capacity: that of the Instance it will fill; config: the generator's (sizes the scratch; builds
  // from a generator with larger capacities are refused).
  GtspBuilder(const gtsp::Capacity& capacity, const CandidateConfig& config);

  BuildReport build(const ViewpointGenerator& generator, const Eigen::Vector3d& vehicle_enu_m, const BuildConfig& config,
                    gtsp::Instance& instance);

  Reduction reduction() const { return reduction_; }
  // The voxel (generator voxel index) of a cluster, -1 for the start's cluster or out of range.
  std::int32_t clusterVoxel(gtsp::ClusterId c) const;
  std::optional<Viewpoint> viewpoint(gtsp::VertexId v) const;
  // The viewpoints of a tour in order, the start vertex skipped. Returns how many were written.
  std::size_t viewpointsOfTour(std::span<const gtsp::VertexId> tour, std::span<Viewpoint> out) const;
  // A covering tour (this builder, kCovering) visiting the shots that hold the paper tour's pairs,
  // first occurrences kept: no longer than the paper tour (Euclidean edges). 0 when it cannot be
  // mapped (other generator, a shot not in this instance).
  std::size_t coveringTourFromPaper(const GtspBuilder& paper, std::span<const gtsp::VertexId> paper_tour,
                                    std::span<gtsp::VertexId> out) const;

 private:
  BuildReport buildPaper(const Eigen::Vector3d& vehicle, gtsp::Instance& instance, BuildReport r);
  // shot_cap > 0: each voxel brings at most that many of its shots (most voxels covered first).
  BuildReport buildCovering(const Eigen::Vector3d& vehicle, gtsp::Instance& instance, BuildReport r, std::int32_t shot_cap,
                            std::int32_t* capacity_deferred);
  std::span<const std::int32_t> shotsToAdd(const VoxelCandidates& v, std::int32_t shot_cap);
  std::size_t orderVoxels(const Eigen::Vector3d& vehicle, bool need_shots, BuildReport& r);

  gtsp::Capacity capacity_;
  const ViewpointGenerator* gen_ = nullptr;
  Reduction reduction_ = Reduction::kPaper;
  std::int32_t vertex_n_ = 0;
  std::vector<VertexKind> vertex_kind_;
  std::vector<std::int32_t> vertex_ref_;     // pair (kPair) or shot (kShot) index
  std::vector<std::int32_t> cluster_voxel_;
  std::vector<std::int32_t> voxel_cluster_;
  std::vector<std::int32_t> shot_vertex_;
  std::vector<std::int32_t> position_stamp_;
  std::vector<std::int32_t> position_slot_;
  // Scratch.
  std::vector<std::int32_t> order_;
  std::vector<double> dist2_;
  std::vector<std::int32_t> local_pairs_;
  std::vector<std::int32_t> added_shots_;
  std::vector<std::int32_t> voxel_shots_;  // a voxel's shots, best first (shot_cap)
  std::vector<gtsp::ClusterId> cluster_list_;
  mutable std::vector<std::uint8_t> seen_;
};

}  // namespace gatsbi::inspect
