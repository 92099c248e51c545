#include "core/gtsp/instance.hpp"

#include <algorithm>
#include <cmath>

namespace gatsbi::gtsp {
namespace {
std::int32_t membershipCapacity(const Capacity& c) {
  if (c.max_memberships > 0) return c.max_memberships;
  return c.max_vertices * 8;
}
double euclidean(const Point3& a, const Point3& b) {
  const double dx = a.x_m - b.x_m;
  const double dy = a.y_m - b.y_m;
  const double dz = a.z_m - b.z_m;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}
}  // namespace

Instance::Instance(const Capacity& capacity)
    : capacity_(capacity), stride_(static_cast<std::size_t>(std::max(capacity.max_vertices, 0))) {
  capacity_.max_vertices = std::max(capacity_.max_vertices, 0);
  capacity_.max_clusters = std::max(capacity_.max_clusters, 0);
  capacity_.max_memberships = std::max(membershipCapacity(capacity_), capacity_.max_vertices);
  const auto nv = static_cast<std::size_t>(capacity_.max_vertices);
  costs_.assign(nv * nv, kInfiniteCost);
  points_.assign(nv, Point3{});
  has_point_.assign(nv, 0);
  member_start_.assign(nv + 1, 0);
  members_.assign(static_cast<std::size_t>(capacity_.max_memberships), kNoCluster);
  cluster_size_.assign(static_cast<std::size_t>(capacity_.max_clusters), 0);
  scratch_.assign(static_cast<std::size_t>(capacity_.max_clusters), 0);
  scratch_v_.assign(nv, 0);
}

void Instance::reset(ClusterModel model) {
  model_ = model;
  n_ = 0;
  m_ = 0;
  memberships_ = 0;
  start_ = kNoVertex;
  visit_cost_ = 0.0;
  asymmetric_pairs_ = 0;
  asymmetric_start_pairs_ = 0;
  member_start_[0] = 0;
  std::fill(cluster_size_.begin(), cluster_size_.end(), 0);
  problem_cluster_ = kNoCluster;
}

Status Instance::setClusterCount(ClusterId count) {
  if (count < 0) return Status::kInvalidCluster;
  if (count > capacity_.max_clusters) return Status::kCapacityExceeded;
  if (count < m_) {
    // Shrinking would orphan vertices' clusters; only allowed when they are all empty.
    for (ClusterId c = count; c < m_; ++c) {
      if (cluster_size_[static_cast<std::size_t>(c)] != 0) return Status::kInvalidCluster;
    }
  }
  m_ = count;
  return Status::kOk;
}

Status Instance::addMember(std::span<const ClusterId> clusters, const Point3* p_m, VertexId* id) {
  if (n_ >= capacity_.max_vertices) return Status::kCapacityExceeded;
  if (clusters.empty()) return Status::kInvalidCluster;
  ClusterId top = m_ - 1;
  for (ClusterId c : clusters) {
    if (c < 0) return Status::kInvalidCluster;
    if (c >= capacity_.max_clusters) return Status::kCapacityExceeded;
    top = std::max(top, c);
  }
  // Count distinct clusters without allocating: clusters is short, quadratic is fine.
  std::int32_t distinct = 0;
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    bool seen = false;
    for (std::size_t j = 0; j < i; ++j) seen = seen || clusters[j] == clusters[i];
    if (!seen) ++distinct;
  }
  if (memberships_ + distinct > capacity_.max_memberships) return Status::kCapacityExceeded;

  const VertexId v = n_;
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    bool seen = false;
    for (std::size_t j = 0; j < i; ++j) seen = seen || clusters[j] == clusters[i];
    if (seen) continue;
    members_[static_cast<std::size_t>(memberships_++)] = clusters[i];
    ++cluster_size_[static_cast<std::size_t>(clusters[i])];
  }
  member_start_[static_cast<std::size_t>(v) + 1] = memberships_;
  m_ = top + 1;
  has_point_[static_cast<std::size_t>(v)] = p_m != nullptr ? 1 : 0;
  points_[static_cast<std::size_t>(v)] = p_m != nullptr ? *p_m : Point3{};
  Cost* row = costs_.data() + static_cast<std::size_t>(v) * stride_;
  for (VertexId u = 0; u < v; ++u) {
    Cost c = kInfiniteCost;
    if (p_m != nullptr && has_point_[static_cast<std::size_t>(u)] != 0) c = euclidean(*p_m, points_[static_cast<std::size_t>(u)]);
    row[u] = c;
    costs_[static_cast<std::size_t>(u) * stride_ + static_cast<std::size_t>(v)] = c;
  }
  row[v] = 0.0;
  n_ = v + 1;
  if (id != nullptr) *id = v;
  return Status::kOk;
}

