#include "core/inspect/gtsp_builder.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::inspect {
namespace {
gtsp::Point3 toPoint(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
}  // namespace

const char* toString(BuildStatus s) {
  switch (s) {
    case BuildStatus::kOk: return "ok";
    case BuildStatus::kNotReady: return "candidates not ready";
    case BuildStatus::kNothingToInspect: return "nothing to inspect";
    case BuildStatus::kBadStart: return "bad vehicle position";
    case BuildStatus::kInstanceError: return "instance error";
    case BuildStatus::kCapacityMismatch: return "generator larger than builder";
  }
  return "unknown";
}

GtspBuilder::GtspBuilder(const gtsp::Capacity& capacity, const CandidateConfig& config) : capacity_(capacity) {
  const CandidateConfig c = normalizedConfig(config);
  capacity_.max_vertices = std::max(capacity_.max_vertices, 0);
  capacity_.max_clusters = std::max(capacity_.max_clusters, 0);
  const auto nv = static_cast<std::size_t>(capacity_.max_vertices);
  vertex_kind_.assign(nv, VertexKind::kNone);
  vertex_ref_.assign(nv, -1);
  cluster_voxel_.assign(static_cast<std::size_t>(capacity_.max_clusters), -1);
  voxel_cluster_.assign(c.max_voxels, -1);
  shot_vertex_.assign(c.max_shots, -1);
  position_stamp_.assign(c.max_positions, -1);
  position_slot_.assign(c.max_positions, -1);
  order_.assign(c.max_voxels, 0);
  dist2_.assign(c.max_voxels, 0.0);
  local_pairs_.assign(6 * static_cast<std::size_t>(c.max_per_face), -1);
  added_shots_.assign(c.max_shots, -1);
  voxel_shots_.assign(c.max_shots, -1);
  cluster_list_.assign(c.max_voxels, gtsp::kNoCluster);
  seen_.assign(nv, 0);
}

std::int32_t GtspBuilder::clusterVoxel(gtsp::ClusterId c) const {
  if (c < 0 || static_cast<std::size_t>(c) >= cluster_voxel_.size()) return -1;
  return cluster_voxel_[static_cast<std::size_t>(c)];
}

std::size_t GtspBuilder::orderVoxels(const Eigen::Vector3d& vehicle, bool need_shots, BuildReport& r) {
  const auto voxels = gen_->voxels();
  std::size_t n = 0;
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const VoxelCandidates& v = voxels[i];
    if (!v.processed) {
      ++r.pending_voxels;
      continue;
    }
    if (v.candidates == 0 && !(need_shots && v.shot_count > 0)) {  // (an observation stop may cover it)
      ++r.uninspectable_voxels;
      continue;
    }
    if (need_shots && v.shot_count == 0) {
      ++r.deferred_voxels;  // its shots overflowed: cannot be covered this time
      continue;
    }
    order_[n] = static_cast<std::int32_t>(i);
    dist2_[i] = (map::centerOf(v.index, gen_->config().resolution_m) - vehicle).squaredNorm();
    ++n;
  }
  std::sort(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(n), [&](std::int32_t a, std::int32_t b) {
    const double da = dist2_[static_cast<std::size_t>(a)], db = dist2_[static_cast<std::size_t>(b)];
    return da < db || (da == db && a < b);
  });
  return n;
}

BuildReport GtspBuilder::build(const ViewpointGenerator& generator, const Eigen::Vector3d& vehicle, const BuildConfig& config,
                               gtsp::Instance& instance) {
  BuildReport r;
  gen_ = &generator;
  reduction_ = config.reduction;
  vertex_n_ = 0;
  std::fill(cluster_voxel_.begin(), cluster_voxel_.end(), -1);
  const CandidateConfig& gc = generator.config();
  if (gc.max_voxels > voxel_cluster_.size() || gc.max_shots > shot_vertex_.size() || gc.max_positions > position_stamp_.size() ||
      6 * static_cast<std::size_t>(gc.max_per_face) > local_pairs_.size() ||
      instance.capacity().max_vertices > capacity_.max_vertices || instance.capacity().max_clusters > capacity_.max_clusters) {
    r.status = BuildStatus::kCapacityMismatch;
    return r;
  }
  if (!vehicle.allFinite()) {
    r.status = BuildStatus::kBadStart;
    return r;
  }
  if (config.reduction == Reduction::kCovering && (!generator.done() || !gc.coverage)) {
    r.status = BuildStatus::kNotReady;
    return r;
  }
  // An empty instance holding the start only.
  const auto begin = [&]() {
    std::fill(voxel_cluster_.begin(), voxel_cluster_.begin() + static_cast<std::ptrdiff_t>(generator.voxels().size()), -1);
    std::fill(cluster_voxel_.begin(), cluster_voxel_.end(), -1);
    instance.reset(config.reduction == Reduction::kPaper ? gtsp::ClusterModel::kPartition : gtsp::ClusterModel::kCovering);
    gtsp::VertexId start = gtsp::kNoVertex;
    const gtsp::Status s = instance.addStartVertex(toPoint(vehicle), &start);
    if (s != gtsp::Status::kOk) return s;
    vertex_kind_[static_cast<std::size_t>(start)] = VertexKind::kStart;
    vertex_ref_[static_cast<std::size_t>(start)] = -1;
    vertex_n_ = 1;
    return gtsp::Status::kOk;
  };
  const BuildReport blank = r;
  if (const gtsp::Status s = begin(); s != gtsp::Status::kOk) {
    r.status = BuildStatus::kInstanceError;
    r.instance_status = s;
    return r;
  }
  if (config.reduction == Reduction::kPaper) {
    r = buildPaper(vehicle, instance, r);
  } else {
    std::int32_t capacity_deferred = 0;
    r = buildCovering(vehicle, instance, r, 0, &capacity_deferred);
    if (r.status == BuildStatus::kOk && capacity_deferred > 0 && config.crowded_shots_per_voxel > 0) {
      if (const gtsp::Status s = begin(); s != gtsp::Status::kOk) {
        r.status = BuildStatus::kInstanceError;
        r.instance_status = s;
        return r;
      }
      r = buildCovering(vehicle, instance, blank, config.crowded_shots_per_voxel, &capacity_deferred);
      r.crowded = true;
    }
  }
  if (r.status != BuildStatus::kOk) return r;
  r.vertices = instance.vertexCount();
  if (r.clusters == 0) {
    r.status = BuildStatus::kNothingToInspect;
    return r;
  }
  if (const gtsp::Status vs = instance.addVisitCost(config.visit_cost_m); vs != gtsp::Status::kOk) {
    r.status = BuildStatus::kInstanceError;
    r.instance_status = vs;
    return r;
  }
  if (config.open_path) instance.makeOpenPathFromStart();
  r.instance_status = instance.validate();
  return r;
}

BuildReport GtspBuilder::buildPaper(const Eigen::Vector3d& vehicle, gtsp::Instance& instance, BuildReport r) {
  const std::size_t n = orderVoxels(vehicle, false, r);
  const auto voxels = gen_->voxels();
  const auto faces = gen_->faces();
  const auto pairs = gen_->pairs();
  std::fill(position_stamp_.begin(), position_stamp_.begin() + static_cast<std::ptrdiff_t>(gen_->positions().size()), -1);
  for (std::size_t o = 0; o < n; ++o) {
    const std::int32_t vi = order_[o];
    const VoxelCandidates& v = voxels[static_cast<std::size_t>(vi)];
    // One vertex per distinct position over the voxel's faces; the smaller cone angle aims it.
    std::int32_t local = 0;
    for (std::int32_t f = v.face_begin; f < v.face_begin + v.face_count; ++f) {
      const FaceCandidates& fc = faces[static_cast<std::size_t>(f)];
      for (std::int32_t k = fc.pair_begin; k < fc.pair_begin + fc.pair_count; ++k) {
        const std::int32_t p = pairs[static_cast<std::size_t>(k)].position;
        if (position_stamp_[static_cast<std::size_t>(p)] == vi) {
          std::int32_t& slot = local_pairs_[static_cast<std::size_t>(position_slot_[static_cast<std::size_t>(p)])];
          if (pairs[static_cast<std::size_t>(k)].cone_angle_rad < pairs[static_cast<std::size_t>(slot)].cone_angle_rad) slot = k;
          continue;
        }
        position_stamp_[static_cast<std::size_t>(p)] = vi;
        position_slot_[static_cast<std::size_t>(p)] = local;
        local_pairs_[static_cast<std::size_t>(local++)] = k;
      }
    }
    if (instance.clusterCount() + 1 > capacity_.max_clusters || instance.vertexCount() + local > capacity_.max_vertices) {
      ++r.deferred_voxels;
      continue;
    }
    const gtsp::ClusterId cluster = instance.clusterCount();
    for (std::int32_t l = 0; l < local; ++l) {
      const std::int32_t k = local_pairs_[static_cast<std::size_t>(l)];
      gtsp::VertexId id = gtsp::kNoVertex;
      const gtsp::Status s = instance.addVertex(cluster, toPoint(gen_->positionEnuM(pairs[static_cast<std::size_t>(k)].position)), &id);
      if (s != gtsp::Status::kOk) {
        r.status = BuildStatus::kInstanceError;
        r.instance_status = s;
        return r;
      }
      vertex_kind_[static_cast<std::size_t>(id)] = VertexKind::kPair;
      vertex_ref_[static_cast<std::size_t>(id)] = k;
      vertex_n_ = id + 1;
    }
    cluster_voxel_[static_cast<std::size_t>(cluster)] = vi;
    voxel_cluster_[static_cast<std::size_t>(vi)] = cluster;
    ++r.clusters;
  }
  r.status = BuildStatus::kOk;
  return r;
}