Status Instance::addVertex(ClusterId cluster, const Point3& p_m, VertexId* id) {
  if (model_ != ClusterModel::kPartition) return Status::kWrongModel;
  const ClusterId one[1] = {cluster};
  return addMember(one, &p_m, id);
}

Status Instance::addVertex(ClusterId cluster, VertexId* id) {
  if (model_ != ClusterModel::kPartition) return Status::kWrongModel;
  const ClusterId one[1] = {cluster};
  return addMember(one, nullptr, id);
}

Status Instance::addCoveringVertex(std::span<const ClusterId> clusters, const Point3& p_m, VertexId* id) {
  if (model_ != ClusterModel::kCovering) return Status::kWrongModel;
  return addMember(clusters, &p_m, id);
}

Status Instance::addCoveringVertex(std::span<const ClusterId> clusters, VertexId* id) {
  if (model_ != ClusterModel::kCovering) return Status::kWrongModel;
  return addMember(clusters, nullptr, id);
}

Status Instance::addStartVertex(const Point3& p_m, VertexId* id) {
  if (m_ >= capacity_.max_clusters) return Status::kCapacityExceeded;
  const ClusterId one[1] = {m_};
  VertexId v = kNoVertex;
  const Status s = addMember(one, &p_m, &v);
  if (s != Status::kOk) return s;
  start_ = v;
  asymmetric_start_pairs_ = 0;  // a new vertex's costs are symmetric
  if (id != nullptr) *id = v;
  return Status::kOk;
}

Status Instance::setStartVertex(VertexId v) {
  if (v < 0 || v >= n_) return Status::kInvalidVertex;
  start_ = v;
  asymmetric_start_pairs_ = 0;
  for (VertexId u = 0; u < n_; ++u) asymmetric_start_pairs_ += static_cast<std::int64_t>(u != v && cost(u, v) != cost(v, u));
  return Status::kOk;
}

Status Instance::makeOpenPathFromStart() {
  if (start_ == kNoVertex) return Status::kInvalidVertex;
  for (VertexId u = 0; u < n_; ++u) {
    if (u != start_) setCost(u, start_, 0.0);
  }
  return Status::kOk;
}

Status Instance::addVisitCost(Cost per_visit) {
  if (!std::isfinite(per_visit) || per_visit < 0.0) return Status::kInvalidCost;
  if (per_visit == 0.0) return Status::kOk;
  const Cost half = 0.5 * per_visit;
  // Symmetric costs stay symmetric: both directions of a pair get the same two parts, and in
  // either order their sum is exact (one is 0, or both are equal). Then the rows are updated in
  // place, without setCost()'s look at the transposed entry for the asymmetry count (a cache miss
  // per edge: 3000 vertices took 27 ms, now 6).
  const bool symmetric = asymmetric_pairs_ == 0;
  for (VertexId u = 0; u < n_; ++u) {
    Cost* row = costs_.data() + static_cast<std::size_t>(u) * stride_;
    const Cost from_part = u == start_ ? 0.0 : half;
    for (VertexId v = 0; v < n_; ++v) {
      if (v == u || row[v] == kInfiniteCost) continue;
      const Cost c = row[v] + from_part + (v == start_ ? 0.0 : half);
      if (symmetric) {
        row[v] = c;
      } else {
        setCost(u, v, c);
      }
    }
  }
  visit_cost_ += per_visit;
  return Status::kOk;
}

Status Instance::setCost(VertexId from, VertexId to, Cost cost) {
  if (from < 0 || from >= n_ || to < 0 || to >= n_) return Status::kInvalidVertex;
  if (std::isnan(cost) || cost < 0.0) return Status::kInvalidCost;
  Cost& slot = costs_[static_cast<std::size_t>(from) * stride_ + static_cast<std::size_t>(to)];
  const Cost back = costs_[static_cast<std::size_t>(to) * stride_ + static_cast<std::size_t>(from)];
  if (from != to) {
    const std::int64_t change = static_cast<std::int64_t>(cost != back) - static_cast<std::int64_t>(slot != back);
    asymmetric_pairs_ += change;
    if (from == start_ || to == start_) asymmetric_start_pairs_ += change;
  }
  slot = cost;
  return Status::kOk;
}

Status Instance::setSymmetricCost(VertexId a, VertexId b, Cost cost) {
  const Status s = setCost(a, b, cost);
  if (s != Status::kOk) return s;
  return setCost(b, a, cost);
}