std::span<const std::int32_t> GtspBuilder::shotsToAdd(const VoxelCandidates& v, std::int32_t shot_cap) {
  const std::span<const std::int32_t> all = gen_->shotsOfVoxel(v);
  if (shot_cap <= 0 || all.size() <= static_cast<std::size_t>(shot_cap) || all.size() > voxel_shots_.size()) return all;
  const auto shots = gen_->shots();
  std::copy(all.begin(), all.end(), voxel_shots_.begin());
  const auto first = voxel_shots_.begin(), keep = first + shot_cap, last = first + static_cast<std::ptrdiff_t>(all.size());
  std::partial_sort(first, keep, last, [&](std::int32_t a, std::int32_t b) {
    const std::int32_t ca = shots[static_cast<std::size_t>(a)].voxel_count, cb = shots[static_cast<std::size_t>(b)].voxel_count;
    return ca > cb || (ca == cb && a < b);
  });
  return {voxel_shots_.data(), static_cast<std::size_t>(shot_cap)};
}

BuildReport GtspBuilder::buildCovering(const Eigen::Vector3d& vehicle, gtsp::Instance& instance, BuildReport r, std::int32_t shot_cap,
                                       std::int32_t* capacity_deferred) {
  *capacity_deferred = 0;
  const std::size_t n = orderVoxels(vehicle, true, r);
  const auto voxels = gen_->voxels();
  const auto shots = gen_->shots();
  std::fill(shot_vertex_.begin(), shot_vertex_.begin() + static_cast<std::ptrdiff_t>(shots.size()), -1);
  // Selection with exact accounting of vertices, clusters and memberships. shot_vertex_ is -2 for
  // a shot selected but not yet added to the instance.
  std::int32_t vertices = instance.vertexCount(), clusters = instance.clusterCount();
  std::int64_t memberships = vertices;  // the start's own membership
  const std::int64_t max_members = instance.capacity().max_memberships;
  std::size_t added = 0;
  gtsp::ClusterId next_cluster = instance.clusterCount();
  for (std::size_t o = 0; o < n; ++o) {
    const std::int32_t vi = order_[o];
    const VoxelCandidates& v = voxels[static_cast<std::size_t>(vi)];
    std::int32_t new_shots = 0;
    std::int64_t new_members = 0;
    // Every shot already selected that covers the voxel takes its cluster too; of the shots that
    // cover it (all, or the best shot_cap) those not selected yet are added, with their memberships.
    for (std::int32_t s : gen_->shotsOfVoxel(v))
      if (shot_vertex_[static_cast<std::size_t>(s)] == -2) ++new_members;
    const std::span<const std::int32_t> to_add = shotsToAdd(v, shot_cap);
    for (std::int32_t s : to_add) {
      if (shot_vertex_[static_cast<std::size_t>(s)] == -2) continue;
      ++new_shots;
      for (std::int32_t w : gen_->shotVoxels(shots[static_cast<std::size_t>(s)])) {
        if (w == vi || voxel_cluster_[static_cast<std::size_t>(w)] >= 0) ++new_members;
      }
    }
    if (clusters + 1 > capacity_.max_clusters || vertices + new_shots > capacity_.max_vertices || memberships + new_members > max_members ||
        added + static_cast<std::size_t>(new_shots) > added_shots_.size()) {
      ++r.deferred_voxels;
      ++*capacity_deferred;
      continue;
    }
    for (std::int32_t s : to_add) {
      if (shot_vertex_[static_cast<std::size_t>(s)] == -2) continue;
      shot_vertex_[static_cast<std::size_t>(s)] = -2;
      added_shots_[added++] = s;
    }
    voxel_cluster_[static_cast<std::size_t>(vi)] = next_cluster;
    cluster_voxel_[static_cast<std::size_t>(next_cluster)] = vi;
    ++next_cluster;
    ++clusters;
    vertices += new_shots;
    memberships += new_members;
    ++r.clusters;
  }
  if (r.clusters > 0) {
    const gtsp::Status s = instance.setClusterCount(next_cluster);
    if (s != gtsp::Status::kOk) {
      r.status = BuildStatus::kInstanceError;
      r.instance_status = s;
      return r;
    }
  }
  for (std::size_t a = 0; a < added; ++a) {
    const std::int32_t s = added_shots_[a];
    const Shot& shot = shots[static_cast<std::size_t>(s)];
    std::size_t m = 0;
    for (std::int32_t w : gen_->shotVoxels(shot)) {
      const gtsp::ClusterId c = voxel_cluster_[static_cast<std::size_t>(w)];
      if (c >= 0) cluster_list_[m++] = c;
    }
    gtsp::VertexId id = gtsp::kNoVertex;
    const gtsp::Status st = instance.addCoveringVertex(std::span<const gtsp::ClusterId>(cluster_list_.data(), m),
                                                       toPoint(gen_->positionEnuM(shot.position)), &id);
    if (st != gtsp::Status::kOk) {
      r.status = BuildStatus::kInstanceError;
      r.instance_status = st;
      return r;
    }
    vertex_kind_[static_cast<std::size_t>(id)] = VertexKind::kShot;
    vertex_ref_[static_cast<std::size_t>(id)] = s;
    shot_vertex_[static_cast<std::size_t>(s)] = id;
    vertex_n_ = id + 1;
  }
  r.status = BuildStatus::kOk;
  return r;
}

std::optional<Viewpoint> GtspBuilder::viewpoint(gtsp::VertexId v) const {
  if (gen_ == nullptr || v < 0 || v >= vertex_n_) return std::nullopt;
  Viewpoint vp;
  vp.vertex = v;
  vp.kind = vertex_kind_[static_cast<std::size_t>(v)];
  const std::int32_t ref = vertex_ref_[static_cast<std::size_t>(v)];
  switch (vp.kind) {
    case VertexKind::kPair: {
      const ViewPair& pr = gen_->pairs()[static_cast<std::size_t>(ref)];
      vp.position_enu_m = gen_->positionEnuM(pr.position);
      vp.position_key = gen_->positions()[static_cast<std::size_t>(pr.position)].key;
      vp.pose = pr.pose;
      vp.pairs = std::span<const std::int32_t>(&vertex_ref_[static_cast<std::size_t>(v)], 1);
      return vp;
    }
    case VertexKind::kShot: {
      const Shot& shot = gen_->shots()[static_cast<std::size_t>(ref)];
      vp.position_enu_m = gen_->positionEnuM(shot.position);
      vp.position_key = gen_->positions()[static_cast<std::size_t>(shot.position)].key;
      vp.pose = shot.pose;
      vp.pairs = gen_->shotMembers(shot);
      vp.observe = shot.observe;
      if (shot.observe) vp.observed_voxels = gen_->shotVoxels(shot);
      return vp;
    }
    case VertexKind::kStart:
      return vp;  // position is the instance's start point; nothing to inspect there
    case VertexKind::kNone:
      break;
  }
  return std::nullopt;
}

std::size_t GtspBuilder::viewpointsOfTour(std::span<const gtsp::VertexId> tour, std::span<Viewpoint> out) const {
  std::size_t n = 0;
  for (gtsp::VertexId v : tour) {
    if (n >= out.size()) break;
    const auto vp = viewpoint(v);
    if (!vp || vp->kind == VertexKind::kStart) continue;
    out[n++] = *vp;
  }
  return n;
}

std::size_t GtspBuilder::coveringTourFromPaper(const GtspBuilder& paper, std::span<const gtsp::VertexId> paper_tour,
                                               std::span<gtsp::VertexId> out) const {
  if (reduction_ != Reduction::kCovering || paper.reduction_ != Reduction::kPaper || gen_ == nullptr || paper.gen_ != gen_) return 0;
  std::fill(seen_.begin(), seen_.begin() + vertex_n_, 0);
  std::size_t n = 0;
  for (gtsp::VertexId pv : paper_tour) {
    if (pv < 0 || pv >= paper.vertex_n_) return 0;
    gtsp::VertexId cv = gtsp::kNoVertex;
    const VertexKind kind = paper.vertex_kind_[static_cast<std::size_t>(pv)];
    if (kind == VertexKind::kStart) {
      cv = 0;  // both builders add the start first
    } else if (kind == VertexKind::kPair) {
      const std::int32_t shot = gen_->homeShot(paper.vertex_ref_[static_cast<std::size_t>(pv)]);
      if (shot < 0) return 0;
      cv = shot_vertex_[static_cast<std::size_t>(shot)];
    }
    if (cv < 0 || cv >= vertex_n_) return 0;
    if (seen_[static_cast<std::size_t>(cv)]) continue;
    seen_[static_cast<std::size_t>(cv)] = 1;
    if (n >= out.size()) return 0;
    out[n++] = cv;
  }
  return n;
}

}  // namespace gatsbi::inspect