bool Instance::isSymmetricSlow() const {
  for (VertexId a = 0; a < n_; ++a) {
    for (VertexId b = a + 1; b < n_; ++b) {
      if (cost(a, b) != cost(b, a)) return false;
    }
  }
  return true;
}

Status Instance::validate() const {
  problem_cluster_ = kNoCluster;
  if (n_ == 0 || m_ == 0) return Status::kNoClusters;
  for (ClusterId c = 0; c < m_; ++c) {
    if (cluster_size_[static_cast<std::size_t>(c)] == 0) {
      problem_cluster_ = c;
      return Status::kEmptyCluster;
    }
  }
  if (m_ == 1) return Status::kOk;
  // scratch_ bit 1: some finite edge enters the cluster from outside; bit 2: one leaves it.
  std::fill(scratch_.begin(), scratch_.begin() + m_, 0);
  if (model_ == ClusterModel::kPartition) {
    // Fast path (this runs in every Solver::load()): one pass over the rows.
    for (VertexId u = 0; u < n_; ++u) {
      const Cost* row = costRow(u);
      const ClusterId cu = clusterOf(u);
      for (VertexId v = 0; v < n_; ++v) {
        if (row[v] == kInfiniteCost) continue;
        const ClusterId cv = members_[static_cast<std::size_t>(v)];
        if (cv == cu) continue;
        scratch_[static_cast<std::size_t>(cv)] |= 1;
        scratch_[static_cast<std::size_t>(cu)] |= 2;
      }
    }
  }
  if (model_ == ClusterModel::kCovering) {
    // A covering cluster is entered when a finite edge from another vertex reaches one of its
    // members, and left when a member has one to another vertex. Per vertex first (scratch_v_ bit
    // 1: entered, bit 2: leaves), each row read until it leaves and every vertex is entered
    // (usually within the first rows, so O(n) rather than O(n^2 x clusters per vertex): 3000
    // vertices took 46 ms), then to the clusters.
    std::fill(scratch_v_.begin(), scratch_v_.begin() + n_, 0);
    std::int32_t unentered = n_;
    for (VertexId u = 0; u < n_; ++u) {
      const Cost* row = costRow(u);
      for (VertexId v = 0; v < n_; ++v) {
        if (u == v || row[v] == kInfiniteCost) continue;
        scratch_v_[static_cast<std::size_t>(u)] |= 2;
        if ((scratch_v_[static_cast<std::size_t>(v)] & 1) == 0) {
          scratch_v_[static_cast<std::size_t>(v)] |= 1;
          --unentered;
        }
        if (unentered == 0) break;
      }
    }
    for (VertexId v = 0; v < n_; ++v) {
      for (ClusterId c : clustersOf(v)) scratch_[static_cast<std::size_t>(c)] |= scratch_v_[static_cast<std::size_t>(v)] & 3;
    }
  }
  for (ClusterId c = 0; c < m_; ++c) {
    if (scratch_[static_cast<std::size_t>(c)] != 3) {
      problem_cluster_ = c;
      return Status::kUnreachableCluster;
    }
  }
  return Status::kOk;
}

Status Instance::checkTour(std::span<const VertexId> tour) const {
  if (tour.empty()) return Status::kInvalidTour;
  std::fill(scratch_.begin(), scratch_.begin() + m_, 0);
  std::fill(scratch_v_.begin(), scratch_v_.begin() + n_, 0);
  bool has_start = start_ == kNoVertex;
  for (VertexId v : tour) {
    if (v < 0 || v >= n_) return Status::kInvalidVertex;
    if (scratch_v_[static_cast<std::size_t>(v)]++ != 0) return Status::kInvalidTour;
    has_start = has_start || v == start_;
    for (ClusterId c : clustersOf(v)) ++scratch_[static_cast<std::size_t>(c)];
  }
  if (!has_start) return Status::kInvalidTour;
  for (ClusterId c = 0; c < m_; ++c) {
    const std::int32_t k = scratch_[static_cast<std::size_t>(c)];
    if (k == 0) return Status::kInvalidTour;
    if (model_ == ClusterModel::kPartition && k != 1) return Status::kInvalidTour;
  }
  return Status::kOk;
}

Cost Instance::tourCost(std::span<const VertexId> tour) const {
  if (tour.size() < 2) return 0.0;
  Cost total = 0.0;
  for (std::size_t i = 0; i < tour.size(); ++i) {
    total += cost(tour[i], tour[(i + 1) % tour.size()]);
  }
  return total;
}

}  // namespace gatsbi::gtsp
